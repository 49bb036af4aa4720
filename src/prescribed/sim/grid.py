"""The fixed output grid t_k = k·dt that every method samples: its spacing and length."""

from __future__ import annotations

import math
import numbers
from typing import Any

import numpy as np


def check_dt(dt: Any) -> None:
    """Raise ValueError unless ``dt`` is a finite real number > 0 (s)."""
    real = isinstance(dt, numbers.Real) and not isinstance(dt, bool | np.bool_)
    if not (real and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be finite and > 0, got {dt!r}")


#: The most control periods one run may have (10⁹: 11.6 days at 1 kHz).
MAX_STEPS = 10**9


def step_count(duration: float, dt: float) -> int:
    """Number of control periods N with N·dt = duration; raises if dt does not divide it."""
    if not (math.isfinite(duration) and duration >= 0):
        raise ValueError(f"duration must be finite and ≥ 0, got {duration!r}")
    ratio = duration / dt
    if not math.isfinite(ratio) or ratio > MAX_STEPS:
        raise ValueError(
            f"dt must leave at most {MAX_STEPS:.0e} control periods in the "
            f"duration: {duration:g} / {dt:g} = {ratio:.3g}"
        )
    steps = round(ratio)
    if abs(steps * dt - duration) > 1e-9 * max(1.0, duration):
        raise ValueError(f"dt must divide duration: {duration} / {dt} is not an integer")
    return steps
