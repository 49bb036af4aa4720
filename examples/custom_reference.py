"""Your own reference, and waypoints from a CSV file, tracked by the paper's law.

Run from the repository root: ``python examples/custom_reference.py``.
"""

from pathlib import Path

import prescribed as ps
from prescribed.scenario import load_scenario

from my_references import FigureEight  # this folder is on sys.path when run as a script

here = Path(__file__).resolve().parent
scenario = load_scenario(here / "waypoints.toml")  # [reference] kind = "waypoints"
result = scenario.simulate()
print(f"waypoints: {result!r}; max|z1| at ts {result.metrics_of(0)['error_at_ts']:.3g} rad")

figure_eight = ps.simulate(
    plant=scenario.plant,
    controller=ps.PaperPPT(ts=6.0),
    reference=FigureEight(amplitude=0.4),
    initial=scenario.initial,
    duration=20.0,
    disturbance=scenario.disturbance,
)
metrics = figure_eight.metrics_of(0)
print(
    f"figure eight: max|z1| at ts {metrics['error_at_ts']:.3g} rad, steady "
    f"{metrics['steady_error']:.3g} rad, peak torque {metrics['peak_torque']:.3g} N·m"
)
