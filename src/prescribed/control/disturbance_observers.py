"""Disturbance observers on the body momentum, run at the control rate on measurements only.

The rigid body of eq. (1), written for the body momentum h = J ω of the
controller's inertia model J, is

    ḣ = u + f,   u = τ − ω × Jω,

where f (N·m) lumps every torque the model does not explain: the disturbance
d read as a torque, d read as an acceleration (J d), the error of the inertia
model, actuator lag and saturation. A law that subtracts an estimate f̂ from
its torque cancels f up to the estimation error f̃ = f − f̂.

Two observers, per axis, with their gain chosen by one bandwidth a (rad/s):

* ``eso``: the extended state observer (Han 2009; Gao 2003, bandwidth
  parameterisation) of order n ∈ {2, 3, 4} with states (ĥ, f̂, f̂′, …)::

      ĥ′ = f̂ + u + l1 (h − ĥ),  f̂^(i)′ = f̂^(i+1) + l(i+2) (h − ĥ),  l_i = C(n, i) aⁱ,

  so that every pole of the error dynamics is at −a. From f to f̂ the
  transfer function is G(s) = Σ_{i=2..n} l_i s^(n−i) / (s + a)ⁿ: a constant f is
  estimated without error for n ≥ 2, a ramp for n ≥ 3, and a sinusoid of
  frequency w ≪ a is left with |f̃| ≈ C(n, 1)·(w/a)^(n−1)·|f|.
* ``ndo``: the nonlinear disturbance observer of W.-H. Chen, "A nonlinear
  disturbance observer for robotic manipulators", IEEE Trans. Ind. Electron.
  47(4), 2000, in its first-order form f̂′ = a (f − f̂), realised without
  differentiating ω as f̂ = z + a h, z′ = −a z − a (a h + u).

Discretisation. The observers are linear with constant coefficients in
(u, h). Over a control period [t_(k−1), t_k] the law's torque is held (ZOH);
u is held at τ_(k−1) minus the mean of the gyroscopic term's two samples, and
h is taken as the straight line between its two samples h_(k−1), h_k
(first-order hold). The update is the exact solution of the observer's ODE
for those inputs: the matrix exponential of the error dynamics, which has the
single eigenvalue −a, in closed form. So it is stable for every a·Δt, exact
when ω × Jω and f are constant over the period (then h is that line), and
second-order accurate in Δt otherwise. The first call of a run
initialises ĥ = h, f̂ = 0 (no peaking from a wrong ĥ).

The observer keeps its state in the first :data:`OBSERVER_MEMORY` floats of
the law's memory. :func:`estimate` gives f̂ at t_k before the law runs;
:func:`record` stores the torque the law commands at t_k after it.
"""

from __future__ import annotations

import enum
import math

import numpy as np

from .._jit import jit
from ..blocks.layout import enum_code
from ..model.attitude import entries, gyroscopic_torque, matvec3


class ObserverKind(enum.Enum):
    """Which disturbance observer a law runs."""

    ESO = "eso"
    NDO = "ndo"


#: Orders of the extended state observer (states per axis).
ESO_ORDERS = (2, 3, 4)
_MAX_ORDER = 4
#: Floats of law memory an observer uses.
M_STATES, M_INPUT, M_COMMAND, M_APPLIED, M_MOMENTUM, M_TIME, M_STARTED = 0, 12, 15, 18, 21, 24, 25
# The update's coefficients for the last (Δt, a), kept so they are computed once per run:
# Φ (n × n), then the columns multiplying u, h₀ and h₁ (n each), then scratch (n).
M_KEY, M_PHI, M_BU, M_B0, M_B1, M_SCRATCH = 26, 28, 44, 48, 52, 56
OBSERVER_MEMORY = 60
_NDO = enum_code(ObserverKind.NDO)


@jit
def _coefficients(kind, n, a, dt, memory):
    """Write Φ and the columns b_u, b₀, b₁ of x⁺ = Φ x + b_u u + b₀ h₀ + b₁ h₁ into memory."""
    if kind == _NDO:  # z′ = −a z − a (a h + u), h linear from h₀ to h₁
        gamma = _integrals(2, a, dt)
        decay = math.exp(-a * dt)
        late = gamma[1] / dt
        memory[M_PHI] = decay
        memory[M_BU] = -(1.0 - decay)
        memory[M_B0] = -a * a * late
        memory[M_B1] = -a * a * (gamma[0] - late)
        return
    phi, psi, xi = eso_transition(n, a, dt)
    gains = eso_gains(n, a)
    for r in range(n):
        memory[M_BU + r] = psi[r, 0]
        b0 = b1 = 0.0
        for c in range(n):
            memory[M_PHI + r * n + c] = phi[r, c]
            b0 += xi[r, c] / dt * gains[c]
            b1 += (psi[r, c] - xi[r, c] / dt) * gains[c]
        memory[M_B0 + r] = b0
        memory[M_B1 + r] = b1


