"""Prescribed-time law by a time-scale redesign of the Bhat-Bernstein finite-time law.

Sources. The redesign by a time-scale transformation is the method of
R. Aldana-López, D. Gómez-Gutiérrez, E. Jiménez-Rodríguez,
J. D. Sánchez-Torres, M. Defoort, "Generating new classes of fixed-time
stable systems with predefined upper bound for the settling time",
International Journal of Control, 2021, doi:10.1080/00207179.2021.1936190
(preprint arXiv:1901.02782), and of R. Aldana-López, D. Gómez-Gutiérrez,
M. T. Angulo, M. Defoort, "A methodology for designing fixed-time systems
with a predefined upper-bound in their settling time" (preprint
arXiv:2001.06707; its published version was not verified here), which
redesigns asymptotically, finite- and fixed-time stable systems with
time-varying gains that stay *bounded*. The base system is the homogeneous
finite-time law of S. P. Bhat and D. S. Bernstein, "Continuous finite-time
stabilization of the translational and rotational double integrators",
IEEE Transactions on Automatic Control 43(5):678–682, 1998
(doi:10.1109/9.668834). The equations below are derived here; the papers'
own equation numbers were not checked, and neither paper applies the
redesign to this base system or to attitude.

Base system, in a time τ (per Euler axis, e′ = de/dτ)::

    e″ = −k1 sig(e)^a1 − k2 sig(e′)^a2,   0 < a2 < 1,  a1 = a2/(2 − a2)     (1)

globally finite-time stable: from any (e, e′) it reaches 0 at a finite
τ* (depending on the initial state).

Time scale. t = T_c (1 − e^(−τ)), i.e. τ(t) = ln(T_c/(T_c − t)), maps
τ ∈ [0, ∞) onto t ∈ [0, T_c), with κ = dτ/dt = 1/(T_c − t) and κ̇ = κ².
Writing ė = κ e′ and ë = κ̇ e′ + κ² e″, (1) becomes, in real time::

    ë = (κ̇/κ) ė − κ² (k1 sig(e)^a1 + k2 sig(ė/κ)^a2)                        (2)
    v = Θ̈d + (κ̇/κ) ė − κ² (k1 sig(e)^a1 + k2 sig(ė/κ)^a2)
    τ_cmd = ω×Jω + J S⁻¹(Θ)(v − Ṡω)

With an exact inertia model and no disturbance, e(t) is the base solution at
τ(t) (a test checks this identity), so e reaches 0 at
t* = T_c (1 − e^(−τ*)) < T_c, from every initial state: the prescribed time
holds. Along each run the gain κ reaches only e^(τ*)/T_c before e = 0: it is
bounded on every trajectory (not uniformly in the initial state), the point
of the redesign.

Bounded gain after all (``min_time_to_go`` δ > 0). Over the last δ before
T_c and after it, κ is frozen at 1/δ and κ̇ at 0: (2) is then (1) in the
uniformly scaled time t/δ, still finite-time stable, so a run whose base
time τ* exceeds ln(T_c/δ) (very large initial errors) still converges, at
a rate set by 1/δ, just not by T_c. κ never exceeds 1/δ, so the torque
stays bounded at t → T_c and after.

Defaults: T_c = 6 s, the seed paper's Section IV ts; k1 = 25, k2 = 10,
a2 = 0.7, the built-in ``finite-time`` law's (chosen for the paper's
vehicle, not Bhat and Bernstein's); δ = 0.2 s (chosen here): base time
ln(6/0.2) = 3.4 before the freeze, which the base law needed from
|e| ≤ 1.2 rad and |ω| ≤ 2 rad/s on the paper's vehicle, and κ ≤ 5 1/s. A
smaller δ buys nothing there and costs chattering: the sampled finite-time
law's stiffness near e = 0 grows like κ², and at 1 kHz the peak torque after
the freeze, over the tests' wide initial states, was 3.5 N·m with
δ = 0.05 s against 0.02 N·m with δ = 0.2 s.

Slow start. At t = 0 the gain is κ = 1/T_c, so the law first acts gently
and a large initial rate carries the attitude far before it is turned
back: from θ = −1.2 rad at θ̇ = −2 rad/s the pitch passed the Euler plant's
gimbal limit (π/2) and the run stopped. Initial rates then need to be small
compared with 1/T_c times the distance to the singularity, or T_c small.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import prescribed as ps
from numba import njit
from prescribed.control.common import axis_torque, sig

from ._fields import freeze_inertia, positive


def base_time(t: float, ts: float) -> float:
    """τ(t) = ln(T_c/(T_c − t)) for 0 ≤ t < T_c, the base system's time."""
    return math.log(ts / (ts - t))


@ps.law(euler_singular=True)
@dataclass(frozen=True, eq=False)
class TimeScaledFiniteTime:
    """Bhat-Bernstein finite-time law, redesigned by t = T_c(1 − e^(−τ)) to settle before T_c.

    Parameters
    ----------
    ts : float
        Prescribed time T_c, s.
    k1 : float
        Gain on sig(e)^a1 of the base law, rad^(1−a1) per (base time)².
    k2 : float
        Gain on sig(e′)^a2 of the base law.
    a2 : float
        Rate exponent in (0, 1); a1 = a2/(2 − a2).
    min_time_to_go : float
        δ, s, > 0: the gain κ = 1/(T_c − t) is frozen at 1/δ from T_c − δ on.
    inertia : the controller's model of J, kg·m²; default the plant's.
    """

    ts: float = 6.0
    # tune ranges (prescribed tune): the base law's gains, a decade each way
    k1: float = field(default=25.0, metadata={"tune": (2.5, 250.0, "log")})
    k2: float = field(default=10.0, metadata={"tune": (1.0, 100.0, "log")})
    a2: float = 0.7
    min_time_to_go: float = 0.2
    inertia: np.ndarray = ps.from_plant("inertia")

    def __post_init__(self) -> None:
        positive(self, "ts", "k1", "k2", "a2", "min_time_to_go")
        freeze_inertia(self)
        if not self.a2 < 1.0:
            raise ValueError(f"a2 must be in (0, 1), got {self.a2}")
        if not self.min_time_to_go < self.ts:
            raise ValueError(f"min_time_to_go must be < ts ({self.ts}), got {self.min_time_to_go}")

    @property
    def a1(self) -> float:
        """Position exponent a2/(2 − a2)."""
        return self.a2 / (2.0 - self.a2)

    @property
    def peak_gain(self) -> float:
        """The largest κ the law evaluates, 1/δ, 1/s."""
        return 1.0 / self.min_time_to_go

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        """Time-scaled finite-time torque (N·m) into ``tau``."""
        axis_torque(t, x, ref, p, _axis, tau)


@njit(inline="always", error_model="numpy")
def time_scale(t, ts, min_time_to_go):
    """(κ, κ̇/κ) in 1/s: 1/(T_c − t) and κ before T_c − δ, then 1/δ and 0."""
    to_go = ts - t
    if to_go > min_time_to_go:
        rate = 1.0 / to_go
        return rate, rate
    return 1.0 / min_time_to_go, 0.0


@njit(inline="always", error_model="numpy")
def _axis(t, e, e_dot, accel_ref, p):
    rate, growth = time_scale(t, p.ts, p.min_time_to_go)
    a1 = p.a2 / (2.0 - p.a2)
    return (
        accel_ref
        + growth * e_dot
        - rate * rate * (p.k1 * sig(e, a1) + p.k2 * sig(e_dot / rate, p.a2))
    )
