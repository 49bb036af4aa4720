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

from collections import namedtuple
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._from_plant import bind
from ..blocks.layout import enum_code, records, stack_rows
from ..control.law import CompiledLaw, compiled_law, deadline_of, require_law, spec_of_class
from ..model.actuators import IDEAL_ACTUATOR, IdealActuator, RotorActuator
from ..model.disturbances import NO_DISTURBANCE, Disturbance
from ..model.plant import Plant, PlantModel
from ..model.quaternion import euler_to_quaternion, normalised, quaternion_to_euler
from ..model.reference_protocol import (
    CompiledReference,
    compiled_reference,
    require_reference,
)
from ..model.sensors import PERFECT_SENSORS, Sensors
from .adaptive import Adaptive
from .faults import fault_messages, run_stoppable
from .grid import check_dt, step_count
from .integrators import RK4, Tableau
from .kernel import (
    FAULT_MEMORY,
    FAULT_TAU,
    FAULT_WIDTH,
    RECORD_SLICES,
    RECORD_WIDTH,
    Entries,
    Grid,
    Inputs,
    Outputs,
    run_batch,
    run_serial,
)
from .metrics import METRIC_NAMES, MetricSpec, compute_metrics
from .result import SimResult

#: Refuse to allocate recorded trajectories larger than this (bytes) unless told otherwise.
TRAJECTORY_LIMIT_BYTES = 4 * 1024**3

