"""The one simulation loop, its integrators, metrics and result objects."""
