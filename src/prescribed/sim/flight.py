"""The compiled flight loop: a 6-DOF multirotor, a position loop and an attitude law.

Per attitude instant t_k = k·dt: check the state; extract Θ from q and let the
sensors measure (Θ, ω) (:mod:`prescribed.model.sensors`); evaluate the
trajectory; every ``position_every``-th instant run the position controller on
the true (p, v, q, ω) with its memory (zero at the start, advanced only when it
runs), which gives the thrust u₁ and the law's ref (Θd, Θ̇d, Θ̈d), held in
between; call the attitude law (:func:`prescribed.control.law.call_law`,
with the kernel's guards round ``tau`` and the memory); allocate (u₁, τ) to
rotor-speed commands (:func:`prescribed.model.vehicle.allocate_thrusts`);
record; update the metrics; then integrate the 13 + n states of
:mod:`prescribed.model.rigid_body` to t_{k+1} with the method's Runge-Kutta
tableau (``substeps`` steps per period), the commands held and the motor lag
inside the state, the quaternion renormalised after every step. The wind is
evaluated at every stage time.

Metrics (:data:`METRICS`): position error ‖p − r_d‖ RMS over the instants and its
maximum (m); attitude error, the angle of R_dᵀR, arccos((tr R_dᵀR − 1)/2), RMS
and maximum (rad); the peaks of the commanded thrust (N) and of |τ_i| (N·m);
the time the allocation changed the command to fit the rotor limits (s); the
rotor shaft energy ∫ Σ_i k_m η_i³ dt (J: each rotor's drag moment times its
speed, summed by the rectangle rule over the periods); the final position error (m).
"""

from __future__ import annotations

import json
from collections import namedtuple
from dataclasses import dataclass

import numpy as np
from numba import prange

from .._jit import jit
from ..blocks.layout import records
from ..control.law import call_law, compiled_law
from ..control.position import call_position, compiled_position
from ..control.se3_attitude import rotation_entries_euler
from ..model.quaternion import euler_from_quaternion
from ..model.rigid_body import ETA, Q, multirotor_rhs, renormalise_attitude, rotation_entries
from ..model.sensors import PERFECT_SENSORS, measure
from ..model.trajectories import call_trajectory, compiled_trajectory
from ..model.vehicle import VehicleRecord, allocate_thrusts
from ..model.wind import call_wind, compiled_wind
from .kernel import _NO_BREACH, _breach, _guarded
from .result import Status

_OK, _DIVERGED, _LAW_ERROR = int(Status.OK), int(Status.DIVERGED), int(Status.LAW_ERROR)
_CRASHED, _FLYAWAY = int(Status.CRASHED), int(Status.FLYAWAY)

#: Recorded columns before the n rotor speeds ``eta_1`` … ``eta_n`` (rad/s).
COLUMNS = (
    "t",
    "x",
    "y",
    "z",
    "vx",
    "vy",
    "vz",
    "qw",
    "qx",
    "qy",
    "qz",
    "p",
    "q",
    "r",
    "phi",
    "theta",
    "psi",
    "x_ref",
    "y_ref",
    "z_ref",
    "phi_ref",
    "theta_ref",
    "psi_ref",
    "thrust",
    "tau_x",
    "tau_y",
    "tau_z",
)
#: The metrics, in the order of the loop's metric array (see the module docstring).
METRICS = (
    "position_rmse",
    "position_max_error",
    "attitude_rmse",
    "attitude_max_error",
    "thrust_peak",
    "torque_peak_x",
    "torque_peak_y",
    "torque_peak_z",
    "saturation_time",
    "energy",
    "final_position_error",
)

#: Entry-point addresses: attitude law, position controller, trajectory, wind (0: none).
FlightEntries = namedtuple("FlightEntries", "law position trajectory wind")
#: Per-run inputs: initial state (13 + n), vehicle record, block records (uint8), the law's
#: memory, the sensors' record array (1,), the noise seed (1,), the position controller's
#: memory (at least one float, of which it uses its ``memory_size``).
FlightInputs = namedtuple(
    "FlightInputs",
    "initial vehicle law position trajectory wind memory sensors seeds position_memory",
)
#: Tableau (a, b, c), attitude period dt (s), RK steps per period, periods, instants between
#: recorded rows, attitude instants per position update.
FlightGrid = namedtuple("FlightGrid", "a b c dt substeps steps record_every position_every")
#: drag on, yaw given up first, ground plane z (m, −inf: none), flyaway bound (m, inf: none).
FlightOptions = namedtuple("FlightOptions", "drag yaw_low ground flyaway")


