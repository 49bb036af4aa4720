"""The compiled sampled-data loop behind :func:`prescribed.sim.simulate.simulate`.

Per control instant t_k = k·dt: check the state, let the sensors measure it,
evaluate the reference and the law, pass the command through the actuator,
record, update the metrics, then integrate the plant to t_{k+1} with the
command held (the rotors' speeds follow their first-order lag exactly within
the period). A batch runs its rows in parallel; each row is independent and
deterministic.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import prange

from .._jit import jit
from ..control.law import call_law
from ..model.actuators import allocate, rotor_torque, speeds_at
from ..model.attitude import entries as matrix_entries
from ..model.attitude import matvec3, rigid_body_rhs
from ..model.reference_protocol import call_reference
from ..model.sensors import measure
from .metrics import ACC_SIZE, metrics_finish, metrics_start, metrics_update
from .result import Status

_OK, _DIVERGED, _GIMBAL = int(Status.OK), int(Status.DIVERGED), int(Status.GIMBAL_LOCK)

#: One recorded row, in order: (name, width). The only place this layout is written.
RECORD_FIELDS = (("state", 6), ("reference", 3), ("torque", 3), ("applied_torque", 3),
                 ("motor_speed", 4))  # fmt: skip
_STARTS = {name: sum(w for _, w in RECORD_FIELDS[:i]) for i, (name, _) in
           enumerate(RECORD_FIELDS)}  # fmt: skip
R_STATE, R_REFERENCE, R_TORQUE = _STARTS["state"], _STARTS["reference"], _STARTS["torque"]
R_APPLIED, R_SPEED = _STARTS["applied_torque"], _STARTS["motor_speed"]
RECORD_WIDTH = sum(w for _, w in RECORD_FIELDS)
#: Where each field of :data:`RECORD_FIELDS` lies in a row.
RECORD_SLICES = {name: slice(_STARTS[name], _STARTS[name] + w) for name, w in RECORD_FIELDS}

#: Per-run inputs, each with the run on the leading axis (N, …). ``law`` holds each run's
#: parameter record as bytes (N, itemsize), ``reference`` and ``disturbance`` the records of
#: Θd and d as bytes; ``disturbance_input`` is B of ω̇ = … + B d, row-major (N, 9);
#: ``memory`` is the law's state (N, memory_size). ``plant``, ``actuator``, ``sensors`` and
#: ``spec`` are structured arrays (N,) whose fields the loop reads by name.
Inputs = namedtuple("Inputs", "initial plant disturbance disturbance_input reference law "
                    "memory actuator sensors seeds spec")  # fmt: skip
#: Addresses of the compiled entry points every run calls: the law, Θd and d.
Entries = namedtuple("Entries", "law reference disturbance")
#: The time grid and integrator: tableau (a, b, c), control period dt (s), plant sub-steps
#: per period, number of periods, and every how many instants a row is recorded (0: none).
Grid = namedtuple("Grid", "a b c dt substeps steps record_every")
#: Outputs: recorded rows (N, R, RECORD_WIDTH), metrics (N, M), status (N,), rows (N,).
Outputs = namedtuple("Outputs", "record metrics status rows")


@jit(inline="always")
def disturbance_acceleration(t, address, dist_p, dist_b, buffer):
    """B d(t): the disturbance as an angular acceleration (rad/s²), a 3-tuple.

    ``address`` is d's entry point, ``dist_p`` its record, ``dist_b`` the 9
    row-major entries of B, ``buffer`` scratch of 9.
    """
    call_reference(address, t, dist_p, buffer)
    return matvec3(dist_b, buffer[0], buffer[1], buffer[2])


@jit(inline="always")
def plant_rhs(t, y, tau, plant_p, address, dist_p, dist_b, buffer, out):
    """Plant right-hand side with torque ``tau`` and the disturbance at time t."""
    a0, a1, a2 = disturbance_acceleration(t, address, dist_p, dist_b, buffer)
    rigid_body_rhs(y, tau[0], tau[1], tau[2], a0, a1, a2, matrix_entries(plant_p.inertia),
                   matrix_entries(plant_p.inertia_inverse), out)  # fmt: skip


@jit(inline="always")
def _rk_step(t, y, h, t_cmd, tau, act_p, speed_cmd, speed0, inertia, dist, a, b, c, work):
    """One explicit Runge-Kutta step of size h from (t, y), in place.

    The torque is ``tau`` held, or, with rotors, eq. (3) at the motor speeds
    reached ``t_stage − t_cmd`` s after the command. ``work`` bundles the stage
    derivatives (s, 6), the stage state, a cache of (time, B d) shared by equal
    stage times, and rotor scratch.
    """
    k, y_stage, d_cache, speed, tau_stage = work
    rotors = act_p.rotors
    J, J_inv = inertia
    for s in range(b.shape[0]):
        for j in range(6):
            acc = y[j]
            for m in range(s):
                acc += h * a[s, m] * k[m, j]
            y_stage[j] = acc
        t_stage = t + c[s] * h
        if t_stage != d_cache[0]:
            d_cache[0] = t_stage
            d_cache[1], d_cache[2], d_cache[3] = disturbance_acceleration(t_stage, dist[0], dist[1],
                                                                          dist[2], dist[3])
        if rotors:
            speeds_at(act_p, speed_cmd, speed0, t_stage - t_cmd, speed)
            tau_stage[0], tau_stage[1], tau_stage[2] = rotor_torque(act_p, speed)
        else:
            tau_stage[0], tau_stage[1], tau_stage[2] = tau[0], tau[1], tau[2]
        rigid_body_rhs(y_stage, tau_stage[0], tau_stage[1], tau_stage[2], d_cache[1],
                       d_cache[2], d_cache[3], J, J_inv,
                       k[s])  # fmt: skip
    for j in range(6):
        acc = 0.0
        for s in range(b.shape[0]):
            acc += b[s] * k[s, j]
        y[j] += h * acc


@jit
def run_one(inputs, i, entries, grid, outputs):
    """Simulate run ``i`` of ``inputs``; writes its rows, metrics, status and row count.

    ``entries`` holds the compiled entry points of the law and the reference
    (see :func:`prescribed.control.law.compiled_law`).
    """
    x0, plant_p = inputs.initial[i], inputs.plant[i]
    dist = (entries.disturbance, inputs.disturbance[i], inputs.disturbance_input[i], np.empty(9))
    ref_p, law_p, memory = inputs.reference[i], inputs.law[i], inputs.memory[i]
    act_p, sensor_p, spec = inputs.actuator[i], inputs.sensors[i], inputs.spec[i]
    a, b, c, dt = grid.a, grid.b, grid.c, grid.dt
    substeps, steps, record_every = grid.substeps, grid.steps, grid.record_every
    out = outputs.record[i]
    y = x0.copy()
    y_meas = np.empty(6)
    ref = np.empty(9)
    tau = np.empty(3)
    work = (np.empty((b.shape[0], 6)), np.empty(6), np.full(4, np.nan), np.empty(4), np.empty(3))
    acc = np.empty(ACC_SIZE)
    metrics_start(acc)
    history = np.empty((sensor_p.delay + 1, 6))
    perfect = sensor_p.delay == 0 and sensor_p.attitude_noise == 0.0 and (
        sensor_p.rate_noise == 0.0
    )
    next_record = 0
    rng_state = np.empty(1, dtype=np.uint64)
    rng_state[0] = inputs.seeds[i]
    rotors = act_p.rotors
    speed = np.full(4, np.nan)
    speed0 = np.empty(4)
    speed_cmd = np.empty(4)
    if rotors:  # start at hover: the speeds that give m·g and no torque
        allocate(act_p, np.zeros(3), speed)
    tau_applied = np.empty(3)
    h = dt / substeps
    limit = plant_p.gimbal_limit
    inertia = (matrix_entries(plant_p.inertia), matrix_entries(plant_p.inertia_inverse))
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
        if perfect:
            y_meas[:] = y
        else:
            history[k % history.shape[0]] = y
            measure(sensor_p, history, k, rng_state, y_meas)
        call_reference(entries.reference, t, ref_p, ref)
        call_law(entries.law, t, y_meas, ref, law_p, memory, tau)
        if not (np.isfinite(tau[0]) and np.isfinite(tau[1]) and np.isfinite(tau[2])):
            status = _DIVERGED
            break
        saturated = False
        if rotors:
            saturated = allocate(act_p, tau, speed_cmd)
            speed0[:] = speed
            speeds_at(act_p, speed_cmd, speed0, 0.0, speed)  # at t_k⁺: a lag-free motor jumps
            tau_applied[0], tau_applied[1], tau_applied[2] = rotor_torque(act_p, speed)
        else:
            tau_applied[:] = tau
        if record_every > 0 and k == next_record:
            next_record += record_every
            for j in range(6):
                out[rows, R_STATE + j] = y[j]
            for j in range(3):
                out[rows, R_REFERENCE + j] = ref[j]
                out[rows, R_TORQUE + j] = tau[j]
                out[rows, R_APPLIED + j] = tau_applied[j]
            for j in range(4):
                out[rows, R_SPEED + j] = speed[j]
            rows += 1
        metrics_update(acc, k, t, y[0] - ref[0], y[1] - ref[1], y[2] - ref[2], tau, saturated,
                       dt, steps, spec)  # fmt: skip
        if abs(y[1]) > limit:
            status = _GIMBAL
            break
        if k == steps:
            break
        for m in range(substeps):
            _rk_step(t + m * h, y, h, t, tau, act_p, speed_cmd, speed0, inertia, dist,
                     a, b, c, work)  # fmt: skip
        if rotors:
            speeds_at(act_p, speed_cmd, speed0, dt, speed)
    metrics_finish(acc, status == _OK, dt, steps, outputs.metrics[i])
    outputs.status[i] = status
    outputs.rows[i] = rows


@jit(parallel=True, nogil=True)
def run_batch(inputs, entries, grid, outputs):
    """Run every row of the batch (leading axis N) in parallel; see :func:`run_one`."""
    for i in prange(inputs.initial.shape[0]):
        run_one(inputs, i, entries, grid, outputs)
