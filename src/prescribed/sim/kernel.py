"""The compiled sampled-data loop behind :func:`prescribed.sim.simulate.simulate`.

Per control instant t_k = k·dt: check the state, let the sensors measure it,
evaluate the reference and the law, pass the command through the actuator,
record, update the metrics, then integrate the plant to t_{k+1} with the
command held (the rotors' speeds follow their first-order lag exactly within
the period). A batch runs its rows in parallel; each row is independent and
deterministic.

The integrated state is (Θ, ω), 6 entries, on the Euler plant and (q, ω), 7
entries, on the quaternion plant, whose quaternion is renormalised after every
Runge-Kutta step (a projection: the drift of ‖q‖ stays at rounding level).
Sensors, law, records and metrics always see (Θ, ω); on the quaternion plant
Θ is extracted from q (:func:`prescribed.model.quaternion.euler_from_quaternion`)
and the tracking error Θ − Θd is wrapped into (−π, π].
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import prange

from .._jit import jit
from ..blocks.layout import enum_code
from ..control.law import call_law
from ..model.actuators import allocate, rotor_torque, speeds_at
from ..model.attitude import entries as matrix_entries
from ..model.attitude import matvec3, rigid_body_rhs
from ..model.plant import PlantModel
from ..model.quaternion import (
    euler_from_quaternion,
    quaternion_body_rhs,
    renormalise,
    wrap_angle,
)
from ..model.reference_protocol import call_reference
from ..model.sensors import measure_row
from .metrics import ACC_SIZE, metrics_finish, metrics_start, metrics_update
from .result import Status

_OK, _DIVERGED, _GIMBAL = int(Status.OK), int(Status.DIVERGED), int(Status.GIMBAL_LOCK)
_SINGULAR = int(Status.LAW_SINGULAR)
_LAW_ERROR, _TIMEOUT = int(Status.LAW_ERROR), int(Status.TIMEOUT)
_QUATERNION = enum_code(PlantModel.QUATERNION)

#: One recorded row, in order: (name, width). The only place this layout is written.
RECORD_FIELDS = (
    ("state", 6),
    ("reference", 3),
    ("torque", 3),
    ("applied_torque", 3),
    ("motor_speed", 4),
    ("quaternion", 4),
)
_STARTS = {name: sum(w for _, w in RECORD_FIELDS[:i]) for i, (name, _) in enumerate(RECORD_FIELDS)}
R_STATE, R_REFERENCE, R_TORQUE = _STARTS["state"], _STARTS["reference"], _STARTS["torque"]
R_APPLIED, R_SPEED, R_QUATERNION = (
    _STARTS["applied_torque"],
    _STARTS["motor_speed"],
    _STARTS["quaternion"],
)
RECORD_WIDTH = sum(w for _, w in RECORD_FIELDS)
#: Where each field of :data:`RECORD_FIELDS` lies in a row.
RECORD_SLICES = {name: slice(_STARTS[name], _STARTS[name] + w) for name, w in RECORD_FIELDS}

#: Per-run inputs, each with the run on the leading axis (N, …). ``initial`` is (N, 6) on the
#: Euler plant and (N, 7), (q, ω), on the quaternion plant. ``law`` holds each run's
#: parameter record as bytes (N, itemsize), ``reference`` and ``disturbance`` the records of
#: Θd and d as bytes; ``disturbance_input`` is B of ω̇ = … + B d, row-major (N, 9);
#: ``memory`` is the law's state (N, memory_size). ``plant``, ``actuator``, ``sensors`` and
#: ``spec`` are structured arrays (N,) whose fields the loop reads by name.
Inputs = namedtuple(
    "Inputs",
    "initial plant disturbance disturbance_input reference law memory actuator sensors seeds spec",
)
#: Addresses of the compiled entry points every run calls: the law, Θd and d; and whether
#: the law is singular at |θ| = π/2 (1) or not (0).
Entries = namedtuple("Entries", "law reference disturbance law_singular")
#: The time grid and integrator: tableau (a, b, c), control period dt (s), plant sub-steps
#: per period, number of periods, and every how many instants a row is recorded (0: none).
Grid = namedtuple("Grid", "a b c dt substeps steps record_every")
#: Outputs: recorded rows (N, R, RECORD_WIDTH), metrics (N, M), status (N,), rows (N,), and
#: what a run that ended ``law_error`` saw (N, FAULT_WIDTH), see :data:`FAULT_FIELDS`.
Outputs = namedtuple("Outputs", "record metrics status rows fault")
#: ``stop`` (int64, (1,)): set non-zero from another thread, it ends every run still going at
#: its next control instant with status ``timeout``.
Control = namedtuple("Control", "stop")

#: A law's fault, the first column of :data:`FAULT_FIELDS`: it raised an exception, or wrote
#: outside ``tau`` or outside its memory.
FAULT_RAISED, FAULT_TAU, FAULT_MEMORY = 1, 2, 3
#: One run's fault record, in order: (name, width): the kind, the time (s), the index written
#: (relative to the array's start; 0 for a raise), and the law's inputs x and ref.
FAULT_FIELDS = (("kind", 1), ("t", 1), ("index", 1), ("x", 6), ("ref", 9))
FAULT_WIDTH = sum(w for _, w in FAULT_FIELDS)
#: Guard values on either side of ``tau`` and of the memory, checked after every call.
GUARD, SENTINEL = 16, -7.25e300
_NO_BREACH = -(1 << 62)


@jit(inline="always")
def disturbance_acceleration(t, address, dist_p, dist_b, buffer):
    """B d(t): the disturbance as an angular acceleration (rad/s²), a 3-tuple.

    ``address`` is d's entry point, ``dist_p`` its record, ``dist_b`` the 9
    row-major entries of B, ``buffer`` scratch of 9.
    """
    call_reference(address, t, dist_p, buffer)
    return matvec3(dist_b, buffer[0], buffer[1], buffer[2])


@jit(inline="always")
def body_rhs(y, tau0, tau1, tau2, a0, a1, a2, J, J_inv, quaternion, out):
    """The rigid body's right-hand side on either plant (``quaternion``: y is (q, ω))."""
    if quaternion:
        quaternion_body_rhs(y, tau0, tau1, tau2, a0, a1, a2, J, J_inv, out)
    else:
        rigid_body_rhs(y, tau0, tau1, tau2, a0, a1, a2, J, J_inv, out)


