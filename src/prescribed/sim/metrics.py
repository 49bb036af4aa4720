"""Tracking and effort metrics, accumulated one control instant at a time.

The same compiled accumulator serves the fixed-step kernel (on the fly, so a
batch needs no stored trajectories) and :func:`compute_metrics` (any recorded
trajectory, e.g. the adaptive solver's). With e_k = max_i |z1_i(t_k)|:

- ``settling_time``: first t_k after which e stays below ``tol`` to the end
  (NaN if the last sample is above ``tol`` or the run stopped early).
- ``error_at_ts``: e at the first instant t_k ≥ ts (NaN without a deadline).
- ``steady_error``: max e over t_k ≥ ts + 5 s (the ``steady_start``).
- ``peak_torque_i``: max |τ_i| over all instants; ``peak_torque`` their max (N·m).
  An adaptive run also counts the law's torque at every step its solver
  accepted (see :mod:`prescribed.sim.adaptive`); every other metric is read on
  the grid.
- ``torque_energy``: Σ_k ‖τ_k‖² dt over k < N, exact for the held torque (N²·m²·s).
- ``iae``: Σ_k Σ_i |z1_i(t_k)| dt over k < N (rad·s).
- ``end_time``: the last instant the run reached (s); below T when it stopped early.
- ``saturation_time``: Σ_k dt over k < N where the actuator could not meet the
  command (motor-speed limits or yaw given up), s; 0 for an ideal actuator.
- ``chattering``: total variation of the commanded torque per second,
  Σ_k ‖τ_k − τ_{k−1}‖₁ / T (N·m/s).
- ``reach_time``: first t_k with e_k < ``tol`` (NaN if never), s. Unlike the
  settling time it does not ask the error to stay there.
- ``error_after_ts``: max e over t_k ≥ ts, to the end (NaN without a deadline):
  whether the error stays converged once ts has passed.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._jit import jit
from ..blocks.layout import records

METRIC_NAMES = (
    "settling_time",
    "error_at_ts",
    "steady_error",
    "peak_torque",
    "peak_torque_1",
    "peak_torque_2",
    "peak_torque_3",
    "torque_energy",
    "iae",
    "end_time",
    "saturation_time",
    "chattering",
    "reach_time",
    "error_after_ts",
)
"""The metrics every run reports, in the order of ``metrics.csv`` and of a sweep's
``runs.parquet``; each is defined in :func:`compute_metrics`."""
M_SETTLING, M_AT_TS, M_STEADY, M_PEAK = 0, 1, 2, 3
M_PEAK_AXIS = 4
M_ENERGY, M_IAE, M_END, M_SATURATION, M_CHATTER, M_REACH, M_AFTER = 7, 8, 9, 10, 11, 12, 13
N_METRICS = len(METRIC_NAMES)
ACC_LAST_ABOVE = N_METRICS  # accumulator only: last k with e_k ≥ tol
ACC_PREV_TAU = N_METRICS + 1  # accumulator only: τ at the previous instant (3 entries)
ACC_SIZE = N_METRICS + 4


@dataclass(frozen=True)
class MetricSpec:
    """Settings of the metrics.

    Parameters
    ----------
    tol : float
        Settling tolerance on max|z1| in rad.
    deadline : float or None
        The prescribed time ts in s; None for laws without one.
    steady_delay : float
        The steady window starts ``steady_delay`` s after the deadline (or at 0).

    Attributes
    ----------
    deadline_time : float
        The deadline in s, NaN without one (what the loop reads).
    steady_start : float
        Start of the steady window, s.
    """

    tol: float = 0.01
    deadline: float | None = field(default=None, metadata={"record": False})
    steady_delay: float = 5.0
    deadline_time: float = field(init=False, repr=False)
    steady_start: float = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tol) and self.tol > 0):
            raise ValueError(f"tol must be finite and > 0, got {self.tol!r}")
        if self.deadline is not None and not (math.isfinite(self.deadline) and self.deadline > 0):
            raise ValueError(f"deadline must be finite and > 0, got {self.deadline!r}")
        object.__setattr__(self, "tol", float(self.tol))
        object.__setattr__(self, "steady_delay", float(self.steady_delay))
        object.__setattr__(
            self, "deadline_time", np.nan if self.deadline is None else float(self.deadline)
        )
        object.__setattr__(
            self,
            "steady_start",
            self.steady_delay + (0.0 if self.deadline is None else self.deadline),
        )


@jit
def metrics_start(acc):
    """Reset an accumulator (shape (ACC_SIZE,))."""
    for i in range(ACC_SIZE):
        acc[i] = 0.0
    acc[M_AT_TS] = np.nan
    acc[M_STEADY] = np.nan
    acc[M_REACH] = np.nan
    acc[M_AFTER] = np.nan
    acc[ACC_LAST_ABOVE] = -1.0


@jit(inline="always")
def metrics_update(acc, k, t, z0, z1, z2, tau, saturated, dt, last, spec):
    """Add instant ``k`` (time ``t``, error z1, torque ``tau``) of a run of ``last`` steps."""
    e = max(abs(z0), abs(z1), abs(z2))
    if e >= spec.tol:
        acc[ACC_LAST_ABOVE] = k
    elif np.isnan(acc[M_REACH]):
        acc[M_REACH] = t
    if t >= spec.deadline_time:
        if np.isnan(acc[M_AT_TS]):
            acc[M_AT_TS] = e
        acc[M_AFTER] = e if np.isnan(acc[M_AFTER]) else max(acc[M_AFTER], e)
    if t >= spec.steady_start:
        acc[M_STEADY] = e if np.isnan(acc[M_STEADY]) else max(acc[M_STEADY], e)
    for i in range(3):
        acc[M_PEAK_AXIS + i] = max(acc[M_PEAK_AXIS + i], abs(tau[i]))
    acc[M_END] = t
    if k > 0:
        for i in range(3):
            acc[M_CHATTER] += abs(tau[i] - acc[ACC_PREV_TAU + i])
    for i in range(3):
        acc[ACC_PREV_TAU + i] = tau[i]
    if k < last and saturated:
        acc[M_SATURATION] += dt
    if k < last:
        acc[M_ENERGY] += (tau[0] * tau[0] + tau[1] * tau[1] + tau[2] * tau[2]) * dt
        acc[M_IAE] += (abs(z0) + abs(z1) + abs(z2)) * dt


@jit
def metrics_finish(acc, completed, dt, last, out):
    """Write the final metrics (shape (len(METRIC_NAMES),)) from an accumulator."""
    for i in range(N_METRICS):
        out[i] = acc[i]
    out[M_PEAK] = max(acc[M_PEAK_AXIS], acc[M_PEAK_AXIS + 1], acc[M_PEAK_AXIS + 2])
    out[M_CHATTER] = acc[M_CHATTER] / (acc[M_END] if acc[M_END] > 0.0 else 1.0)
    k_above = acc[ACC_LAST_ABOVE]
    if not completed or k_above >= last:
        out[M_SETTLING] = np.nan
    elif k_above < 0:
        out[M_SETTLING] = 0.0
    else:
        out[M_SETTLING] = (k_above + 1.0) * dt


@jit
def _metrics_of_rows(time, error, torque, rows, dt, last, completed, spec):
    acc = np.empty(ACC_SIZE)
    metrics_start(acc)
    for k in range(rows):
        metrics_update(
            acc,
            k,
            time[k],
            error[k, 0],
            error[k, 1],
            error[k, 2],
            torque[k],
            False,
            dt,
            last,
            spec,
        )
    out = np.empty(len(METRIC_NAMES))
    metrics_finish(acc, completed, dt, last, out)
    return out


def compute_metrics(
    time: ArrayLike,
    error: ArrayLike,
    torque: ArrayLike,
    dt: float,
    spec: MetricSpec,
    steps: int | None = None,
    completed: bool = True,
) -> np.ndarray:
    """Metrics of one recorded run on the grid t_k = k·dt.

    Parameters
    ----------
    time : ndarray, shape (R,)
        Control instants in s, ``time[k] == k * dt``.
    error : ndarray, shape (R, 3)
        z1 in rad.
    torque : ndarray, shape (R, 3)
        Torque in N·m.
    dt : float
        Grid spacing in s.
    spec : MetricSpec
    steps : int, optional
        Planned number of steps N of the run (default R − 1).
    completed : bool
        Whether the run reached its end time.

    Returns
    -------
    ndarray, shape (len(METRIC_NAMES),)
    """
    time = np.ascontiguousarray(time, dtype=float)
    error = np.ascontiguousarray(error, dtype=float)
    torque = np.ascontiguousarray(torque, dtype=float)
    last = time.shape[0] - 1 if steps is None else int(steps)
    return _metrics_of_rows(
        time, error, torque, time.shape[0], dt, last, completed, records([spec])[0]
    )


def metrics_dict(values: Iterable[float]) -> dict[str, float | None]:
    """Name → value, with NaN written as None (JSON null)."""
    pairs = zip(METRIC_NAMES, values, strict=True)
    return {name: (float(v) if np.isfinite(v) else None) for name, v in pairs}
