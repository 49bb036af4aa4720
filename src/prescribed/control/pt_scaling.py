"""Prescribed-time control by time-varying scaling (Song, Wang, Holloway, Krstic 2017).

Y. Song, Y. Wang, J. Holloway, M. Krstic, "Time-varying feedback for
regulation of normal-form nonlinear systems in prescribed finite time",
Automatica 83, 2017, scale the error by μ(t) = (ts / (ts − t))^h, which grows
without bound as t → ts; κ = μ̇/μ = h / (ts − t). Per axis, with e = Θ − Θd::

    α  = −(k1 + κ) e                          (asks ė = α)
    z  = ė − α
    v  = Θ̈d + α̇ − (k2 + κ) z − e
    α̇ = −κ̇ e − (k1 + κ) ė,   κ̇ = κ²/h

With w1 = μ e and w2 = μ z this gives ẇ1 = −k1 w1 + w2 and
ẇ2 = −k2 w2 − w1, so V = (w1² + w2²)/2 decays and e = w1/μ → 0 as t → ts.

Bounded gain (``min_time_to_go`` δ > 0). The published gain is unbounded, so
under noise and sampling the torque is too. With δ > 0 the time to go is
floored, κ = h / max(ts − t, δ), so κ ≤ h/δ and κ̇ = 0 once ts − t ≤ δ: the
gains are frozen over the last δ before ts (the switch to frozen gains of
Shakouri, arXiv 2112.12120, and the bounded time-varying gains of Ye and Song,
arXiv 2404.16412). This is practical prescribed time: on [ts − δ, ts] the
frozen law still contracts w at rate ≥ h/δ, so the error at ts is the
unbounded law's error at ts − δ times about e^(−h), not zero.

Bounded torque as t → ts needs h = 1 or h ≥ 2. Without disturbance and with
δ = 0, w(t) = exp(At) w(0) is smooth and generically w1(ts) ≠ 0, so with
s = ts − t and e = w1 (s/ts)^h

    ë = (ẅ1 s^h − 2 h ẇ1 s^(h−1) + h (h − 1) w1 s^(h−2)) / ts^h,

and v = Θ̈d + ë. The s^(h−2) term vanishes only for h = 1 and is bounded only
for h ≥ 2: for 0 < h < 1 and 1 < h < 2 the ideal torque grows like
(ts − t)^(h−2) (fitted along the exact closed loop: −1.50 at h = 0.5, −0.50 at
h = 1.5; −0.01 at h = 1, 0.00 at h = 2). Such h are accepted, as the published law
is, with a warning when δ = 0; δ > 0 freezes the gain and bounds the torque.
The default h = 2 keeps v bounded. ts is a deadline for the disturbance-free
loop with an exact inertia model; a disturbance or a wrong inertia breaks the
convergence argument above.

After ts (``after_ts``): ``"switch"`` (the default, as published here) drops
κ, leaving backstepping with k1, k2; ``"keep"`` keeps the final gain h/δ,
which needs δ > 0.
"""

from __future__ import annotations

import enum
import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import ArrayField, enum_member, freeze_fields
from .._from_plant import from_plant
from .._jit import jit
from ..blocks.layout import enum_code
from .common import axis_torque
from .law import law


class AfterDeadline(enum.Enum):
    """What a time-varying gain does for t ≥ ts."""

    SWITCH = "switch"  #: drop the time-varying gain: constant gains k1, k2
    KEEP = "keep"  #: keep the final (bounded) gain h/δ


_KEEP = enum_code(AfterDeadline.KEEP)


class UnboundedTorqueWarning(UserWarning):
    """A law's parameters make its ideal (continuous-time) torque unbounded."""