@jit
def fly(inputs, entries, grid, options, record, metrics):
    """Run one flight; writes ``record`` rows and ``metrics``; returns (status, rows)."""
    vehicle = inputs.vehicle
    a, b, c, dt = grid.a, grid.b, grid.c, grid.dt
    n = inputs.vehicle.positions.shape[0]
    size = ETA + n
    y = inputs.initial.copy()
    stages = b.shape[0]
    k_stage = np.empty((stages, size))
    y_stage, increment = np.empty(size), np.empty(size)
    x_true, y_meas = np.empty(6), np.empty(6)
    traj, cmd, ref, wind = np.zeros(18), np.zeros(13), np.zeros(9), np.zeros(3)
    speed_cmd = np.empty(n)
    memory_size = inputs.memory.shape[0]
    memory_buffer, memory = _guarded(inputs.memory, memory_size)
    tau_buffer, tau = _guarded(np.zeros(3), 3)
    sensor_p = inputs.sensors[0]
    history = np.empty((sensor_p.delay + 1, 6))
    rng_state = np.empty(1, dtype=np.uint64)
    rng_state[0] = inputs.seeds[0]
    perfect = (
        sensor_p.delay == 0 and sensor_p.attitude_noise == 0.0 and (sensor_p.rate_noise == 0.0)
    )
    h = dt / grid.substeps
    thrust = 0.0
    sum_p2, max_p, sum_a2, max_a, peak_f, sat_time, energy = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    peak_t = np.zeros(3)
    rd = rotation_entries_euler(ref[0], ref[1], ref[2])  # R_d of the held ref
    status, rows, count, err_p = _OK, 0, 0, 0.0
    position_phase, record_phase = 0, 0  # k mod position_every, k mod record_every
    for k in range(grid.steps + 1):
        t = k * dt
        finite = True
        for j in range(size):
            if not np.isfinite(y[j]):
                finite = False
        if not finite:
            status = _DIVERGED
            break
        x_true[0], x_true[1], x_true[2] = euler_from_quaternion(y[Q], y[Q + 1], y[Q + 2], y[Q + 3])
        x_true[3], x_true[4], x_true[5] = y[Q + 4], y[Q + 5], y[Q + 6]
        if perfect:
            y_meas[:] = x_true
        else:
            history[k % history.shape[0]] = x_true
            measure(sensor_p, history, k, rng_state, y_meas)
        call_trajectory(entries.trajectory, t, inputs.trajectory, traj)
        if position_phase == 0:
            # the entry reads (p, v, q, ω), the first ETA entries of y
            call_position(
                entries.position, t, y, traj, inputs.position, inputs.position_memory, cmd
            )
            thrust = cmd[0]
            for j in range(9):
                ref[j] = cmd[1 + j]
            rd = rotation_entries_euler(ref[0], ref[1], ref[2])
        position_phase += 1
        if position_phase == grid.position_every:
            position_phase = 0
        raised = call_law(entries.law, t, y_meas, ref, inputs.law, memory, tau) != 0
        if (
            raised
            or _breach(tau_buffer, 3) != _NO_BREACH
            or (_breach(memory_buffer, memory_size) != _NO_BREACH)
        ):
            status = _LAW_ERROR
            break
        if not (
            np.isfinite(tau[0])
            and np.isfinite(tau[1])
            and np.isfinite(tau[2])
            and np.isfinite(thrust)
        ):
            status = _DIVERGED
            break
        saturated = allocate_thrusts(vehicle, thrust, tau, options.yaw_low, speed_cmd)
        if vehicle.tau_m == 0.0:  # lag-free motors: the speeds are the commands
            for i in range(n):
                y[ETA + i] = speed_cmd[i]
        # metrics at t_k
        e0, e1, e2 = y[0] - traj[0], y[1] - traj[1], y[2] - traj[2]
        err_p = np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        r = rotation_entries(y[Q], y[Q + 1], y[Q + 2], y[Q + 3])
        trace = 0.0
        for j in range(9):
            trace += rd[j] * r[j]
        err_a = np.arccos(min(1.0, max(-1.0, 0.5 * (trace - 1.0))))
        sum_p2 += err_p * err_p
        sum_a2 += err_a * err_a
        max_p, max_a = max(max_p, err_p), max(max_a, err_a)
        peak_f = max(peak_f, abs(thrust))
        for j in range(3):
            peak_t[j] = max(peak_t[j], abs(tau[j]))
        count += 1
        if k < grid.steps:
            power = 0.0
            for i in range(n):
                power += vehicle.k_m * y[ETA + i] ** 3
            energy += power * dt
            if saturated:
                sat_time += dt
        if grid.record_every > 0 and record_phase == 0:
            record[rows, 0] = t
            for j in range(13):
                record[rows, 1 + j] = y[j]
            for j in range(3):
                record[rows, 14 + j] = x_true[j]
                record[rows, 17 + j] = traj[j]
                record[rows, 20 + j] = ref[j]
                record[rows, 24 + j] = tau[j]
            record[rows, 23] = thrust
            for i in range(n):
                record[rows, 27 + i] = y[ETA + i]
            rows += 1
        record_phase += 1
        if record_phase == grid.record_every:
            record_phase = 0
        if y[2] < options.ground:
            status = _CRASHED
            break
        if err_p > options.flyaway:
            status = _FLYAWAY
            break
        if k == grid.steps:
            break
        for m in range(grid.substeps):
            t0 = t + m * h
            # y + h Σ_q a_sq k_q and then Σ_s b_s k_s, the terms added in the order of q and
            # of s, a whole row of the state at a time
            for s in range(stages):
                for j in range(size):
                    y_stage[j] = y[j]
                for q in range(s):
                    weight = h * a[s, q]
                    for j in range(size):
                        y_stage[j] += weight * k_stage[q, j]
                if entries.wind != 0:
                    call_wind(entries.wind, t0 + c[s] * h, inputs.wind, wind)
                multirotor_rhs(y_stage, speed_cmd, vehicle, wind, options.drag, k_stage[s])
            for j in range(size):
                increment[j] = 0.0
            for s in range(stages):
                for j in range(size):
                    increment[j] += b[s] * k_stage[s, j]
            for j in range(size):
                y[j] += h * increment[j]
            renormalise_attitude(y)
    for j in range(memory_size):
        inputs.memory[j] = memory[j]
    count = max(count, 1)
    metrics[0], metrics[1] = np.sqrt(sum_p2 / count), max_p
    metrics[2], metrics[3] = np.sqrt(sum_a2 / count), max_a
    metrics[4], metrics[5], metrics[6], metrics[7] = peak_f, peak_t[0], peak_t[1], peak_t[2]
    metrics[8], metrics[9], metrics[10] = sat_time, energy, err_p
    return status, rows