@jit(inline="always")
def observe(y, quaternion, out):
    """(Θ, ω) of the plant state ``y`` into ``out`` (6,): a copy, or Θ extracted from q."""
    if quaternion:
        out[0], out[1], out[2] = euler_from_quaternion(y[0], y[1], y[2], y[3])
        out[3], out[4], out[5] = y[4], y[5], y[6]
    else:
        for j in range(6):
            out[j] = y[j]


@jit(inline="always")
def plant_rhs(t, y, tau, plant_p, address, dist_p, dist_b, buffer, out):
    """Plant right-hand side with torque ``tau`` and the disturbance at time t."""
    a0, a1, a2 = disturbance_acceleration(t, address, dist_p, dist_b, buffer)
    body_rhs(
        y,
        tau[0],
        tau[1],
        tau[2],
        a0,
        a1,
        a2,
        matrix_entries(plant_p.inertia),
        matrix_entries(plant_p.inertia_inverse),
        plant_p.model == _QUATERNION,
        out,
    )


@jit(inline="always")
def _rk_step(
    t, y, h, t_cmd, tau, act_p, speed_cmd, speed0, inertia, dist, a, b, c, work, quaternion, n
):
    """One explicit Runge-Kutta step of size h from (t, y), in place (q renormalised).

    ``quaternion`` and the state size ``n`` (6 or 7) are constants of the
    caller's compiled loop, so that each plant gets loops of fixed length.

    The torque is ``tau`` held, or, with rotors, eq. (3) at the motor speeds
    reached ``t_stage − t_cmd`` s after the command. ``work`` bundles the stage
    derivatives (s, 6), the stage state, a cache of (time, B d) shared by equal
    stage times, and rotor scratch.
    """
    k, y_stage, d_cache, speed, tau_stage = work
    rotors = act_p.rotors
    J, J_inv = inertia
    for s in range(b.shape[0]):
        for j in range(n):
            acc = y[j]
            for m in range(s):
                acc += h * a[s, m] * k[m, j]
            y_stage[j] = acc
        t_stage = t + c[s] * h
        if t_stage != d_cache[0]:
            d_cache[0] = t_stage
            d_cache[1], d_cache[2], d_cache[3] = disturbance_acceleration(
                t_stage, dist[0], dist[1], dist[2], dist[3]
            )
        if rotors:
            speeds_at(act_p, speed_cmd, speed0, t_stage - t_cmd, speed)
            tau_stage[0], tau_stage[1], tau_stage[2] = rotor_torque(act_p, speed)
        else:
            tau_stage[0], tau_stage[1], tau_stage[2] = tau[0], tau[1], tau[2]
        body_rhs(
            y_stage,
            tau_stage[0],
            tau_stage[1],
            tau_stage[2],
            d_cache[1],
            d_cache[2],
            d_cache[3],
            J,
            J_inv,
            quaternion,
            k[s],
        )
    for j in range(n):
        acc = 0.0
        for s in range(b.shape[0]):
            acc += b[s] * k[s, j]
        y[j] += h * acc
    if quaternion:
        renormalise(y)


