"""Studies built on the simulator: comparisons, sweeps, certificates and the paper's report."""
