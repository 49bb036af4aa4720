"""Many flights at once: the batch as a leading axis, run in parallel on the cores.

Every run of a batch flies the same kinds of block (attitude law, position
controller, trajectory, wind) with the same grid and options; each has its own
initial state, vehicle (mass, inertia, rotors, …, with the same rotor count),
block parameters, memory, sensors and noise seed. The batch runs on
:func:`prescribed.sim.flight.fly_batch`, which a single flight
(:func:`~prescribed.sim.flight.simulate_flight`) runs too, as a batch of one, so a
run's metrics and status are its single flight's, bit for bit, whatever the batch
and the thread count. Nothing is recorded: a batch gives the metrics
(:data:`~prescribed.sim.flight.METRICS`) and statuses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..blocks.layout import records
from ..model.rigid_body import ETA
from .flight import (
    COLUMNS,
    METRICS,
    BatchInputs,
    FlightEntries,
    FlightGrid,
    FlightInputs,
    FlightOptions,
    flight_grid,
    flight_options,
    run_batch,
    stack_runs,
)
from .result import Status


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
_SHARED = (
    "method",
    "period",
    "substeps",
    "position_every",
    "duration",
    "drag",
    "yaw_low",
    "ground",
    "flyaway",
)


def _check_alike(scenarios) -> None:
    first = scenarios[0]
    for index, s in enumerate(scenarios[1:], start=1):
        for name in _SHARED:
            if getattr(s, name) != getattr(first, name):
                raise ValueError(
                    f"flight {index} differs from flight 0 in {name}: "
                    f"{getattr(s, name)!r} ≠ {getattr(first, name)!r}"
                )
        for name in ("controller", "position", "trajectory", "wind"):
            if type(getattr(s, name)) is not type(getattr(first, name)):
                raise ValueError(f"flight {index} differs from flight 0 in the kind of its {name}")
        if s.vehicle.rotors != first.vehicle.rotors:
            raise ValueError(
                f"flight {index} has {s.vehicle.rotors} rotors, flight 0 {first.vehicle.rotors}"
            )


def batch_inputs(scenarios) -> tuple[BatchInputs, FlightEntries, FlightGrid, FlightOptions, list]:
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
    entries = FlightEntries(
        law.address, pos.address, traj.address, 0 if wind is None else wind.address
    )

    def row(made, block) -> np.ndarray:
        return np.array(made.layout.row(block))

    no_wind = np.zeros(8, dtype=np.uint8)
    runs = [
        FlightInputs(
            np.asarray(s.initial, dtype=float),
            s.vehicle.as_record(),
            row(law, s.controller),
            row(pos, s.position),
            row(traj, s.trajectory),
            no_wind if wind is None else row(wind, s.wind),
            np.zeros(law.memory_size),
            records([s.sensors]),
            s.sensors.seeds_of([s.noise_run]),
            np.zeros(max(pos.memory_size, 1)),
        )
        for s in scenarios
    ]
    inputs = stack_runs(runs)
    if inputs.initial.shape[1] != ETA + first.vehicle.rotors:
        raise ValueError(f"initial states must have {ETA + first.vehicle.rotors} entries")
    grid = flight_grid(
        TABLEAUS[first.method],
        first.period,
        first.substeps,
        round(first.duration / first.period),
        0,
        first.position_every,
    )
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
    columns = len(COLUMNS) + scenarios[0].vehicle.rotors
    metrics, codes, _, _ = run_batch(inputs, entries, grid, options, columns, threads)
    for block in blocks:
        block.raise_errors()
    return FlightBatch(metrics, codes)


__all__ = ["FlightBatch", "batch_inputs", "simulate_flights"]