@jit(inline="always")
def _guarded(values, size):
    """A buffer of ``size`` floats between :data:`GUARD` guard values on either side; the
    buffer and its middle (the array the law is given)."""
    buffer = np.full(size + 2 * GUARD, SENTINEL)
    for j in range(size):
        buffer[GUARD + j] = values[j]
    return buffer, buffer[GUARD : GUARD + size]


@jit(inline="always")
def _intact(buffer, size):
    """Whether every guard value around the middle of ``buffer`` is still
    :data:`SENTINEL` (no branch per guard: the check of every control instant)."""
    intact = True
    for j in range(GUARD):
        intact &= buffer[j] == SENTINEL
        intact &= buffer[GUARD + size + j] == SENTINEL
    return intact


@jit(inline="always")
def _breach(buffer, size):
    """The index (relative to the middle's start) of the first guard value overwritten, or
    :data:`_NO_BREACH`."""
    for j in range(GUARD):
        if buffer[GUARD - 1 - j] != SENTINEL:
            return -1 - j
        if buffer[GUARD + size + j] != SENTINEL:
            return size + j
    return _NO_BREACH


@jit(inline="always")
def _record_fault(fault, kind, t, index, x, ref):
    fault[0], fault[1], fault[2] = kind, t, index
    for j in range(6):
        fault[3 + j] = x[j]
    for j in range(9):
        fault[9 + j] = ref[j]


@jit
def run_one(inputs, i, entries, grid, outputs, control):
    """Simulate run ``i`` of ``inputs``; writes its rows, metrics, status and row count.

    ``entries`` holds the compiled entry points of the law and the reference
    (see :func:`prescribed.control.law.compiled_law`). The loop is compiled
    once per plant, with the plant and its state size as constants, so that
    the Euler plant's loop carries nothing of the quaternion's.
    """
    if inputs.plant[i].model == _QUATERNION:
        _run_one(inputs, i, entries, grid, outputs, control, True, 7)
    else:
        _run_one(inputs, i, entries, grid, outputs, control, False, 6)


