"""Your own law in a few lines: check it, simulate it, compare it with the paper's law.

Run from the repository root: ``python examples/custom_law.py``.
"""

from pathlib import Path

import numpy as np

import prescribed as ps
from prescribed.scenario import load_scenario
from prescribed.testing import check_law

from my_laws import PD  # this folder is on sys.path when run as a script

here = Path(__file__).resolve().parent
scenario = load_scenario(here / "pd.toml")

check_law(PD(kp=3.0))  # raises, naming the property, if the law breaks the protocol

x0 = np.zeros((100, 6))
x0[:, :3] = np.random.default_rng(0).uniform(-0.5, 0.5, (100, 3))
for law in (PD(kp=3.0, kd=0.4), ps.PaperPPT(ts=6.0)):
    result = ps.simulate(
        plant=scenario.plant,
        controller=law,
        reference=scenario.reference,
        disturbance=scenario.disturbance,
        initial=x0,
        duration=20.0,
        method=ps.FixedStep(dt=1e-3, record_every=0),
        deadline=6.0,
    )
    frame = result.metrics_frame()
    print(
        f"{type(law).__name__:8s} max|z1| at 6 s: median {frame['error_at_ts'].median():.3g} "
        f"rad; steady error max {frame['steady_error'].max():.3g} rad; "
        f"peak torque max {frame['peak_torque'].max():.3g} N·m"
    )
