"""The one simulation loop: sampled-data control on a fixed grid, or an adaptive reference solve.

Fixed step (:class:`FixedStep`): at each control instant t_k = k·dt the law is
evaluated once and its torque held (zero-order hold) while an explicit
Runge-Kutta method integrates the plant over ``substeps`` sub-steps to
t_{k+1}; the disturbance is evaluated at every stage time. A batch of initial
states (and, on the packed path, of parameters) runs in one compiled call with
runs spread over all cores; a single run is a batch of one.

Adaptive (:class:`Adaptive`): SciPy's ``solve_ivp`` integrates the
continuous-time closed loop on [0, ts − guard], then restarts at ts on
[ts, T], so that no step straddles the switch of the law; output is sampled on
the same dt grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import prange

from ._jit import jit
from .attitude import matvec3, rigid_body_rhs
from .controllers.dispatch import control_torque
from .disturbances import D_INPUT_MATRIX, D_SIGNAL, NO_DISTURBANCE, Disturbance
from .integrators import RK4, Tableau
from .metrics import (
    ACC_SIZE,
    METRIC_NAMES,
    MetricSpec,
    compute_metrics,
    metrics_finish,
    metrics_start,
    metrics_update,
)
from .plant import P_GIMBAL_LIMIT, P_INERTIA, P_INERTIA_INV, Plant
from .result import SimResult, Status
from .signals import signal_at, signal_value

#: Refuse to allocate recorded trajectories larger than this (bytes) unless told otherwise.
TRAJECTORY_LIMIT_BYTES = 4 * 1024**3

_OK, _DIVERGED, _GIMBAL = int(Status.OK), int(Status.DIVERGED), int(Status.GIMBAL_LOCK)


@dataclass(frozen=True)
class FixedStep:
    """Fixed-step sampled-data simulation.

    Parameters
    ----------
    dt : float
        Control period and output grid spacing in s.
    tableau : Tableau
        Explicit Runge-Kutta method (default classical RK4).
    substeps : int
        Plant integration steps per control period.
    record_every : int
        Keep every ``record_every``-th control instant; 0 keeps none (metrics only).
    max_trajectory_bytes : int
        Refuse larger recorded trajectories with a clear error.
    """

    dt: float = 1e-3
    tableau: Tableau = field(default=RK4)
    substeps: int = 1
    record_every: int = 1
    max_trajectory_bytes: int = TRAJECTORY_LIMIT_BYTES

    def __post_init__(self):
        _check_dt(self.dt)
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be an integer ≥ 1, got {self.substeps!r}")
        if int(self.record_every) != self.record_every or self.record_every < 0:
            raise ValueError(f"record_every must be an integer ≥ 0, got {self.record_every!r}")


@dataclass(frozen=True)
class Adaptive:
    """Adaptive continuous-time reference solution with SciPy's ``solve_ivp``.

    Parameters
    ----------
    dt : float
        Output grid spacing in s.
    rtol, atol : float
        Solver tolerances.
    solver : str
        A ``solve_ivp`` method name (``"RK45"``, ``"DOP853"``, ``"Radau"``, …).
    switch_guard : float
        The first segment ends at ts − switch_guard (s); the state is carried
        across the gap, an error of order switch_guard·|ẋ|.
    """

    dt: float = 1e-3
    rtol: float = 1e-9
    atol: float = 1e-11
    solver: str = "DOP853"
    switch_guard: float = 1e-9

    def __post_init__(self):
        _check_dt(self.dt)
        for name in ("rtol", "atol", "switch_guard"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")


def _check_dt(dt):
    if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
        raise ValueError(f"dt must be finite and > 0, got {dt!r}")


def step_count(duration: float, dt: float) -> int:
    """Number of control periods N with N·dt = duration; raises if dt does not divide it."""
    if not (math.isfinite(duration) and duration >= 0):
        raise ValueError(f"duration must be finite and ≥ 0, got {duration!r}")
    steps = round(duration / dt)
    if abs(steps * dt - duration) > 1e-9 * max(1.0, duration):
        raise ValueError(f"dt must divide duration: {duration} / {dt} is not an integer")
    return steps


# --------------------------------------------------------------------------- compiled kernel


@jit(inline="always")
def _disturbance_acceleration(t, dist_p):
    """B d(t): the disturbance as an angular acceleration (rad/s²), a 3-tuple."""
    d0, d1, d2 = signal_value(t, dist_p[D_SIGNAL])
    return matvec3(dist_p[D_INPUT_MATRIX], d0, d1, d2)


@jit(inline="always")
def _stage_rhs(t, y, tau, plant_p, dist_p, out):
    """Plant right-hand side at a stage: held torque, disturbance at time t."""
    a0, a1, a2 = _disturbance_acceleration(t, dist_p)
    rigid_body_rhs(
        y, tau[0], tau[1], tau[2], a0, a1, a2, plant_p[P_INERTIA], plant_p[P_INERTIA_INV], out
    )


@jit
def _rk_step(t, y, h, tau, plant_p, dist_p, a, b, c, k, y_stage, d_cache):
    """One explicit Runge-Kutta step of size h from (t, y), in place.

    ``k`` is (s, 6) work space. ``d_cache`` holds (time, B d) of the last
    disturbance evaluation: equal nodes (RK4's midpoints) and the end of one
    step and the start of the next share one evaluation.
    """
    stages = b.shape[0]
    for s in range(stages):
        for j in range(6):
            acc = y[j]
            for m in range(s):
                acc += h * a[s, m] * k[m, j]
            y_stage[j] = acc
        t_stage = t + c[s] * h
        if t_stage != d_cache[0]:
            d_cache[0] = t_stage
            d_cache[1], d_cache[2], d_cache[3] = _disturbance_acceleration(t_stage, dist_p)
        rigid_body_rhs(y_stage, tau[0], tau[1], tau[2], d_cache[1], d_cache[2], d_cache[3],
                       plant_p[P_INERTIA], plant_p[P_INERTIA_INV], k[s])  # fmt: skip
    for j in range(6):
        acc = 0.0
        for s in range(stages):
            acc += b[s] * k[s, j]
        y[j] += h * acc


@jit
def _run_one(
    x0, plant_p, dist_p, ref_p, law_id, law_p, memory, a, b, c, dt, substeps, steps,
    record_every, spec, states, refs, taus, metrics,
):  # fmt: skip
    """Simulate one run; returns (status, recorded rows). Arrays are this run's slices."""
    y = x0.copy()
    ref = np.empty(9)
    tau = np.empty(3)
    k_work = np.empty((b.shape[0], 6))
    y_stage = np.empty(6)
    d_cache = np.full(4, np.nan)
    acc = np.empty(ACC_SIZE)
    metrics_start(acc)
    h = dt / substeps
    limit = plant_p[P_GIMBAL_LIMIT]
    status = _OK
    rows = 0
    for k in range(steps + 1):
        t = k * dt
        finite = True
        for j in range(6):
            if not np.isfinite(y[j]):
                finite = False
        if not finite:
            status = _DIVERGED
            break
        signal_at(t, ref_p, ref)
        control_torque(law_id, t, y, ref, law_p, memory, tau)
        if not (np.isfinite(tau[0]) and np.isfinite(tau[1]) and np.isfinite(tau[2])):
            status = _DIVERGED
            break
        if record_every > 0 and k % record_every == 0:
            states[rows, :] = y
            refs[rows, :] = ref[:3]
            taus[rows, :] = tau
            rows += 1
        metrics_update(acc, k, t, y[0] - ref[0], y[1] - ref[1], y[2] - ref[2], tau, dt, steps, spec)
        if abs(y[1]) > limit:
            status = _GIMBAL
            break
        if k == steps:
            break
        for m in range(substeps):
            _rk_step(t + m * h, y, h, tau, plant_p, dist_p, a, b, c, k_work, y_stage, d_cache)
    metrics_finish(acc, status == _OK, dt, steps, metrics)
    return status, rows


@jit(parallel=True)
def _run_batch(
    x0, plant_p, dist_p, ref_p, law_id, law_p, memory, a, b, c, dt, substeps, steps,
    record_every, spec, states, refs, taus, metrics, status, rows,
):  # fmt: skip
    """Run every row of the batch (leading axis N) in parallel; see :func:`_run_one`."""
    for i in prange(x0.shape[0]):
        status[i], rows[i] = _run_one(
            x0[i], plant_p[i], dist_p[i], ref_p[i], law_id, law_p[i], memory[i], a, b, c, dt,
            substeps, steps, record_every, spec[i], states[i], refs[i], taus[i], metrics[i],
        )  # fmt: skip


# --------------------------------------------------------------------------- packed batch API


@dataclass(frozen=True, eq=False)
class PackedBatch:
    """Everything the kernel needs, one row per run (leading axis N).

    Built by :func:`pack`; sweeps fill the rows with per-run parameters.
    """

    initial: np.ndarray  # (N, 6)
    plant: np.ndarray  # (N, PLANT_SIZE)
    disturbance: np.ndarray  # (N, DISTURBANCE_SIZE)
    reference: np.ndarray  # (N, 12)
    law_id: int
    law: np.ndarray  # (N, law size)
    memory: np.ndarray  # (N, memory size)
    spec: np.ndarray  # (N, SPEC_SIZE)

    @property
    def runs(self) -> int:
        """Number of runs N."""
        return self.initial.shape[0]


def as_initial_batch(initial) -> np.ndarray:
    """Initial states as a float array of shape (N, 6); a single (6,) state becomes N = 1."""
    x0 = np.array(initial, dtype=float)
    if x0.ndim == 1:
        x0 = x0[None, :]
    if x0.ndim != 2 or x0.shape[1] != 6:
        raise ValueError(f"initial states must have shape (6,) or (N, 6), got {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("initial states must be finite")
    return x0


def pack(plant: Plant, controller, reference, disturbance: Disturbance, initial, spec: MetricSpec):
    """Pack parameter objects into a :class:`PackedBatch` sharing them across all runs."""
    x0 = as_initial_batch(initial)
    n = x0.shape[0]

    def rows(v):
        return np.ascontiguousarray(np.broadcast_to(v, (n, *np.shape(v))), dtype=float)

    return PackedBatch(
        initial=x0,
        plant=rows(plant.packed()),
        disturbance=rows(disturbance.packed(plant.inertia)),
        reference=rows(reference.packed()),
        law_id=int(controller.law_id),
        law=rows(controller.packed()),
        memory=np.zeros((n, controller.memory_size)),
        spec=rows(spec.packed()),
    )


def run_packed(batch: PackedBatch, duration: float, method: FixedStep) -> SimResult:
    """Run a packed batch on the compiled fixed-step path."""
    steps = step_count(duration, method.dt)
    n = batch.runs
    if method.record_every:
        recorded = steps // method.record_every + 1
    else:
        recorded = 0
    need = n * recorded * 12 * 8
    if need > method.max_trajectory_bytes:
        raise ValueError(
            f"recorded trajectories would take {need / 1e9:.2f} GB "
            f"(> {method.max_trajectory_bytes / 1e9:.2f} GB): raise record_every or record none"
        )
    states = np.full((n, recorded, 6), np.nan)
    refs = np.full((n, recorded, 3), np.nan)
    taus = np.full((n, recorded, 3), np.nan)
    metrics = np.empty((n, len(METRIC_NAMES)))
    status = np.empty(n, dtype=np.int64)
    rows = np.empty(n, dtype=np.int64)
    tab = method.tableau
    _run_batch(
        batch.initial, batch.plant, batch.disturbance, batch.reference, batch.law_id, batch.law,
        batch.memory.copy(), np.ascontiguousarray(tab.a), np.ascontiguousarray(tab.b),
        np.ascontiguousarray(tab.c), float(method.dt), int(method.substeps), steps,
        int(method.record_every), batch.spec, states, refs, taus, metrics, status, rows,
    )  # fmt: skip
    stride = max(method.record_every, 1)
    time = np.arange(recorded) * stride * method.dt
    return SimResult(time, states, refs, taus, status, rows, metrics)


# --------------------------------------------------------------------------- public entry point


def simulate(
    *,
    plant: Plant,
    controller,
    reference,
    initial,
    duration: float,
    disturbance: Disturbance = NO_DISTURBANCE,
    method: FixedStep | Adaptive = FixedStep(),
    tol: float = 0.01,
) -> SimResult:
    """Simulate the closed loop of eq. (1) with ``controller`` tracking ``reference``.

    Parameters
    ----------
    plant : Plant
    controller : a controller from :mod:`prescribed.controllers`
    reference : Sinusoid or Constant
        Θd(t) in rad.
    initial : array_like, shape (6,) or (N, 6)
        Initial (Θ, ω) in rad and rad/s; one run per row.
    duration : float
        End time T in s (a multiple of ``method.dt``).
    disturbance : Disturbance
    method : FixedStep or Adaptive
    tol : float
        Settling tolerance on max|z1| in rad.

    Returns
    -------
    SimResult
        Batch-first, N runs.
    """
    spec = MetricSpec(tol=tol, deadline=getattr(controller, "deadline", None))
    if isinstance(method, Adaptive):
        from .adaptive import simulate_adaptive

        return simulate_adaptive(plant, controller, reference, disturbance, initial, duration,
                                 method, spec)  # fmt: skip
    batch = pack(plant, controller, reference, disturbance, initial, spec)
    return run_packed(batch, duration, method)


__all__ = [
    "Adaptive",
    "FixedStep",
    "PackedBatch",
    "compute_metrics",
    "pack",
    "run_packed",
    "simulate",
    "step_count",
]
