"""References through waypoints: smoothed steps and a C² spline, with exact derivatives.

:class:`SmoothSteps` moves each axis from one level to the next with the
quintic s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ over ``rise`` s (C² in time: velocity and
acceleration are zero at both ends of each transition).

:class:`Waypoints` is the clamped cubic spline through (t_k, Θ_k) (SciPy's
``CubicSpline``, zero velocity at the first and last waypoint), C² inside
[t_0, t_K] and held constant outside it. Its piecewise-polynomial coefficients
are fields of the record, so compiled code evaluates Θd, Θ̇d, Θ̈d exactly.
Both follow the reference protocol of :mod:`prescribed.model.reference_protocol`.
"""

from __future__ import annotations

import csv
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .._jit import jit
from .reference_protocol import reference

#: The largest attitude a waypoint or level may have, rad: some 160,000 turns, far beyond any
#: manoeuvre and far below where the steps between them or the spline's coefficients overflow.
MAX_ANGLE = 1e6


def _matrix(value, name, columns=3):
    arr = np.array(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != columns or arr.shape[0] < 1:
        raise ValueError(
            f"{name} must be a list of rows of {columns} numbers, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite")
    if np.abs(arr).max() > MAX_ANGLE:
        raise ValueError(
            f"{name} must be at most {MAX_ANGLE:g} rad in magnitude, got {np.abs(arr).max():g}"
        )
    arr.setflags(write=False)
    return arr


def _increasing(value, name, size):
    arr = np.array(value, dtype=float).ravel()
    if arr.size != size or not np.all(np.isfinite(arr)) or np.any(np.diff(arr) <= 0):
        raise ValueError(
            f"{name} must be strictly increasing finite times in s, one per row "
            f"({size}), got {np.array(value, dtype=float).ravel().tolist()}"
        )
    arr.setflags(write=False)
    return arr


@reference
@dataclass(frozen=True, eq=False)
class SmoothSteps:
    """Steps between attitude levels, each a quintic transition of ``rise`` s.

    Parameters
    ----------
    start : array_like, shape (3,)
        Θd before the first step, rad.
    times : array_like, shape (n,)
        Start times of the steps, s, increasing.
    levels : array_like, shape (n, 3)
        Θd after each step, rad.
    rise : float
        Duration of each transition, s (> 0).
    """

    start: np.ndarray
    times: np.ndarray
    levels: np.ndarray
    rise: float = 0.5

    def __post_init__(self):
        levels = _matrix(self.levels, "levels")
        object.__setattr__(self, "levels", levels)
        object.__setattr__(self, "times", _increasing(self.times, "times", levels.shape[0]))
        object.__setattr__(self, "start", _matrix([self.start], "start")[0])
        rise = float(self.rise)
        if not (np.isfinite(rise) and rise > 0):
            raise ValueError(f"rise must be finite and > 0, got {self.rise!r}")
        object.__setattr__(self, "rise", rise)

    @staticmethod
    def evaluate(t, p, out):
        """Θd, Θ̇d, Θ̈d at ``t`` into ``out`` (9,)."""
        for i in range(3):
            out[i] = p.start[i]
            out[3 + i] = 0.0
            out[6 + i] = 0.0
        previous = p.start
        for j in range(p.times.shape[0]):
            tau = (t - p.times[j]) / p.rise
            s, ds, dds = _quintic(tau)
            for i in range(3):
                jump = p.levels[j, i] - (previous[i] if j == 0 else p.levels[j - 1, i])
                out[i] += jump * s
                out[3 + i] += jump * ds / p.rise
                out[6 + i] += jump * dds / (p.rise * p.rise)


@jit(inline="always")
def _quintic(tau):
    """s(τ) = 10τ³ − 15τ⁴ + 6τ⁵ on [0, 1] (0 before, 1 after) and its first two derivatives."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    return (
        t2 * tau * (10.0 - 15.0 * tau + 6.0 * t2),
        30.0 * t2 * (1.0 - tau) ** 2,
        60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau),
    )


@reference
@dataclass(frozen=True, eq=False)
class Waypoints:
    """Clamped cubic spline through waypoints (t_k, Θ_k), held outside [t_0, t_K].

    Parameters
    ----------
    times : array_like, shape (K,)
        Waypoint times, s, strictly increasing, K ≥ 2.
    attitudes : array_like, shape (K, 3)
        Θ at the waypoints, rad.
    """

    times: np.ndarray
    attitudes: np.ndarray
    coefficients: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        from scipy.interpolate import CubicSpline

        attitudes = _matrix(self.attitudes, "attitudes")
        if attitudes.shape[0] < 2:
            raise ValueError("attitudes must have at least 2 waypoints")
        times = _increasing(self.times, "times", attitudes.shape[0])
        with np.errstate(all="ignore"):  # an overflow is refused below, not warned about
            spline = CubicSpline(times, attitudes, bc_type="clamped")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "attitudes", attitudes)
        coefficients = np.ascontiguousarray(spline.c)  # (4, K − 1, 3), highest power first
        if not np.all(np.isfinite(coefficients)):
            raise ValueError(
                "times must be spaced so that the spline through the attitudes "
                f"stays finite, got steps down to {np.diff(times).min():g} s"
            )
        coefficients.setflags(write=False)
        object.__setattr__(self, "coefficients", coefficients)

    @classmethod
    def from_csv(cls, path) -> Waypoints:
        """Waypoints from a CSV file with a header ``t, phi, theta, psi`` (s, rad)."""
        path = Path(path)
        with path.open(newline="", encoding="utf-8") as handle:
            reader = csv.reader(handle)
            try:
                rows = list(reader)
            except csv.Error as exc:  # a field over the csv module's limit, a stray NUL
                raise ValueError(f"file {path} line {reader.line_num}: {exc}") from None
        if not rows or [c.strip() for c in rows[0]] != ["t", "phi", "theta", "psi"]:
            raise ValueError(f"file {path} must start with the header t,phi,theta,psi")
        try:
            data = np.array([[float(c) for c in row] for row in rows[1:] if row], dtype=float)
        except ValueError as exc:
            raise ValueError(f"file {path} holds a value that is not a number: {exc}") from None
        if data.ndim != 2 or data.shape[1] != 4:
            raise ValueError(f"file {path} must have 4 columns on every row")
        try:
            return cls(times=data[:, 0], attitudes=data[:, 1:])
        except ValueError as exc:
            raise ValueError(f"file {path}: {exc}") from None

    @staticmethod
    def evaluate(t, p, out):
        """Θd, Θ̇d, Θ̈d at ``t`` into ``out`` (9,)."""
        times = p.times
        last = times.shape[0] - 1
        if t <= times[0] or t >= times[last]:
            k = 0 if t <= times[0] else last
            for i in range(3):
                out[i] = p.attitudes[k, i]
                out[3 + i] = 0.0
                out[6 + i] = 0.0
            return
        lo, hi = 0, last
        while hi - lo > 1:  # times[lo] ≤ t < times[hi]
            mid = (lo + hi) // 2
            if times[mid] <= t:
                lo = mid
            else:
                hi = mid
        h = t - times[lo]
        c = p.coefficients
        for i in range(3):
            a3, a2, a1, a0 = c[0, lo, i], c[1, lo, i], c[2, lo, i], c[3, lo, i]
            out[i] = ((a3 * h + a2) * h + a1) * h + a0
            out[3 + i] = (3.0 * a3 * h + 2.0 * a2) * h + a1
            out[6 + i] = 6.0 * a3 * h + 2.0 * a2
