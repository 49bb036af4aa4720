"""A flight sweep's chunks: each run's document, its flights flown in batches.

Run i of a flight sweep (a base scenario with ``[plant] model = "rigid-body"``) flies
:meth:`Sweep.document(i) <prescribed.study.sweep.Sweep.document>`: the base with the
run's values set, and, where its wind is a Dryden field and the sweep sets no
``wind.run`` of its own, ``wind.run = i`` (:func:`wind_of_run`): the field is fixed by
the pair (seed, run), so every run meets its own realisation of the same spectrum,
whatever the chunking. Each run is parsed on its own
(:func:`~prescribed.scenario.flight.parse_flight`); a run it refuses is ``invalid``,
with the parser's message. The valid runs of a chunk that share their blocks' kinds,
grid and options (what :func:`~prescribed.sim.flight_batch.simulate_flights` asks of
one batch: :func:`batch_key`) fly as one batch, in parallel on the cores; a variant of
another duration or kind is a batch of its own. A run's metrics and status are thus
those of its own ``FlightScenario.simulate()``, bit for bit.

Sensor noise: where the run's sensors are noisy and the sweep sets no ``sensors.run``
of its own, ``sensors.run = i`` (:func:`noise_of_run`), so run i's noise is stream i of
``sensors.seed``, as run i of an attitude sweep draws its noise: the runs see
independent noise, each the same whatever the chunking.

The rows: ``run``, ``cell``, ``sample``, the values (a vector ``key`` as ``key[0]``,
``key[1]``, …; a table ``key`` as ``key.field``), ``status``, ``message`` and the
metrics of :data:`prescribed.sim.flight.METRICS` (NaN for an invalid run).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import ScenarioError
from ..sim.flight import METRICS
from ..sim.result import Status
from .columns import flat_columns


def wind_of_run(document: dict, values: dict, index: int) -> dict:
    """``document`` with ``wind.run = index`` where its wind is ``kind = "dryden"`` and
    ``values`` set neither ``wind.run`` nor a whole ``wind`` table that has a ``run``."""
    table = document.get("wind")
    if not isinstance(table, dict) or table.get("kind") != "dryden":
        return document
    whole = values.get("wind")
    if "wind.run" in values or (isinstance(whole, dict) and "run" in whole):
        return document
    return {**document, "wind": {**table, "run": index}}


def noise_of_run(document: dict, values: dict, index: int) -> dict:
    """``document`` with ``sensors.run = index`` where its sensors are noisy and ``values``
    set neither ``sensors.run`` nor a whole ``sensors`` table that has a ``run``."""
    table = document.get("sensors")
    if not isinstance(table, dict) or not any(
        isinstance(table.get(k), int | float) and table[k] > 0
        for k in ("attitude_noise", "rate_noise")
    ):
        return document
    whole = values.get("sensors")
    if "sensors.run" in values or (isinstance(whole, dict) and "run" in whole):
        return document
    return {**document, "sensors": {**table, "run": index}}


def flight_document(sweep, values: dict, index: int) -> dict:
    """Run ``index``'s flight document given its ``values`` (see the module docstring)."""
    return noise_of_run(wind_of_run(sweep.document_of(values), values, index), values, index)


def batch_key(scenario) -> tuple:
    """What the flights of one :func:`~prescribed.sim.flight_batch.simulate_flights` batch
    share: their blocks' kinds, grid, options and rotor count."""
    from ..sim.flight_batch import _SHARED

    kinds = tuple(
        type(b).__qualname__ + "@" + type(b).__module__
        for b in (scenario.controller, scenario.position, scenario.trajectory, scenario.wind)
    )
    return (*kinds, *(getattr(scenario, name) for name in _SHARED), scenario.vehicle.rotors)


@dataclass(frozen=True, eq=False)
class FlightChunk:
    """Runs [start, stop) of a flight sweep, parsed and grouped; nothing flown.

    ``rows`` hold each run's ``run``, ``cell``, ``sample`` and values; ``messages`` the
    parser's message of each invalid run (None for a valid one); ``groups`` the valid
    runs as (chunk positions, scenarios), one batch each.
    """

    start: int
    stop: int
    rows: tuple[dict, ...]
    messages: tuple[str | None, ...]
    groups: tuple[tuple[np.ndarray, tuple], ...]


def prepare_flights(sweep, start: int, stop: int) -> FlightChunk:
    """Draw, parse and group runs [start, stop) of the flight sweep ``sweep``."""
    rows, messages, members = [], [], {}
    for k, index in enumerate(range(start, stop)):
        cell, sample = divmod(index, sweep.runs)
        document, values = sweep.document(index)
        rows.append({"run": index, "cell": cell, "sample": sample, **flat_columns(values)})
        try:
            scenario = sweep.parse(document)
        except ScenarioError as exc:
            messages.append(str(exc))
            continue
        messages.append(None)
        members.setdefault(batch_key(scenario), []).append((k, scenario))
    groups = tuple(
        (np.array([k for k, _ in parts], dtype=np.int64), tuple(s for _, s in parts))
        for parts in members.values()
    )
    return FlightChunk(start, stop, tuple(rows), tuple(messages), groups)


def simulate_flight_chunk(chunk: FlightChunk):
    """Fly the chunk's batches; return its rows as a pandas DataFrame (run order)."""
    import pandas as pd

    from ..sim.flight_batch import simulate_flights

    n = chunk.stop - chunk.start
    status = [Status.INVALID.label] * n
    message = [m if m is not None else "" for m in chunk.messages]
    metrics = np.full((n, len(METRICS)), np.nan)
    for positions, scenarios in chunk.groups:
        batch = simulate_flights(scenarios)
        metrics[positions] = batch.metrics
        for k, scenario, label in zip(positions, scenarios, batch.status, strict=True):
            status[k] = label
            if label == Status.LAW_ERROR.label:  # as the single flight words it
                message[k] = (
                    f"{type(scenario.controller).__name__}.torque raised or wrote outside tau"
                )
    order = list(dict.fromkeys(name for row in chunk.rows for name in row))
    frame = pd.DataFrame(list(chunk.rows), columns=order)
    frame["status"], frame["message"] = status, message
    for i, name in enumerate(METRICS):
        frame[name] = metrics[:, i].astype(float)
    return frame


def warm_up_flights(sweep) -> None:
    """Compile (or load) the batch loop of the sweep's first run: one period of it."""
    try:
        scenario = sweep.parse(sweep.document(0)[0])
    except ScenarioError:
        return
    from ..sim.flight_batch import simulate_flights

    simulate_flights([dataclasses.replace(scenario, duration=scenario.period)])


def keep_flight_trajectories(sweep, out) -> list[Path]:
    """Fly the first ``sweep.trajectories`` runs again with full recording, into
    ``out/trajectories/run-NNNNNN/`` as ``prescribed run`` writes a flight
    (``FlightScenario.simulate().save``). A run whose document is invalid is skipped."""
    written = []
    for index in range(min(sweep.trajectories, sweep.total)):
        try:
            scenario = sweep.parse(sweep.document(index)[0])
        except ScenarioError:
            continue
        folder = Path(out) / "trajectories" / f"run-{index:06d}"
        scenario.simulate().save(folder)
        written.append(folder)
    return written


__all__ = [
    "FlightChunk",
    "batch_key",
    "flight_document",
    "keep_flight_trajectories",
    "noise_of_run",
    "prepare_flights",
    "simulate_flight_chunk",
    "warm_up_flights",
    "wind_of_run",
]