@jit(inline="always")
def _run_one(inputs, i, entries, grid, outputs, control, quaternion, n):
    """:func:`run_one` for one plant: ``quaternion`` and the state size ``n`` are constants."""
    x0, plant_p = inputs.initial[i], inputs.plant[i]
    dist = (entries.disturbance, inputs.disturbance[i], inputs.disturbance_input[i], np.empty(9))
    ref_p, law_p, memory_row = inputs.reference[i], inputs.law[i], inputs.memory[i]
    act_p, sensor_p, spec = inputs.actuator[i], inputs.sensors[i], inputs.spec[i]
    a, b, c, dt = grid.a, grid.b, grid.c, grid.dt
    substeps, steps, record_every = grid.substeps, grid.steps, grid.record_every
    out = outputs.record[i]
    singular_law = entries.law_singular != 0
    y = x0.copy()
    x_true = np.empty(6)
    y_meas = np.empty(6)
    ref = np.empty(9)
    memory_size = memory_row.shape[0]
    memory_buffer, memory = _guarded(memory_row, memory_size)  # the law's writes outside, caught
    tau_buffer, tau = _guarded(np.zeros(3), 3)
    work = (np.empty((b.shape[0], n)), np.empty(n), np.full(4, np.nan), np.empty(4), np.empty(3))
    acc = np.empty(ACC_SIZE)
    metrics_start(acc)
    delay = sensor_p.delay
    history = np.empty((delay + 1, 6))
    slot = 0  # the row of the ring buffer that x_k goes into: k mod (delay + 1)
    perfect = (
        sensor_p.delay == 0 and sensor_p.attitude_noise == 0.0 and (sensor_p.rate_noise == 0.0)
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
    stop = control.stop
    for k in range(steps + 1):
        t = k * dt
        if stop[0] != 0:
            status = _TIMEOUT
            break
        finite = True
        for j in range(n):
            if not np.isfinite(y[j]):
                finite = False
        if not finite:
            status = _DIVERGED
            break
        observe(y, quaternion, x_true)
        if perfect:
            for j in range(6):
                y_meas[j] = x_true[j]
        else:  # x_k into row k mod (delay + 1); x_{k−delay} is the next row (x_0 until k = delay)
            for j in range(6):
                history[slot, j] = x_true[j]
            read = 0 if k < delay else (slot + 1 if slot < delay else 0)
            measure_row(sensor_p, history, read, rng_state, y_meas)
            slot = slot + 1 if slot < delay else 0
        if quaternion and singular_law and abs(y_meas[1]) > limit:
            status = _SINGULAR  # the law cannot be evaluated here; the plant could go on
            break
        call_reference(entries.reference, t, ref_p, ref)
        raised = call_law(entries.law, t, y_meas, ref, law_p, memory, tau) != 0
        intact = _intact(tau_buffer, 3) & _intact(memory_buffer, memory_size)
        if raised or not intact:
            outside_tau = _breach(tau_buffer, 3)
            outside_memory = _breach(memory_buffer, memory_size)
            kind, index = FAULT_RAISED, 0
            if outside_tau != _NO_BREACH:
                kind, index = FAULT_TAU, outside_tau
            elif outside_memory != _NO_BREACH:
                kind, index = FAULT_MEMORY, outside_memory
            _record_fault(outputs.fault[i], kind, t, index, y_meas, ref)
            status = _LAW_ERROR
            break
        if not (np.isfinite(tau[0]) and np.isfinite(tau[1]) and np.isfinite(tau[2])):
            status = _DIVERGED
            break
        saturated = False
        if rotors:
            saturated = allocate(act_p, tau, speed_cmd)
            for j in range(4):
                speed0[j] = speed[j]
            speeds_at(act_p, speed_cmd, speed0, 0.0, speed)  # at t_k⁺: a lag-free motor jumps
            tau_applied[0], tau_applied[1], tau_applied[2] = rotor_torque(act_p, speed)
        else:
            for j in range(3):
                tau_applied[j] = tau[j]
        if record_every > 0 and k == next_record:
            next_record += record_every
            for j in range(6):
                out[rows, R_STATE + j] = x_true[j]
            if quaternion:  # on the Euler plant SimResult derives q from Θ when asked
                for j in range(4):
                    out[rows, R_QUATERNION + j] = y[j]
            for j in range(3):
                out[rows, R_REFERENCE + j] = ref[j]
                out[rows, R_TORQUE + j] = tau[j]
                out[rows, R_APPLIED + j] = tau_applied[j]
            for j in range(4):
                out[rows, R_SPEED + j] = speed[j]
            rows += 1
        e0, e1, e2 = x_true[0] - ref[0], x_true[1] - ref[1], x_true[2] - ref[2]
        if quaternion:
            e0, e1, e2 = wrap_angle(e0), wrap_angle(e1), wrap_angle(e2)
        metrics_update(acc, k, t, e0, e1, e2, tau, saturated, dt, steps, spec)
        if not quaternion and abs(y[1]) > limit:
            status = _GIMBAL
            break
        if k == steps:
            break
        for m in range(substeps):
            _rk_step(
                t + m * h,
                y,
                h,
                t,
                tau,
                act_p,
                speed_cmd,
                speed0,
                inertia,
                dist,
                a,
                b,
                c,
                work,
                quaternion,
                n,
            )
        if rotors:
            speeds_at(act_p, speed_cmd, speed0, dt, speed)
    for j in range(memory_size):
        memory_row[j] = memory[j]
    metrics_finish(acc, status == _OK, dt, steps, outputs.metrics[i])
    outputs.status[i] = status
    outputs.rows[i] = rows


@jit(parallel=True, nogil=True)
def run_batch(inputs, entries, grid, outputs, control):
    """Run every row of the batch (leading axis N) in parallel; see :func:`run_one`."""
    for i in prange(inputs.initial.shape[0]):
        run_one(inputs, i, entries, grid, outputs, control)


@jit(nogil=True)
def run_serial(inputs, entries, grid, outputs, control):
    """:func:`run_batch` on the calling thread alone (a single run starts no thread team)."""
    for i in range(inputs.initial.shape[0]):
        run_one(inputs, i, entries, grid, outputs, control)
