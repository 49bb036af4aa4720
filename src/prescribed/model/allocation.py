"""Prioritised control allocation: a wrench (F, τ) to per-rotor commands within limits.

One algorithm serves the four rotors of eq. (3) (:func:`prescribed.model.actuators.allocate`,
commands in squared speeds W²) and a vehicle's n rotors
(:func:`prescribed.model.vehicle.allocate_thrusts`, commands in thrusts): with ``yaw_low``
the thrust is held, then roll, pitch and yaw are added one after another, each scaled
down by the largest share s ∈ [0, 1] that keeps every rotor within [lo, hi] (PX4's
order); then every rotor is clipped.
"""

from __future__ import annotations

from .._jit import jit


@jit(inline="always")
def _row(inverse, i, f, t0, t1, t2):
    """Rotor i's command of the wrench (f, t0, t1, t2): row i of A⁺ times it."""
    return inverse[i, 0] * f + inverse[i, 1] * t0 + inverse[i, 2] * t1 + inverse[i, 3] * t2


@jit(inline="always")
def fit_wrench(inverse, thrust, tau, lo, hi, yaw_low, out):
    """Commands A⁺ (F, τ) kept within [lo, hi], in the order of the module docstring.

    Parameters
    ----------
    inverse : ndarray, shape (n, 4)
        A⁺, from (F, τ₁, τ₂, τ₃) to the rotors' commands.
    thrust : float
        F, held (N).
    tau : ndarray, shape (3,)
        τ (N·m).
    lo, hi : float
        Each command's limits (in the units of A⁺'s rows).
    yaw_low : bool
        Whether the axes are added in turn (else every command is only clipped).
    out : ndarray, shape (n,)
        Written with the commands.

    Returns
    -------
    bool
        Whether the command had to change to fit (an axis scaled down or a rotor clipped).
    """
    n = inverse.shape[0]
    roll, pitch, yaw = tau[0], tau[1], tau[2]  # scalars: no list to allocate per call
    saturated = False
    if yaw_low:
        for axis in range(3):
            held_roll = roll if axis > 0 else 0.0  # the axes added before this one
            held_pitch = pitch if axis > 1 else 0.0
            added_roll = roll if axis == 0 else 0.0
            added_pitch = pitch if axis == 1 else 0.0
            added_yaw = yaw if axis == 2 else 0.0
            scale = 1.0
            for i in range(n):
                base = _row(inverse, i, thrust, held_roll, held_pitch, 0.0)
                part = _row(inverse, i, 0.0, added_roll, added_pitch, added_yaw)
                if base + part > hi and part > 0.0:
                    scale = min(scale, max(hi - base, 0.0) / part)
                elif base + part < lo and part < 0.0:
                    scale = min(scale, max(base - lo, 0.0) / -part)
            if scale < 1.0:
                saturated = True
                if axis == 0:
                    roll *= scale
                elif axis == 1:
                    pitch *= scale
                else:
                    yaw *= scale
    for i in range(n):
        value = _row(inverse, i, thrust, roll, pitch, yaw)
        if value > hi:
            value, saturated = hi, True
        elif value < lo:
            value, saturated = lo, True
        out[i] = value
    return saturated
