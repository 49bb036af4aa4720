"""Many flights at once: the batch as a leading axis, run in parallel on the cores.

Every run of a batch flies the same kinds of block (attitude law, position
controller, trajectory, wind) with the same grid and options; each has its own
initial state, vehicle (mass, inertia, rotors, …, with the same rotor count),
block parameters, memory, sensors and noise seed. :func:`fly_batch` hands run i to
:func:`prescribed.sim.flight.fly`, the single-run loop, so a run's metrics and
status are those of :func:`~prescribed.sim.flight.simulate_flight` on the same
inputs, bit for bit, whatever the batch and the thread count. Nothing is recorded:
a batch gives the metrics (:data:`~prescribed.sim.flight.METRICS`) and statuses.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass

import numba
import numpy as np
from numba import prange

from .._jit import jit
from ..blocks.layout import records
from ..model.rigid_body import ETA
from ..model.sensors import run_seeds
from ..model.vehicle import VehicleRecord
from .flight import (
    COLUMNS,
    METRICS,
    FlightEntries,
    FlightGrid,
    FlightInputs,
    FlightOptions,
    flight_grid,
    flight_options,
    fly,
)
from .result import Status

#: Per-run inputs stacked on a leading axis N: the fields of ``FlightInputs``, with the
#: vehicle's (``VehicleRecord``) in place of ``vehicle`` (a parallel loop takes no nested
#: tuple).
BatchInputs = namedtuple("BatchInputs", ("initial", *VehicleRecord._fields, "law", "position",
                                         "trajectory", "wind", "memory", "sensors", "seeds",
                                         "position_memory"))  # fmt: skip


@jit
def fly_run(inputs, i, entries, grid, options, metrics, status):
    """Fly run ``i`` of a batch with :func:`~prescribed.sim.flight.fly`; no rows recorded."""
    v = inputs
    vehicle = VehicleRecord(v.mass[i], v.inertia[i], v.inertia_inverse[i], v.positions[i],
                            v.directions[i], v.k_eta[i], v.k_m[i], v.tau_m[i], v.thrust_min[i],
                            v.thrust_max[i], v.drag[i], v.allocation_inverse[i])  # fmt: skip
    run = FlightInputs(inputs.initial[i], vehicle, inputs.law[i], inputs.position[i],
                       inputs.trajectory[i], inputs.wind[i], inputs.memory[i],
                       inputs.sensors[i:i + 1], inputs.seeds[i:i + 1],
                       inputs.position_memory[i])  # fmt: skip
    record = np.empty((1, len(COLUMNS) + v.positions.shape[1]))
    status[i], _ = fly(run, entries, grid, options, record, metrics[i])


@jit(parallel=True, nogil=True)
def fly_batch(inputs, entries, grid, options, metrics, status):
    """Fly every run (leading axis N) in parallel; writes ``metrics[i]`` and ``status[i]``."""
    for i in prange(inputs.initial.shape[0]):
        fly_run(inputs, i, entries, grid, options, metrics, status)


@dataclass(frozen=True, eq=False)
class FlightBatch:
    """The metrics and statuses of a batch of flights.

    Attributes
    ----------
    metrics : ndarray, shape (N, len(METRICS))
        :data:`~prescribed.sim.flight.METRICS` per run (m, rad, N, N·m, s, J, m).
    codes : ndarray of int, shape (N,)
        :class:`~prescribed.sim.result.Status` codes.
    """

    metrics: np.ndarray
    codes: np.ndarray

    @property
    def status(self) -> list[str]:
        """Each run's status label (``ok``, ``diverged``, ``crashed``, …)."""
        return [Status(int(c)).label for c in self.codes]

    def metric(self, name: str) -> np.ndarray:
        """One metric for every run, shape (N,)."""
        return self.metrics[:, METRICS.index(name)]

    def metrics_of(self, index: int) -> dict:
        """Run ``index``'s metrics by name, plus ``status``, as a single flight gives them."""
        values = {name: float(v) for name, v in zip(METRICS, self.metrics[index], strict=True)}
        return {**values, "status": Status(int(self.codes[index])).label}


#: What every scenario of one batch must share (they fix the compiled loop's inputs).
_SHARED = ("method", "period", "substeps", "position_every", "duration", "drag", "yaw_low",
           "ground", "flyaway")  # fmt: skip


def _check_alike(scenarios) -> None:
    first = scenarios[0]
    for index, s in enumerate(scenarios[1:], start=1):
        for name in _SHARED:
            if getattr(s, name) != getattr(first, name):
                raise ValueError(f"flight {index} differs from flight 0 in {name}: "
                                 f"{getattr(s, name)!r} ≠ {getattr(first, name)!r}")  # fmt: skip
        for name in ("controller", "position", "trajectory", "wind"):
            if type(getattr(s, name)) is not type(getattr(first, name)):
                raise ValueError(f"flight {index} differs from flight 0 in the kind of its "
                                 f"{name}")  # fmt: skip
        if s.vehicle.rotors != first.vehicle.rotors:
            raise ValueError(f"flight {index} has {s.vehicle.rotors} rotors, flight 0 "
                             f"{first.vehicle.rotors}")  # fmt: skip