#: Per-run inputs stacked on a leading axis N: the fields of ``FlightInputs``, with the
#: vehicle's (``VehicleRecord``) in place of ``vehicle`` (a parallel loop takes no nested
#: tuple).
BatchInputs = namedtuple(
    "BatchInputs",
    (
        "initial",
        *VehicleRecord._fields,
        "law",
        "position",
        "trajectory",
        "wind",
        "memory",
        "sensors",
        "seeds",
        "position_memory",
    ),
)


def stack_runs(runs) -> BatchInputs:
    """``FlightInputs`` of N runs (same shapes) stacked into one :data:`BatchInputs`."""

    def stacked(values):
        return np.ascontiguousarray(np.stack([np.asarray(v) for v in values]))

    vehicles = [r.vehicle for r in runs]
    fields = {
        name: stacked([getattr(r, name) for r in runs])
        for name in FlightInputs._fields
        if name not in ("vehicle", "sensors", "seeds")
    }
    fields.update(
        {
            name: stacked([np.asarray(getattr(v, name), dtype=float) for v in vehicles])
            for name in VehicleRecord._fields
        }
    )
    fields["sensors"] = np.concatenate([np.asarray(r.sensors) for r in runs])
    fields["seeds"] = np.concatenate([r.seeds for r in runs])
    return BatchInputs(**fields)


@jit
def fly_run(inputs, i, entries, grid, options, metrics, status, records, rows):
    """Fly run ``i`` of a batch with :func:`fly`, its rows into ``records[i]``."""
    v = inputs
    vehicle = VehicleRecord(
        v.mass[i],
        v.inertia[i],
        v.inertia_inverse[i],
        v.positions[i],
        v.directions[i],
        v.k_eta[i],
        v.k_m[i],
        v.tau_m[i],
        v.thrust_min[i],
        v.thrust_max[i],
        v.drag[i],
        v.allocation_inverse[i],
    )
    run = FlightInputs(
        inputs.initial[i],
        vehicle,
        inputs.law[i],
        inputs.position[i],
        inputs.trajectory[i],
        inputs.wind[i],
        inputs.memory[i],
        inputs.sensors[i : i + 1],
        inputs.seeds[i : i + 1],
        inputs.position_memory[i],
    )
    status[i], rows[i] = fly(run, entries, grid, options, records[i], metrics[i])


