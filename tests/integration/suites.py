"""Short bench suites for the tests: 2 s runs judged at 1.5 s, from attitudes within ±0.5 rad."""


def short_suite(title: str, tracks: str) -> str:
    """A suite file's text: the shared scenario and draws, then ``tracks`` (TOML tables)."""
    return f"""
version = 1
title = "{title}"
deadline = 1.5
tol = 0.01
runs = 5
seed = 3
[scenario]
duration = 2.0
[scenario.plant]
inertia = [0.039, 0.039, 0.071]
[scenario.initial]
attitude = [0.0, 0.0, 0.0]
rate = [0.0, 0.0, 0.0]
[scenario.reference]
kind = "sinusoid"
amplitude = [0.3, 0.3, 0.0]
frequency = [1.0, 1.0, 0.0]
phase = [0.0, 1.5707963267948966, 0.0]
[scenario.simulation]
method = "rk4"
dt = 0.001
[vary]
"initial.attitude" = {{ uniform = [[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]] }}
[tracks.nominal]
description = "no disturbance"
{tracks}"""