@jit(inline="always")
def _binomial(n, i):
    out = 1.0
    for j in range(i):
        out = out * (n - j) / (j + 1)
    return out


@jit
def eso_gains(order, bandwidth):
    """l_1..l_n = C(n, i) aⁱ (all error poles at −a), shape (n,)."""
    out = np.empty(order)
    for i in range(order):
        out[i] = _binomial(order, i + 1) * bandwidth ** (i + 1)
    return out


@jit
def _integrals(order, a, dt):
    """γ_j = ∫₀^Δt e^(−a s) s^j / j! ds for j < order.

    Written as e^(−aΔt) Σ_(i>j) (aΔt)^i / i! / a^(j+1), a sum of positive terms (no
    cancellation) for aΔt ≤ 1, and as (1 − e^(−aΔt) Σ_(i≤j) (aΔt)^i/i!) / a^(j+1) above.
    """
    x = a * dt
    out = np.empty(order)
    decay = math.exp(-x)
    for j in range(order):
        if x <= 1.0:  # Δt^(j+1) e^(−x) Σ_(m≥0) x^m / (j+1+m)!
            term = 1.0
            for i in range(1, j + 2):
                term /= i
            total = 0.0
            m = 0
            while term > 1e-17 * total:
                total += term
                m += 1
                term *= x / (j + 1 + m)
            out[j] = decay * total * dt ** (j + 1)
        else:
            partial, term = 0.0, 1.0
            for i in range(j + 1):
                partial += term
                term *= x / (i + 1)
            out[j] = (1.0 - decay * partial) / a ** (j + 1)
    return out


@jit(inline="always")
def _matmul(a, b):
    n = a.shape[0]
    out = np.zeros((n, n))
    for i in range(n):
        for k in range(n):
            for j in range(n):
                out[i, j] += a[i, k] * b[k, j]
    return out


@jit
def eso_transition(order, a, dt):
    """(Φ, Ψ, Ξ) of one ESO update over Δt, each (n, n).

    Φ = e^(MΔt), Ψ = ∫₀^Δt e^(Mr) dr and Ξ = ∫₀^Δt e^(Mr) r dr, so that with u
    held and h going linearly from h₀ to h₁::

        x⁺ = Φ x + Ψ e₀ u + (Ξ/Δt) l h₀ + (Ψ − Ξ/Δt) l h₁.

    M = A − l e₀ᵀ has the single eigenvalue −a, so N = M + aI is nilpotent and
    e^(Mr) = e^(−ar) Σ_(j<n) N^j r^j / j!; then ∫ e^(−ar) r^(j+1)/j! dr = (j+1) γ_(j+1).
    """
    gains = eso_gains(order, a)
    nil = np.zeros((order, order))
    for i in range(order):
        nil[i, 0] = -gains[i]
        nil[i, i] += a
        if i + 1 < order:
            nil[i, i + 1] = 1.0
    gamma = _integrals(order + 1, a, dt)
    phi = np.zeros((order, order))
    psi = np.zeros((order, order))
    xi = np.zeros((order, order))
    power = np.eye(order)
    decay = math.exp(-a * dt)
    factor = 1.0
    for j in range(order):
        phi += (decay * factor) * power
        psi += gamma[j] * power
        xi += ((j + 1) * gamma[j + 1]) * power
        power = _matmul(power, nil)
        factor *= dt / (j + 1)
    return phi, psi, xi