@law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class PTScaling:
    """Prescribed-time law with time-varying scaling μ(t) = (ts/(ts − t))^h.

    Parameters
    ----------
    ts : float
        Prescribed time, s.
    h : float
        Scaling exponent (dimensionless), > 0. With δ = 0 the ideal torque stays
        bounded as t → ts only for h = 1 or h ≥ 2; other values warn.
    k1, k2 : float
        Constant gains, 1/s (default 5, the paper's c1 = c2).
    min_time_to_go : float
        δ, s, ≥ 0: the gain h/(ts − t) is evaluated at ts − t ≥ δ, so it never
        exceeds h/δ. 0 (the default) is the published, unbounded law.
    after_ts : AfterDeadline or str
        ``"switch"`` to k1, k2 at ts, or ``"keep"`` the final gain (needs δ > 0).
    inertia : array_like, shape (3,) or (3, 3)
        The controller's model of J, kg·m²; default the plant's (see
        :func:`~prescribed.from_plant`).
    """

    ts: float = 6.0
    # tune ranges (prescribed tune): h and the paper's k1 = k2 = 5 1/s a decade each way
    # (pt-observer's k1 = k2 = 1 lies inside); δ and the after-ts rule are design choices
    h: float = field(default=2.0, metadata={"tune": (0.2, 20.0, "log")})
    k1: float = field(default=5.0, metadata={"tune": (0.5, 50.0, "log")})
    k2: float = field(default=5.0, metadata={"tune": (0.5, 50.0, "log")})
    min_time_to_go: float = 0.0
    after_ts: AfterDeadline = AfterDeadline.SWITCH
    inertia: ArrayField = from_plant("inertia")

    def __post_init__(self) -> None:
        freeze_fields(self, positive=("ts", "h", "k1", "k2"), non_negative=("min_time_to_go",))
        after = enum_member(AfterDeadline, self.after_ts, "after_ts")
        object.__setattr__(self, "after_ts", after)
        if after is AfterDeadline.KEEP and self.min_time_to_go == 0.0:
            raise ValueError('after_ts "keep" needs min_time_to_go > 0 (the final gain h/δ)')
        if self.min_time_to_go >= self.ts:
            raise ValueError(f"min_time_to_go must be < ts ({self.ts}), got {self.min_time_to_go}")
        if self.min_time_to_go == 0.0 and self.h != 1.0 and self.h < 2.0:
            warnings.warn(
                f"h={self.h} with min_time_to_go = 0: the ideal torque grows like "
                f"(ts − t)^(h − 2) as t → ts; it stays bounded only for h = 1 or "
                f"h ≥ 2, or with min_time_to_go > 0",
                UnboundedTorqueWarning,
                stacklevel=3,
            )

    @property
    def deadline(self) -> float:
        """ts in s, used by the metrics."""
        return self.ts

    @property
    def peak_gain(self) -> float:
        """The largest time-varying gain κ the law evaluates, 1/s (inf when unbounded)."""
        return self.h / self.min_time_to_go if self.min_time_to_go > 0.0 else np.inf

    @staticmethod
    def torque(
        t: float, x: np.ndarray, ref: np.ndarray, p: Any, memory: np.ndarray, tau: np.ndarray
    ) -> None:
        """Prescribed-time scaling torque (N·m) into ``tau``."""
        axis_torque(t, x, ref, p, _axis, tau)


@jit(inline="always")
def scaling_gain(t, ts, h, min_time_to_go, keep):
    """(κ, κ̇) of the scaling, 1/s and 1/s²: h/max(ts − t, δ) before ts, then h/δ or 0."""
    if t >= ts:
        return (h / min_time_to_go if keep else 0.0), 0.0
    to_go = ts - t
    if to_go <= min_time_to_go:
        return h / min_time_to_go, 0.0
    rate = h / to_go
    return rate, rate * rate / h


@jit(inline="always")
def _axis(t, e, e_dot, accel_ref, p):
    rate, rate_dot = scaling_gain(t, p.ts, p.h, p.min_time_to_go, p.after_ts == _KEEP)
    g1 = p.k1 + rate
    alpha = -g1 * e
    alpha_dot = -rate_dot * e - g1 * e_dot
    z = e_dot - alpha
    return accel_ref + alpha_dot - (p.k2 + rate) * z - e
