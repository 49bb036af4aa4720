"""Adaptive continuous-time reference solution with SciPy, split at the prescribed time.

The law is evaluated continuously (no hold). The first segment ends at
ts − guard and the second starts at ts, so that no solver step straddles the
switch of eqs. (17) and (21) and the pre-ts branch is never asked for t ≥ ts.

Trajectories and metrics are read on the dt output grid, except the peak
torques (``peak_torque``, ``peak_torque_1..3``): they are the max of |τ| over
the grid and over every step the solver accepted (both segments). A law whose
torque grows without bound as t → ts, as eqs. (17) and (21) do, peaks between
grid points, at the solver's last step before ts, ts − guard. Only accepted
steps count: the stages of a rejected step are trial states off the solution,
where the law's torque can be arbitrary (even infinite).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._jit import jit
from ..control.law import call_law
from ..model.quaternion import quaternion_to_euler, wrap_angles
from ..model.reference_protocol import call_reference
from ..model.sensors import PERFECT_SENSORS
from .grid import check_dt, step_count
from .kernel import observe, plant_rhs
from .metrics import M_PEAK, M_PEAK_AXIS, METRIC_NAMES, MetricSpec, compute_metrics
from .result import SimResult, Status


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
        across the gap, an error of order switch_guard·|ẋ|. The peak torque
        metrics count the solver's accepted steps, so for a law whose torque
        is unbounded as t → ts they read it near ts − switch_guard.
    """

    dt: float = 1e-3
    rtol: float = 1e-9
    atol: float = 1e-11
    solver: str = "DOP853"
    switch_guard: float = 1e-9

    def __post_init__(self) -> None:
        check_dt(self.dt)
        object.__setattr__(self, "dt", float(self.dt))
        for name in ("rtol", "atol", "switch_guard"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v!r}")

    def admits(self, actuator, sensors) -> None:
        """Raise ValueError unless the loop is ideal: the solve has no rotors, delay or noise."""
        if actuator.has_rotors or sensors != PERFECT_SENSORS:
            raise ValueError("the adaptive method needs an ideal actuator and perfect sensors")

    def run(self, batch, duration: float) -> SimResult:
        """Solve every run of ``batch`` (a :class:`~prescribed.sim.simulate.PackedBatch`) for
        ``duration`` s; output on the dt grid."""
        return simulate_adaptive(batch, duration, self)


def _metric_spec(record) -> MetricSpec:
    """The :class:`MetricSpec` a packed spec record holds."""
    deadline = float(record["deadline_time"])
    return MetricSpec(
        tol=float(record["tol"]),
        deadline=None if math.isnan(deadline) else deadline,
        steady_delay=float(record["steady_delay"]),
    )


@jit
def _law_state(y, quaternion):
    """(Θ, ω) the law sees from the plant state ``y`` (6 or 7 entries; q normalised first)."""
    x = np.empty(6)
    if quaternion:
        z = y.copy()
        n = np.sqrt(z[0] * z[0] + z[1] * z[1] + z[2] * z[2] + z[3] * z[3])
        z[:4] /= n
        observe(z, True, x)
    else:
        observe(y, False, x)
    return x


@jit
def closed_loop_rhs(t, y, plant_p, dist, ref_p, entries, law_p, memory, quaternion, out):
    """Continuous-time closed-loop right-hand side ẏ = f(t, y) written into ``out`` (6 or 7)."""
    ref = np.empty(9)
    tau = np.empty(3)
    call_reference(entries.reference, t, ref_p, ref)
    if call_law(entries.law, t, _law_state(y, quaternion), ref, law_p, memory, tau) != 0:
        tau[:] = np.nan  # the law raised: the solve stops as diverged
    plant_rhs(t, y, tau, plant_p, entries.disturbance, dist[0], dist[1], np.empty(9), out)


@jit
def _torques_at(time, states, ref_p, entries, law_p, memory, quaternion, refs, taus):
    """Θd and the law's torque at each (time[k], states[k]), into ``refs`` and ``taus``."""
    ref = np.empty(9)
    tau = np.empty(3)
    for k in range(time.shape[0]):
        call_reference(entries.reference, time[k], ref_p, ref)
        refs[k] = ref[:3]
        x = _law_state(np.ascontiguousarray(states[k]), quaternion)
        if call_law(entries.law, time[k], x, ref, law_p, memory, tau) != 0:
            tau[:] = np.nan
        taus[k] = tau