@jit(parallel=True, nogil=True)
def fly_batch(inputs, entries, grid, options, metrics, status, records, rows):
    """Fly every run (leading axis N) in parallel: ``metrics[i]``, ``status[i]``, and with
    ``grid.record_every`` > 0 ``rows[i]`` rows of ``records[i]`` (shape (N, R, columns))."""
    for i in prange(inputs.initial.shape[0]):
        fly_run(inputs, i, entries, grid, options, metrics, status, records, rows)


def run_batch(inputs, entries, grid, options, columns: int, threads: int | None = None):
    """Run :func:`fly_batch` with Numba's thread count set to ``threads`` (restored).

    Returns
    -------
    metrics : ndarray (N, len(METRICS)); status : ndarray of int (N,);
    records : ndarray (N, R, columns), NaN past each run's rows; rows : ndarray of int (N,)
    """
    import numba

    n = inputs.initial.shape[0]
    kept = grid.steps // grid.record_every + 1 if grid.record_every > 0 else 1
    metrics, status = np.zeros((n, len(METRICS))), np.zeros(n, dtype=np.int64)
    records, rows = np.empty((n, kept, columns)), np.zeros(n, dtype=np.int64)
    before = numba.get_num_threads()
    most = numba.config.NUMBA_NUM_THREADS
    numba.set_num_threads(before if threads is None else max(1, min(int(threads), most)))
    try:
        fly_batch(inputs, entries, grid, options, metrics, status, records, rows)
    finally:
        numba.set_num_threads(before)
    for i in range(n):
        records[i, rows[i] :] = np.nan
    return metrics, status, records, rows


@dataclass(frozen=True, eq=False)
class FlightResult:
    """One flight: the recorded rows and the metrics.

    Attributes
    ----------
    record : ndarray, shape (R, len(COLUMNS) + n)
        One row per recorded instant, columns :attr:`columns`.
    metrics : dict
        :data:`METRICS` by name, plus ``status``.
    status : str
        ``ok``, ``diverged``, ``law_error``, ``crashed`` or ``flyaway``.
    """

    record: np.ndarray
    metrics: dict
    status: str
    rotors: int

    @property
    def columns(self) -> tuple[str, ...]:
        """Column names of :attr:`record`."""
        return COLUMNS + tuple(f"eta_{i + 1}" for i in range(self.rotors))

    def column(self, name: str) -> np.ndarray:
        """One recorded column by name, shape (R,)."""
        return self.record[:, self.columns.index(name)]

    @property
    def time(self) -> np.ndarray:
        """Recorded instants, s."""
        return self.column("t")

    @property
    def position(self) -> np.ndarray:
        """World position (R, 3), m."""
        return self.record[:, 1:4]

    def metrics_of(self, index: int = 0) -> dict:
        """The metrics and status (one run: ``index`` 0)."""
        if index != 0:
            raise IndexError("a flight result holds one run")
        return dict(self.metrics)

    def write_csv(self, handle) -> None:
        """Write the record as ``trajectory.csv`` (a header of :attr:`columns`, then the rows,
        10 significant digits) to a binary file ``handle``."""
        handle.write((",".join(self.columns) + "\n").encode())
        np.savetxt(handle, self.record, delimiter=",", fmt="%.10g")

    def save(self, folder) -> None:
        """Write ``trajectory.csv``, ``metrics.json`` and ``result.npz`` into ``folder``."""
        from pathlib import Path

        from ..output.files import atomic_files

        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        names = ("trajectory.csv", "metrics.json", "result.npz")
        with atomic_files(folder, names) as handles:
            self.write_csv(handles["trajectory.csv"])
            handles["metrics.json"].write(json.dumps(self.metrics, indent=2).encode() + b"\n")
            np.savez(handles["result.npz"], record=self.record, columns=np.array(self.columns))


def flight_grid(tableau, dt, substeps, steps, record_every, position_every) -> FlightGrid:
    """The loop's grid: ``tableau``'s (a, b, c), period ``dt`` (s), RK ``substeps`` per
    period, ``steps`` periods, a row every ``record_every`` instants (0: none), the
    position loop every ``position_every`` instants."""
    return FlightGrid(
        np.ascontiguousarray(tableau.a),
        np.ascontiguousarray(tableau.b),
        np.ascontiguousarray(tableau.c),
        float(dt),
        int(substeps),
        int(steps),
        int(record_every),
        int(position_every),
    )