@jit
def estimate(t, x, kind, order, bandwidth, lag, inertia, memory):
    """Advance the observer to time t; returns the torque to cancel, (f0, f1, f2) in N·m.

    That is f̂(t), plus Δ/2 · f̂′(t) when the ESO estimates the rate (n ≥ 3): the
    mean of f over the coming hold period, whose length Δ is taken as the last
    period's (0 until there is one), which
    the held torque meets to O(Δ²) instead of O(Δ).

    Parameters
    ----------
    t : float
        Time of the sample, s.
    x : (6,) measured state (φ, θ, ψ, p, q, r).
    kind : int
        Position of the :class:`ObserverKind` (0 ESO, 1 NDO).
    order : int
        ESO order n (ignored by the NDO).
    bandwidth : float
        a, rad/s.
    lag : float
        The actuator's time constant as the observer models it, s: the applied
        torque τa follows the command by τa′ = (τ − τa)/lag from τa = 0, and u
        uses the mean of τa over the period. 0: the actuator is ideal.
    inertia : (3, 3) the controller's model of J, kg·m².
    memory : (OBSERVER_MEMORY,) the observer's state, zero at the start of a run.

    Returns
    -------
    tuple of 3 floats
    """
    J = entries(inertia)
    h = matvec3(J, x[3], x[4], x[5])
    n = 1 if kind == _NDO else order
    states = memory[M_STATES : M_STATES + 3 * n]
    dt = 0.0
    if memory[M_STARTED] == 0.0:
        for i in range(3):
            states[i * n] = -bandwidth * h[i] if kind == _NDO else h[i]
            for j in range(1, n):
                states[i * n + j] = 0.0
        memory[M_STARTED] = 1.0
    else:
        dt = t - memory[M_TIME]
        if dt > 0.0:
            g = gyroscopic_torque(J, x[3], x[4], x[5])
            for i in range(3):  # u = τ − ω×Jω, the gyroscopic term the mean of its two samples
                previous = memory[M_COMMAND + i] - memory[M_INPUT + i]
                memory[M_INPUT + i] = memory[M_COMMAND + i] - 0.5 * (previous + g[i])
            if lag > 0.0:  # u over the period: τa(s) = τ + (τa0 − τ) e^(−s/lag), its mean
                decay = math.exp(-dt / lag)
                for i in range(3):
                    offset = memory[M_APPLIED + i] - memory[M_COMMAND + i]
                    memory[M_INPUT + i] += offset * (1.0 - decay) * lag / dt
                    memory[M_APPLIED + i] = memory[M_COMMAND + i] + offset * decay
            # t_k = k·Δt has round-off, so periods differ by ulps of t (1e-10 of Δt at
            # t = 1e3 s): the coefficients of a period within 1e-8 of the last are reused
            if abs(memory[M_KEY] - dt) > 1e-8 * dt or memory[M_KEY + 1] != bandwidth:
                _coefficients(kind, n, bandwidth, dt, memory)
                memory[M_KEY], memory[M_KEY + 1] = dt, bandwidth
            scratch = memory[M_SCRATCH : M_SCRATCH + n]
            for i in range(3):
                u, h0, h1 = memory[M_INPUT + i], memory[M_MOMENTUM + i], h[i]
                for r in range(n):
                    acc = memory[M_BU + r] * u + memory[M_B0 + r] * h0 + memory[M_B1 + r] * h1
                    for c in range(n):
                        acc += memory[M_PHI + r * n + c] * states[i * n + c]
                    scratch[r] = acc
                for r in range(n):
                    states[i * n + r] = scratch[r]
            memory[M_TIME] = t  # advanced to t: a second call at t changes nothing
    period = memory[M_KEY]  # the last period (0 before the first update): the coming one's length
    return (
        _output(kind, n, bandwidth, period, states, h, 0),
        _output(kind, n, bandwidth, period, states, h, 1),
        _output(kind, n, bandwidth, period, states, h, 2),
    )


@jit(inline="always")
def _output(kind, n, bandwidth, dt, states, h, i):
    if kind == _NDO:
        return states[i] + bandwidth * h[i]
    if n >= 3:
        return states[i * n + 1] + 0.5 * dt * states[i * n + 2]
    return states[i * n + 1]


@jit
def record(t, x, tau, inertia, memory):
    """Store the torque commanded at t (N·m), with the sample it was computed from."""
    g = gyroscopic_torque(entries(inertia), x[3], x[4], x[5])
    h = matvec3(entries(inertia), x[3], x[4], x[5])
    for i in range(3):
        memory[M_INPUT + i] = tau[i] - g[i]
        memory[M_COMMAND + i] = tau[i]
        memory[M_MOMENTUM + i] = h[i]
    memory[M_TIME] = t


def transfer(kind: ObserverKind, order: int, bandwidth: float, frequency):
    """G(jw) from f to f̂ in continuous time (for tests and tuning), complex array.

    ESO: G(s) = Σ_(i=2..n) l_i s^(n−i) / (s + a)ⁿ; NDO: G(s) = a / (s + a).
    """
    s = 1j * np.asarray(frequency, dtype=float)
    if ObserverKind(kind) is ObserverKind.NDO:
        return bandwidth / (s + bandwidth)
    gains = [math.comb(order, i) * bandwidth**i for i in range(1, order + 1)]
    numerator = sum(gains[i - 1] * s ** (order - i) for i in range(2, order + 1))
    return numerator / (s + bandwidth) ** order


__all__ = [
    "ESO_ORDERS",
    "OBSERVER_MEMORY",
    "ObserverKind",
    "eso_gains",
    "eso_transition",
    "estimate",
    "record",
    "transfer",
]