def _segments(duration, deadline, guard):
    if deadline is not None and 0.0 < deadline < duration:
        return [(0.0, max(deadline - guard, 0.0), deadline), (deadline, duration, np.inf)]
    return [(0.0, duration, np.inf)]


def peak_torque(
    time: np.ndarray, torque: np.ndarray, step_time: np.ndarray, step_torque: np.ndarray
) -> tuple[np.ndarray, float]:
    """Per-axis max |τ| over the output grid and the solver's accepted steps, and when.

    Parameters
    ----------
    time : ndarray, shape (R,)
        Output grid, s.
    torque : ndarray, shape (R, 3)
        The law's torque on the grid, N·m.
    step_time : ndarray, shape (S,)
        Times of the accepted solver steps (both segments), s.
    step_torque : ndarray, shape (S, 3)
        The law's torque there, N·m; non-finite rows are skipped (a run whose
        law gave one has diverged).

    Returns
    -------
    peaks : ndarray, shape (3,)
        max |τ_i| over both, N·m.
    t_peak : float
        Time of the overall max, s: the first grid instant reaching it unless
        a step exceeds it (NaN with neither grid rows nor steps).
    """
    grid = np.abs(torque).max(axis=0) if time.size else np.zeros(3)
    finite = np.all(np.isfinite(step_torque), axis=1)
    step_time, step_torque = step_time[finite], np.abs(step_torque[finite])
    steps = step_torque.max(axis=0) if step_time.size else np.zeros(3)
    if step_time.size and steps.max() > grid.max():
        t_peak = step_time[np.argmax(step_torque.max(axis=1))]
    else:
        t_peak = time[np.argmax(np.abs(torque).max(axis=1))] if time.size else np.nan
    return np.maximum(grid, steps), float(t_peak)


def _solve_one(batch, i, duration, method, time):
    """Solve run ``i`` on ``time``.

    Returns (status, valid rows, plant states on ``time``, accepted step times
    (S,) and plant states (S, 6 or 7) of both segments, finite ones only).
    """
    from scipy.integrate import solve_ivp

    inputs = batch.inputs
    quaternion = batch.quaternion_plant
    size = inputs.initial.shape[1]
    dist = (inputs.disturbance[i], inputs.disturbance_input[i])
    args = (
        inputs.plant[i],
        dist,
        inputs.reference[i],
        batch.entries,
        inputs.law[i],
        inputs.memory[i].copy(),
        quaternion,
    )
    out = np.empty(size)

    def rhs(t, x):
        closed_loop_rhs(t, np.ascontiguousarray(x, dtype=float), *args, out)
        for block in batch.blocks:
            block.raise_errors()
        return out.copy()

    limit = float(inputs.plant[i]["gimbal_limit"])
    singular_law = bool(batch.entries.law_singular)

    def gimbal(t, x):  # the Euler plant's singularity, or a singular law's on the quaternion one
        if not quaternion:
            return limit - abs(x[1])
        return limit - abs(quaternion_to_euler(x[:4])[1]) if singular_law else 1.0

    gimbal.terminal = True
    stop_status = Status.LAW_SINGULAR if quaternion else Status.GIMBAL_LOCK
    deadline = float(inputs.spec[i]["deadline_time"])
    deadline = None if np.isnan(deadline) else float(deadline)
    states = np.full((time.size, size), np.nan)
    x = inputs.initial[i].copy()
    status = Status.OK
    step_t, step_x = [], []
    for t0, t1, t_next in _segments(duration, deadline, method.switch_guard):
        mask = (time >= t0) & (time < t_next) if np.isfinite(t_next) else (time >= t0)
        if t1 > t0:
            with np.errstate(all="ignore"):
                sol = solve_ivp(
                    rhs,
                    (t0, t1),
                    x,
                    method=method.solver,
                    rtol=method.rtol,
                    atol=method.atol,
                    dense_output=True,
                    events=gimbal,
                )
            finite = np.all(np.isfinite(sol.y), axis=0)
            step_t.append(sol.t[finite])
            step_x.append(sol.y.T[finite])
            if sol.status == -1:
                status = Status.STEP_FAILED
            elif sol.status == 1:
                status = stop_status
            t_end = sol.t[-1]
            pts = np.clip(time[mask], t0, t_end)
            keep = np.ones(pts.shape, bool) if status is Status.OK else time[mask] <= t_end
            idx = np.flatnonzero(mask)[keep]
            states[idx] = sol.sol(pts[keep]).T
            x = sol.y[:, -1].copy()
        else:
            states[mask] = x
        if not np.all(np.isfinite(x)):
            status = Status.DIVERGED
        if status is not Status.OK:
            break
    finite_rows = np.all(np.isfinite(states), axis=1)
    rows = int(np.argmin(finite_rows)) if not finite_rows.all() else time.size
    if rows < time.size and status is Status.OK:
        status = Status.DIVERGED
    step_t = np.concatenate(step_t) if step_t else np.empty(0)
    step_x = np.ascontiguousarray(np.concatenate(step_x)) if step_x else np.empty((0, size))
    return status, rows, states, step_t, step_x