def flight_options(drag, yaw_low, ground, flyaway) -> FlightOptions:
    """The loop's options; ``ground`` and ``flyaway`` None for none (m)."""
    return FlightOptions(
        bool(drag),
        bool(yaw_low),
        -np.inf if ground is None else float(ground),
        np.inf if flyaway is None else float(flyaway),
    )


def simulate_flight(
    vehicle,
    law,
    position,
    trajectory,
    initial,
    duration,
    *,
    wind=None,
    tableau=None,
    dt=1e-3,
    substeps=1,
    position_every=1,
    record_every=1,
    drag=False,
    yaw_low=True,
    ground=None,
    flyaway=None,
    sensors=PERFECT_SENSORS,
    noise_run=0,
) -> FlightResult:
    """Fly ``vehicle`` along ``trajectory`` with a position controller and an attitude law.

    Parameters
    ----------
    vehicle : prescribed.model.vehicle.Vehicle
    law : a law instance, bound to the vehicle (the inner loop)
    position : a position-controller instance (:mod:`prescribed.control.position`)
    trajectory : a trajectory instance (:mod:`prescribed.model.trajectories`)
    initial : array_like, shape (13 + n,)
        (p, v, q, ω, η): m, m/s, unit quaternion (w, x, y, z), rad/s, rad/s.
    duration : float
        s, a whole number of periods ``dt``.
    wind : a wind block (``velocity(t, p, out)``), optional
    tableau : prescribed.sim.integrators.Tableau, optional
        Default RK4.
    dt : float
        Attitude period, s.
    substeps : int
        RK steps per period.
    position_every : int
        Attitude instants per position update.
    record_every : int
        Attitude instants per recorded row.
    drag : bool
        Parasitic drag on.
    yaw_low : bool
        Allocation gives up yaw first (else every rotor is clipped alike).
    ground, flyaway : float, optional
        Ground plane z (m) below which the run ends ``crashed``; position error (m) beyond
        which it ends ``flyaway``.
    sensors : prescribed.model.sensors.Sensors
    noise_run : int
        The sensors' noise is run ``noise_run``'s stream of ``sensors.seed``
        (:func:`~prescribed.model.sensors.run_seeds`).
    """
    from .integrators import RK4

    tableau = RK4 if tableau is None else tableau
    steps = round(duration / dt)
    made_law, made_pos, made_traj = (
        compiled_law(law),
        compiled_position(position),
        compiled_trajectory(trajectory),
    )
    wind_address, wind_row = 0, np.zeros(8, dtype=np.uint8)
    blocks = [made_law, made_pos, made_traj]
    if wind is not None:
        made_wind = compiled_wind(wind)
        blocks.append(made_wind)
        wind_address, wind_row = made_wind.address, np.array(made_wind.layout.row(wind))
    entries = FlightEntries(made_law.address, made_pos.address, made_traj.address, wind_address)
    initial = np.array(initial, dtype=float)
    if initial.shape != (ETA + vehicle.rotors,):
        raise ValueError(
            f"initial must have {ETA + vehicle.rotors} entries (p, v, q, ω, η), "
            f"got shape {initial.shape}"
        )
    inputs = FlightInputs(
        initial,
        vehicle.as_record(),
        np.array(made_law.layout.row(law)),
        np.array(made_pos.layout.row(position)),
        np.array(made_traj.layout.row(trajectory)),
        wind_row,
        np.zeros(made_law.memory_size),
        records([sensors]),
        sensors.seeds_of([noise_run]),
        np.zeros(max(made_pos.memory_size, 1)),
    )
    grid = flight_grid(tableau, dt, substeps, steps, record_every, position_every)
    options = flight_options(drag, yaw_low, ground, flyaway)
    metrics, codes, recorded, counts = run_batch(
        stack_runs([inputs]), entries, grid, options, len(COLUMNS) + vehicle.rotors, threads=1
    )
    metrics, status, record, rows = metrics[0], int(codes[0]), recorded[0], int(counts[0])
    for block in blocks[1:]:
        block.raise_errors()
    label = Status(status).label
    values = {name: float(v) for name, v in zip(METRICS, metrics, strict=True)}
    values["status"] = label
    if status == _LAW_ERROR:
        values["message"] = f"{type(law).__name__}.torque raised or wrote outside tau"
    record = record if rows == record.shape[0] else record[:rows].copy()
    return FlightResult(record, values, label, vehicle.rotors)
