"""A prescribed-time law that keeps its promise under the printed disturbance.

``PTObserver`` is the bounded-gain time-varying scaling law of
:mod:`.pt_scaling` with the extended state observer of :mod:`.disturbance_observers`
attached (:func:`.observer_attachment.with_observer`)::

    f̂   = ESO of order 3 on h = Jω, bandwidth a        (f: every unmodelled torque)
    κ    = h / max(ts − t, δ) before ts, h/δ after       (bounded: κ ≤ h/δ)
    α    = −(k1 + κ) e,   z = ė − α
    v    = Θ̈d + α̇ − (k2 + κ) z − e
    τ    = ω×Jω + J S⁻¹(Θ)(v − Ṡω) − f̂

Sources: Y. Song, Y. Wang, J. Holloway, M. Krstic, Automatica 83, 2017
(time-varying scaling); the gains frozen over the last δ before ts as in
Shakouri (arXiv 2112.12120) and bounded past ts as in Ye and Song (arXiv
2404.16412); the ESO of J. Han, IEEE TIE 56(3), 2009, with Gao's bandwidth
parameterisation (ACC 2003).

Why it works where eqs. (17), (21) do not. The paper's law resists the
disturbance with at most η/(ts − t) (0.39 rad/s² at t = 0), against
12.8 rad/s² of d read as a torque. Here the observer removes d (and the
inertia-model error) from the loop, so the scaling only has to beat the
estimation error f̃ = f − f̂, and its gain never exceeds h/δ.

Defaults, for the paper's vehicle (J = diag(0.039, 0.039, 0.071) kg·m²,
|d| = 0.5 N·m at 1 rad/s, 1 kHz control):

* k1 = k2 = 1 1/s: small early gains keep the torque low from large initial
  errors (|e| ≤ 1.2 rad, |ω| ≤ 2 rad/s: at most 1.33 N·m over 1,000 random
  states, p95 0.89 N·m); convergence by ts comes from the scaling, not from k.
* h = 2, δ = 0.05 s: the gain rises to h/δ = 40 1/s, so the closed loop's
  stiffness near and after ts is (k1 + 40)(k2 + 40) ≈ 1.7e3 1/s² while
  κ·Δt = 0.04 stays far inside the sampling limit; after ts the final gains
  are kept (``after_ts = "keep"``).
* ESO order 3, a = 100 rad/s: for d at w = 1 rad/s the residual is about
  3 (w/a)² |d| = 1.5e-4 N·m, which the stiffness turns into ~2e-6 rad; at
  a·Δt = 0.1 the sampled observer is close to its continuous design, and
  σ_ω = 0.01 rad/s of gyro noise passes as ~2e-4 rad of attitude error.
* ``observer_lag = 0`` (ideal actuator). With motors in the loop, set it to
  their time constant: an observer that believes the command is applied at
  once mistakes the 20 ms motor lag for a disturbance and destabilises the
  loop.
"""

from __future__ import annotations

from .observer_attachment import with_observer
from .pt_scaling import AfterDeadline, PTScaling

PTObserver = with_observer(
    PTScaling,
    name="PTObserver",
    doc=__doc__.split("\n\n", 1)[1].split("Sources:", 1)[0].strip() + "\n\n"
    "See :mod:`prescribed.control.pt_observer` for the sources and the reasoning behind "
    "the defaults.",
    defaults={
        "k1": 1.0,
        "k2": 1.0,
        "min_time_to_go": 0.05,
        "after_ts": AfterDeadline.KEEP,
        "observer_order": 3,
        "observer_bandwidth": 100.0,
    },
)

__all__ = ["PTObserver"]