def simulate_adaptive(batch, duration: float, method: Adaptive) -> SimResult:
    """Adaptive counterpart of :func:`prescribed.sim.simulate.run_packed`; output on the dt
    grid, the metrics read with the batch's (shared) settings."""
    memory = batch.law.memory_size
    if memory:
        raise ValueError(
            f"simulation.method: the adaptive method needs a law without memory; "
            f"{batch.law.cls.__name__} keeps {memory} floats"
        )
    steps = step_count(duration, method.dt)
    time = np.arange(steps + 1) * method.dt
    spec = _metric_spec(batch.inputs.spec[0])
    n = batch.runs
    quaternion = batch.quaternion_plant
    states = np.full((n, time.size, 6), np.nan)
    attitudes = np.full((n, time.size, 4), np.nan) if quaternion else None
    refs = np.full((n, time.size, 3), np.nan)
    taus = np.full((n, time.size, 3), np.nan)
    metrics = np.empty((n, len(METRIC_NAMES)))
    status = np.empty(n, dtype=np.int64)
    rows = np.empty(n, dtype=np.int64)
    for i in range(n):
        st, r, xs, step_t, step_x = _solve_one(batch, i, duration, method, time)
        if attitudes is not None:
            attitudes[i, :r] = xs[:r, :4] / np.linalg.norm(xs[:r, :4], axis=1, keepdims=True)
            states[i, :r, :3] = quaternion_to_euler(attitudes[i, :r])
            states[i, :r, 3:] = xs[:r, 4:]
        else:
            states[i, :r] = xs[:r]
        inputs = batch.inputs
        law = (
            inputs.reference[i],
            batch.entries,
            inputs.law[i],
            inputs.memory[i].copy(),
            quaternion,
        )
        _torques_at(time[:r], xs[:r], *law, refs[i, :r], taus[i, :r])
        step_tau = np.empty((step_t.size, 3))
        _torques_at(step_t, step_x, *law, np.empty((step_t.size, 3)), step_tau)
        batch.law.raise_errors()
        status[i], rows[i] = int(st), r
        error = states[i, :r, :3] - refs[i, :r]
        if quaternion:
            error = wrap_angles(error)
        metrics[i] = compute_metrics(
            time[:r], error, taus[i, :r], method.dt, spec, steps=steps, completed=st is Status.OK
        )
        peaks, _ = peak_torque(time[:r], taus[i, :r], step_t, step_tau)
        metrics[i, M_PEAK_AXIS : M_PEAK_AXIS + 3] = peaks
        metrics[i, M_PEAK] = peaks.max()
    return SimResult(
        time,
        states,
        refs,
        taus,
        status,
        rows,
        metrics,
        taus.copy(),
        np.full((n, time.size, 4), np.nan),
        recorded_quaternion=attitudes,
        quaternion_plant=quaternion,
    )