#: The loops a fixed-step batch can run on (see :class:`FixedStep`).
BACKENDS = ("auto", "numba", "lanes")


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
    backend : {"auto", "numba", "lanes"}
        Which loop runs a batch. ``"auto"`` (the default): the lanes when they
        cover the batch, else the kernel. ``"lanes"``: blocks of 8 runs in lock
        step in vectorised C (:mod:`prescribed.sim.backends.lanes`), for
        metrics-only runs (ideal actuator or rotors, sensor delay and noise:
        :func:`~prescribed.sim.backends.lanes.lane_support` says what they
        cover); raises when the batch is outside what it covers. ``"numba"``: the compiled scalar
        kernel (:mod:`prescribed.sim.kernel`). Recorded runs always run on the
        kernel. A run's result does not depend on the batch it is in, on either
        loop; the two loops agree to below 1e-9 relative (tested), not bit for bit
        (vector sin, cos and exp differ from the scalar ones by a few ulp).
    """

    dt: float = 1e-3
    tableau: Tableau = field(default=RK4)
    substeps: int = 1
    record_every: int = 1
    max_trajectory_bytes: int = TRAJECTORY_LIMIT_BYTES
    backend: str = "auto"

    def __post_init__(self) -> None:
        check_dt(self.dt)
        object.__setattr__(self, "dt", float(self.dt))
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be an integer ≥ 1, got {self.substeps!r}")
        if int(self.record_every) != self.record_every or self.record_every < 0:
            raise ValueError(f"record_every must be an integer ≥ 0, got {self.record_every!r}")
        if self.backend not in BACKENDS:
            raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {self.backend!r}")

    def admits(self, actuator, sensors) -> None:
        """Every actuator and sensor model runs on the fixed-step loop."""

    def run(self, batch: PackedBatch, duration: float) -> SimResult:
        """Simulate ``batch`` for ``duration`` s (:func:`run_packed`)."""
        return run_packed(batch, duration, self)


def trajectory_bytes(runs: int, steps: int, record_every: int) -> int:
    """Bytes of the recorded trajectories of ``runs`` runs of ``steps`` periods."""
    recorded = steps // record_every + 1 if record_every else 0
    return runs * recorded * RECORD_WIDTH * 8


# --------------------------------------------------------------------------- packed batch API


@dataclass(frozen=True, eq=False)
class PackedBatch:
    """Everything the kernel needs, one row per run (leading axis N).

    Built by :func:`pack`; sweeps fill the rows with per-run parameters
    (:func:`stack`). ``law`` is the compiled law all rows share; its
    parameter records are the rows of ``inputs.law``.
    """

    inputs: Inputs
    law: CompiledLaw
    reference: CompiledReference
    disturbance: CompiledReference
    has_rotors: bool = False

    @property
    def entries(self) -> Entries:
        """The entry-point addresses the kernel calls, and whether the law is singular."""
        singular = int(spec_of_class(self.law.cls).euler_singular)
        return Entries(self.law.address, self.reference.address, self.disturbance.address, singular)

    @property
    def quaternion_plant(self) -> bool:
        """Whether the runs integrate the quaternion plant (initial states (N, 7))."""
        return bool(np.any(self.inputs.plant["model"] == enum_code(PlantModel.QUATERNION)))

    @property
    def blocks(self) -> tuple[CompiledLaw, CompiledReference, CompiledReference]:
        """The compiled law, reference and disturbance."""
        return self.law, self.reference, self.disturbance

    @property
    def runs(self) -> int:
        """Number of runs N."""
        return self.inputs.initial.shape[0]


def as_initial_batch(initial: ArrayLike, model: PlantModel = PlantModel.EULER) -> np.ndarray:
    """Initial states as the plant integrates them, one run per row.

    ``initial`` is (Θ, ω), shape (6,) or (N, 6), or (q, ω) with q = (w, x, y, z),
    shape (7,) or (N, 7). The result is (N, 6) (Θ, ω) for the Euler plant and
    (N, 7) (q, ω), q normalised, for the quaternion plant; a single state
    becomes N = 1.
    """
    if np.iscomplexobj(initial):
        raise ValueError("initial states must be real numbers, got complex values")
    x0 = np.array(initial, dtype=float)
    if x0.ndim == 1:
        x0 = x0[None, :]
    if x0.ndim != 2 or x0.shape[1] not in (6, 7):
        raise ValueError(
            f"initial states must have shape (6,) or (N, 6) for (Θ, ω), or (7,) or "
            f"(N, 7) for (q, ω), got {x0.shape}"
        )
    if x0.shape[0] == 0:
        raise ValueError(f"initial states must hold at least one run, got shape {x0.shape}")
    if not np.all(np.isfinite(x0)):
        raise ValueError("initial states must be finite")
    quaternion = x0[:, :4] if x0.shape[1] == 7 else None
    if quaternion is not None:
        quaternion = normalised(quaternion)
    if model is PlantModel.QUATERNION:
        if quaternion is None:
            quaternion = euler_to_quaternion(x0[:, :3])
        return np.ascontiguousarray(np.column_stack([quaternion, x0[:, -3:]]))
    if quaternion is None:
        return x0
    return np.ascontiguousarray(np.column_stack([quaternion_to_euler(quaternion), x0[:, -3:]]))


def pack(
    plant: Plant,
    controller: object,
    reference: object,
    disturbance: Disturbance,
    initial: ArrayLike,
    spec: MetricSpec,
    actuator: IdealActuator | RotorActuator = IDEAL_ACTUATOR,
    sensors: Sensors = PERFECT_SENSORS,
    first_run: int = 0,
    run_index: ArrayLike | None = None,
) -> PackedBatch:
    """Pack parameter objects into a :class:`PackedBatch` sharing them across all runs.

    Run i of the batch gets the sensor-noise seed (and the seeded disturbance's stream)
    of run index ``first_run + i``, or of ``run_index[i]`` when given (shape (N,): a
    sweep packs the runs of one scenario wherever they lie in the sweep).
    """
    controller = bind(require_law(controller), plant, actuator)  # see prescribed.from_plant
    require_reference(reference)
    x0 = as_initial_batch(initial, plant.model)
    n = x0.shape[0]
    if run_index is None:
        indices = np.arange(first_run, first_run + n, dtype=np.int64)
    else:
        indices = np.asarray(run_index, dtype=np.int64).reshape(-1)
        if indices.shape != (n,):
            raise ValueError(
                f"run_index must have one index per run ({n}), got shape {np.shape(run_index)}"
            )
    law = compiled_law(controller)
    signal = compiled_reference(reference)

    def rows(v, dtype=float):  # a writeable copy: the kernel is compiled for one array type
        return np.array(np.broadcast_to(v, (n, *np.shape(v))), dtype=dtype, order="C")

    dist = compiled_reference(disturbance.signal, values_only=True)
    if hasattr(disturbance.signal, "for_run"):  # a seeded signal: each run its own stream
        dist_rows = stack_rows([disturbance.signal_for_run(int(i)) for i in indices], dist.layout)
    else:
        dist_rows = rows(dist.layout.row(disturbance.signal), np.uint8)
    inputs = Inputs(
        initial=np.array(x0, order="C"),
        plant=np.repeat(records([plant]), n),
        disturbance=dist_rows,
        disturbance_input=rows(disturbance.input_matrix(plant.inertia).ravel()),
        reference=rows(signal.layout.row(reference), np.uint8),
        law=rows(law.layout.row(controller), np.uint8),
        memory=np.zeros((n, law.memory_size)),
        actuator=np.repeat(records([actuator.as_record()]), n),
        sensors=np.repeat(records([sensors]), n),
        seeds=sensors.seeds_of(indices),
        spec=np.repeat(records([spec]), n),
    )
    return PackedBatch(inputs, law, signal, dist, actuator.has_rotors)


def stack(batches: Sequence[PackedBatch]) -> PackedBatch:
    """One batch whose rows are those of ``batches`` in order (they must share a law layout)."""
    first = batches[0]
    for other in batches[1:]:
        if any(a is not b for a, b in zip(other.blocks, first.blocks, strict=True)):
            raise ValueError(
                "stacked batches must share one compiled law, reference and disturbance"
            )
    inputs = Inputs(
        *(np.concatenate(parts) for parts in zip(*(b.inputs for b in batches), strict=True))
    )
    law, reference, disturbance = first.blocks
    return PackedBatch(inputs, law, reference, disturbance, any(b.has_rotors for b in batches))


def run_packed(batch: PackedBatch, duration: float, method: FixedStep) -> SimResult:
    """Run a packed batch on the compiled fixed-step path."""
    steps = step_count(duration, method.dt)
    n = batch.runs
    recorded = steps // method.record_every + 1 if method.record_every else 0
    need = trajectory_bytes(n, steps, method.record_every)
    if need > method.max_trajectory_bytes:
        raise ValueError(
            f"recorded trajectories would take {need / 1e9:.2f} GB "
            f"(> {method.max_trajectory_bytes / 1e9:.2f} GB): raise record_every (keep every "
            "k-th control instant) or record none (record_every = 0)"
        )
    outputs = Outputs(
        record=np.empty((n, recorded, RECORD_WIDTH)),
        metrics=np.empty((n, len(METRIC_NAMES))),
        status=np.empty(n, dtype=np.int64),
        rows=np.empty(n, dtype=np.int64),
        fault=np.zeros((n, FAULT_WIDTH)),
    )
    tab = method.tableau
    grid = Grid(
        np.ascontiguousarray(tab.a),
        np.ascontiguousarray(tab.b),
        np.ascontiguousarray(tab.c),
        float(method.dt),
        int(method.substeps),
        steps,
        int(method.record_every),
    )
    inputs = batch.inputs._replace(memory=batch.inputs.memory.copy())
    if backend_for(batch, method)[0] == "lanes":
        lanes, faults = _BACKENDS["lanes"].run, np.zeros((n, 2))
        metrics, status, _ = run_stoppable(
            lambda control: lanes(batch, steps, method, control=control, faults=faults)
        )
        outputs.metrics[:], outputs.status[:], outputs.rows[:] = metrics, status, 0
        outputs.fault[:, 0] = np.select(
            [faults[:, 0] == 1, faults[:, 0] == 2], [FAULT_TAU, FAULT_MEMORY], 0
        )
        outputs.fault[:, 1], outputs.fault[:, 2] = faults[:, 1], np.nan  # no index known
    else:
        run_stoppable(
            lambda control: _run(inputs, batch, grid, outputs, control),
            lambda control: _compile_loop(inputs, batch, grid, outputs, control),
        )
    messages = fault_messages(batch, outputs, inputs.memory)
    out, rows = outputs.record, outputs.rows
    for i in np.flatnonzero(rows < recorded):  # rows after an early stop are NaN
        out[i, rows[i] :] = np.nan
    time = np.arange(recorded) * max(method.record_every, 1) * method.dt
    parts = {name: out[..., where] for name, where in RECORD_SLICES.items()}
    recorded = parts.pop("quaternion")  # written by the loop on the quaternion plant only
    return SimResult(
        time=time,
        status=outputs.status,
        rows=rows,
        metrics=outputs.metrics,
        has_rotors=batch.has_rotors,
        quaternion_plant=batch.quaternion_plant,
        recorded_quaternion=recorded if batch.quaternion_plant else None,
        messages=messages,
        **parts,
    )


class BackendError(ValueError):
    """The backend asked for (``backend="lanes"``) cannot run the batch; the message says why."""


#: A batch loop besides the numba kernel: runs per block, ``support(batch, method)`` (None
#: when it can run them, else why not) and ``run(batch, steps, method)`` → (metrics, status, _).
BatchBackend = namedtuple("BatchBackend", "width support run")
_BACKENDS: dict[str, BatchBackend] = {}


def register_backend(name: str, width: int, support, run) -> None:
    """Make a batch loop available to :func:`run_packed` under ``name``.

    The simulator knows no backend but its own kernel: a module above it (the lanes,
    :mod:`prescribed.sim.backends.lanes`, imported with the package) registers itself.
    """
    _BACKENDS[name] = BatchBackend(int(width), support, run)


def backend_for(batch: PackedBatch, method: FixedStep) -> tuple[str, str | None]:
    """The loop that runs ``batch`` with ``method``: ``("lanes", None)`` or ``("numba", why)``.

    ``why`` says in one line why the lanes do not run it (None when the numba backend
    was asked for). Raises ValueError when ``backend="lanes"`` and the lanes cannot.
    """
    if method.backend == "numba":
        return "numba", None
    lanes = _BACKENDS.get("lanes")
    if lanes is None:
        reason = "the lane backend is not loaded (prescribed.sim.backends.lanes registers it)"
    else:
        reason = lanes.support(batch, method)
    if reason is None:
        return "lanes", None
    if method.backend == "lanes":
        raise BackendError(f"the lane backend cannot run this batch: {reason}")
    return "numba", reason


def _loop(batch: PackedBatch):
    """The kernel entry for ``batch``: the serial loop for one run (no thread team to start
    and stop), else the parallel one."""
    return run_serial if batch.runs == 1 else run_batch


#: The kernel entries and argument kinds (:func:`_kind`) already compiled or loaded.
_PREPARED: set = set()


def _kind(value) -> object:
    """What Numba types ``value`` by (an array's dtype, dimensions, layout, flags; a tuple's
    class and items; any other value's class), without typing it (``numba.typeof`` of the
    kernel's structured arrays takes far longer than a short run's overhead should)."""
    if isinstance(value, np.ndarray):
        flags = value.flags
        return (
            value.dtype,
            value.ndim,
            flags.c_contiguous,
            flags.f_contiguous,
            flags.writeable,
            flags.aligned,
        )
    if isinstance(value, tuple):
        return (type(value), *(_kind(item) for item in value))
    return type(value)


def _compile_loop(inputs, batch: PackedBatch, grid, outputs, control) -> None:
    """Compile (or load) the kernel for these arguments' types, and the blocks' entry points."""
    import numba

    entries = batch.entries
    loop = _loop(batch)
    if not hasattr(loop, "compile"):  # NUMBA_DISABLE_JIT: nothing to compile
        return
    arguments = (inputs, entries, grid, outputs, control)
    key = (loop.py_func.__name__, _kind(arguments))
    if key in _PREPARED:
        return
    loop.compile(tuple(numba.typeof(a) for a in arguments))
    _PREPARED.add(key)


def _run(inputs, batch: PackedBatch, grid, outputs, control):
    """The kernel call; a law or reference that calls back into Python runs on one thread.

    A law's exceptions end its runs ``law_error`` (:func:`.faults.fault_messages` reads
    them); a reference's or disturbance's are raised once the batch is done.
    """
    loop = _loop(batch)
    if not any(block.python for block in batch.blocks):
        loop(inputs, batch.entries, grid, outputs, control)
        return
    import numba

    threads = numba.get_num_threads()
    numba.set_num_threads(1)
    try:
        loop(inputs, batch.entries, grid, outputs, control)
    finally:
        numba.set_num_threads(threads)
    for block in batch.blocks[1:]:
        block.raise_errors()


# --------------------------------------------------------------------------- public entry point


def simulate(
    *,
    plant: Plant,
    controller: object,
    reference: object,
    initial: ArrayLike,
    duration: float,
    disturbance: Disturbance = NO_DISTURBANCE,
    method: FixedStep | Adaptive = FixedStep(),
    tol: float = 0.01,
    actuator: IdealActuator | RotorActuator = IDEAL_ACTUATOR,
    sensors: Sensors = PERFECT_SENSORS,
    deadline: float | None = None,
) -> SimResult:
    """Simulate the closed loop of eq. (1) with ``controller`` tracking ``reference``.

    Parameters
    ----------
    plant : Plant
    controller : a controller from :mod:`prescribed.control`
    reference : Sinusoid or Constant
        Θd(t) in rad.
    initial : array_like, shape (6,) or (N, 6), or (7,) or (N, 7)
        Initial (Θ, ω) in rad and rad/s, or (q, ω) with the unit quaternion
        q = (w, x, y, z) first; one run per row.
    duration : float
        End time T in s (a multiple of ``method.dt``).
    disturbance : Disturbance
    method : FixedStep or Adaptive
    tol : float
        Settling tolerance on max|z1| in rad.
    actuator : IdealActuator or RotorActuator
    sensors : Sensors
        Measurement delay and noise seen by the law.
    deadline : float, optional
        When ``error_at_ts`` is read, s (default: the controller's ts, if any);
        lets laws without a ts be compared at another law's ts.

    Returns
    -------
    SimResult
        Batch-first, N runs.
    """
    require_law(controller)
    ts = deadline_of(controller)
    if ts is not None and ts > duration:
        raise ValueError(f"controller.ts must be ≤ duration ({duration}), got {ts}")
    if deadline is None:
        deadline = ts
    spec = MetricSpec(tol=tol, deadline=deadline)
    method.admits(actuator, sensors)
    batch = pack(plant, controller, reference, disturbance, initial, spec, actuator, sensors)
    return method.run(batch, duration)


__all__ = [
    "BACKENDS",
    "Adaptive",
    "BackendError",
    "FixedStep",
    "PackedBatch",
    "backend_for",
    "compute_metrics",
    "pack",
    "run_packed",
    "simulate",
    "stack",
    "step_count",
    "trajectory_bytes",
]