def _stacked_vehicles(vehicles) -> VehicleRecord:
    rows = [v.as_record() for v in vehicles]
    return VehicleRecord(*(np.ascontiguousarray(np.stack([np.asarray(getattr(r, f), dtype=float)
                                                          for r in rows]))
                           for f in VehicleRecord._fields))  # fmt: skip


def batch_inputs(scenarios) -> tuple[BatchInputs, FlightEntries, FlightGrid, FlightOptions,
                                     list]:
    """The compiled loop's inputs for flight scenarios that share their kinds and grid.

    Parameters
    ----------
    scenarios : sequence of prescribed.scenario.flight.FlightScenario, length N ≥ 1
        Alike in ``method``, ``period``, ``substeps``, ``position_every``, ``duration``,
        ``drag``, ``yaw_low``, ``ground``, ``flyaway``, the kinds of their blocks and the
        rotor count (``ValueError`` names the first that is not).

    Returns
    -------
    inputs, entries, grid, options
        What :func:`fly_batch` takes.
    blocks : list
        The compiled position controller, trajectory (and wind), whose errors are raised
        after the flights.
    """
    from ..control.law import compiled_law
    from ..control.position import compiled_position
    from ..model.trajectories import compiled_trajectory
    from ..model.wind import compiled_wind
    from .integrators import TABLEAUS

    scenarios = list(scenarios)
    if not scenarios:
        raise ValueError("a batch needs at least one flight")
    _check_alike(scenarios)
    first = scenarios[0]
    law, pos = compiled_law(first.controller), compiled_position(first.position)
    traj = compiled_trajectory(first.trajectory)
    wind = None if first.wind is None else compiled_wind(first.wind)
    entries = FlightEntries(law.address, pos.address, traj.address,
                            0 if wind is None else wind.address)  # fmt: skip

    def rows(made, blocks) -> np.ndarray:
        return np.ascontiguousarray(np.stack([np.array(made.layout.row(b)) for b in blocks]))

    n = len(scenarios)
    wind_rows = (np.zeros((n, 8), dtype=np.uint8) if wind is None
                 else rows(wind, [s.wind for s in scenarios]))  # fmt: skip
    seeds = np.concatenate([run_seeds(s.sensors.seed, 1, 0) for s in scenarios])
    inputs = BatchInputs(
        np.ascontiguousarray(np.stack([np.asarray(s.initial, dtype=float) for s in scenarios])),
        *_stacked_vehicles([s.vehicle for s in scenarios]),
        rows(law, [s.controller for s in scenarios]), rows(pos, [s.position for s in scenarios]),
        rows(traj, [s.trajectory for s in scenarios]), wind_rows,
        np.zeros((n, law.memory_size)), records([s.sensors for s in scenarios]), seeds,
        np.zeros((n, max(pos.memory_size, 1))))  # fmt: skip
    if inputs.initial.shape[1] != ETA + first.vehicle.rotors:
        raise ValueError(f"initial states must have {ETA + first.vehicle.rotors} entries")
    grid = flight_grid(TABLEAUS[first.method], first.period, first.substeps,
                       round(first.duration / first.period), 0, first.position_every)
    options = flight_options(first.drag, first.yaw_low, first.ground, first.flyaway)
    return inputs, entries, grid, options, [b for b in (pos, traj, wind) if b is not None]


def simulate_flights(scenarios, threads: int | None = None) -> FlightBatch:
    """Fly many flight scenarios at once, in parallel over runs (see :func:`batch_inputs`).

    Parameters
    ----------
    scenarios : sequence of FlightScenario, length N
    threads : int, optional
        Numba threads (default: Numba's current count); restored afterwards.

    Returns
    -------
    FlightBatch
        Run i's metrics and status equal ``scenarios[i].simulate()``'s, bit for bit.
    """
    inputs, entries, grid, options, blocks = batch_inputs(scenarios)
    metrics = np.zeros((inputs.initial.shape[0], len(METRICS)))
    codes = np.zeros(inputs.initial.shape[0], dtype=np.int64)
    before = numba.get_num_threads()
    most = numba.config.NUMBA_NUM_THREADS
    numba.set_num_threads(before if threads is None else max(1, min(int(threads), most)))
    try:
        fly_batch(inputs, entries, grid, options, metrics, codes)
    finally:
        numba.set_num_threads(before)
    for block in blocks:
        block.raise_errors()
    return FlightBatch(metrics, codes)


__all__ = ["FlightBatch", "batch_inputs", "fly_batch", "simulate_flights"]
