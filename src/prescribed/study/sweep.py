"""Monte-Carlo sweeps and grids over scenarios: resumable, chunked, reproducible.

A sweep file names a base scenario and what varies::

    runs = 1000                 # random samples per grid cell
    seed = 20261213
    chunk = 500                 # runs per chunk file (does not change the results)
    backend = "auto"            # blocks of 8 runs in vectorised C where they apply; or "numba"
    scenario = "../scenarios/paper-ts6.toml"   # or an inline [scenario] table
    [vary]                      # distributions, drawn per run
    "initial.attitude" = { uniform = [[-1, -1.2, -1], [1, 1.2, 1]] }
    # or "initial.quaternion" = { uniform_rotation = true }: uniform on SO(3)
    "plant.inertia" = { normal = [[0.039, 0.039, 0.071], [0.002, 0.002, 0.004]] }
    "controller.ts" = { choice = [6.0, 12.0] }
    [grid]                      # every combination is a cell of `runs` runs
    "disturbance.enters" = ["torque", "acceleration"]

Run i belongs to cell i // runs and is sample j = i % runs of it. Its random
draws come from ``numpy.random.SeedSequence(seed, spawn_key=(j,))``, so every
cell sees the same sampled states (common random numbers), and no result
depends on chunking, workers or executor. Sensor noise uses the stream of the
global run index i. Varying ``plant.inertia`` models a mismatch: the
controller keeps the base scenario's inertia unless ``controller.inertia``
is varied as well.

A base scenario with ``[plant] model = "rigid-body"`` makes a flight sweep
(:mod:`prescribed.study.flight_chunks`): its keys are those of a flight scenario
(``"initial.position"``, ``"vehicle.mass"``, ``"wind.sigma"``, ``"position.kp"``, …),
each run's document is the base with its values set, and the controllers read the
run's own vehicle as ``prescribed run`` does (fix ``position.mass`` in the base to fly
a mismatch). Its rows hold :data:`prescribed.sim.flight.METRICS` and its report is a
summary (:mod:`prescribed.study.flight_summary`) rather than a certificate.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .._from_plant import nominal_fields
from ..control.registry import UnknownLawError, law_class
from ..errors import ScenarioError
from ..model.actuators import RotorActuator
from ..model.plant import Plant
from ..model.quaternion import uniform_quaternions
from ..scenario.document import MAX_DOCUMENT_BYTES
from ..scenario.schema import (
    describe_error,
    parse_scenario,
    read_document,
)
from ..sim.simulate import Adaptive

MAX_RUNS = 100_000_000


class Distribution(BaseModel):
    """One of ``uniform = [lo, hi]``, ``normal = [mean, std]``, ``choice = [a, b, …]``, or
    ``uniform_rotation = true`` (a unit quaternion [w, x, y, z] uniform on SO(3))."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    uniform: tuple[Any, Any] | None = None
    normal: tuple[Any, Any] | None = None
    choice: list[Any] | None = None
    uniform_rotation: Literal[True] | None = None

    @model_validator(mode="after")
    def _one_kind(self):
        kinds = [k for k in _KINDS if getattr(self, k) is not None]
        if len(kinds) != 1:
            raise ValueError("give exactly one of uniform, normal, choice, uniform_rotation")
        for kind in ("uniform", "normal"):
            pair = getattr(self, kind)
            if pair is not None:
                try:
                    a, b = (np.asarray(v, dtype=float) for v in pair)
                    np.broadcast(a, b)
                except (TypeError, ValueError):
                    rule = f"{kind} needs two numbers or two equal-length lists"
                    raise ValueError(rule) from None
                if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
                    raise ValueError(f"{kind} bounds must be finite")
                if kind == "uniform" and np.any(b < a):
                    raise ValueError("uniform needs lo ≤ hi")
                with np.errstate(over="ignore"):
                    overflows = kind == "uniform" and not np.all(np.isfinite(b - a))
                if overflows:
                    raise ValueError("uniform needs hi − lo finite")
                if kind == "normal" and np.any(b < 0):
                    raise ValueError("normal needs std ≥ 0")
        if self.choice is not None and not self.choice:
            raise ValueError("choice needs at least one value")
        return self

    def draw(self, rng: np.random.Generator):
        """One sample, as a plain Python value (float, list or the chosen item)."""
        return self.sampler()(rng)

    def sampler(self):
        """The function ``rng → one sample`` that :meth:`draw` calls, its arrays made once.

        ``uniform`` and ``normal`` draw exactly what ``rng.uniform(lo, hi)`` and
        ``rng.normal(mean, std)`` give (offset + scale · variate, element by element),
        without their per-call argument checks.
        """
        if self.choice is not None:
            choice = self.choice
            return lambda rng: copy.deepcopy(choice[int(rng.integers(len(choice)))])
        if self.uniform_rotation:
            return lambda rng: uniform_quaternions(rng, 1)[0].tolist()
        pair = self.uniform or self.normal
        offset, high = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in pair))
        if self.uniform is not None:
            scale = high - offset
            return lambda rng: (offset + scale * rng.random(offset.shape)).tolist()
        return lambda rng: (offset + high * rng.standard_normal(offset.shape)).tolist()


_KINDS = ("uniform", "normal", "choice", "uniform_rotation")


class SweepFile(BaseModel):
    """The validated sweep file (see the module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    title: str | None = None
    runs: Annotated[int, Field(ge=1, le=MAX_RUNS, strict=True)]
    seed: Annotated[int, Field(ge=0, lt=2**63, strict=True)] = 0
    chunk: Annotated[int, Field(ge=1, le=1_000_000, strict=True)] = 500
    scenario: str | dict
    vary: dict[str, Distribution] = {}
    grid: dict[str, Annotated[list[Any], Field(min_length=1)]] = {}
    trajectories: Annotated[int, Field(ge=0, le=1000, strict=True)] = 0
    backend: Literal["numba", "auto", "lanes"] = "auto"

    @model_validator(mode="after")
    def _disjoint(self):
        both = set(self.vary) & set(self.grid)
        if both:
            raise ScenarioError(f"grid.{sorted(both)[0]}", "is also in [vary]")
        total = self.runs * math.prod(len(v) for v in self.grid.values())
        if total > MAX_RUNS:
            raise ScenarioError(
                "runs", f"runs × grid cells = {total:.3g} exceeds the limit of {MAX_RUNS:.0e} runs"
            )
        return self


@dataclass(frozen=True)
class Sweep:
    """A sweep ready to run: the base scenario document and what varies."""

    base: dict
    runs: int
    seed: int
    chunk: int
    vary: dict
    grid: dict
    trajectories: int = 0
    title: str | None = None
    backend: str = "auto"  # the loop of FixedStep(backend=…) the chunks run on
    folders: tuple = ()  # searched for the module of a module:Class controller kind

    def __getstate__(self):
        """The fields without the caches (what a Dask worker is sent; it rebuilds them)."""
        return {k: v for k, v in self.__dict__.items() if not k.startswith("_")}

    def base_deadline(self):
        """The base scenario's ts (s), or None: where a run's law has no ts of its own (a
        grid over the controller), its metrics are read at this one (computed once)."""
        cache = self.__dict__.setdefault("_base", {})
        if "deadline" not in cache:
            cache["deadline"] = self.parse(self.base).deadline
        return cache["deadline"]

    @property
    def flight(self) -> bool:
        """Whether the sweep flies a vehicle: its base is a flight scenario
        (``[plant] model = "rigid-body"``, :mod:`prescribed.study.flight_chunks`)."""
        from ..scenario.flight import is_flight

        return is_flight(self.base)

    def parse(self, document: dict):
        """The :class:`~prescribed.scenario.Scenario` of a run's document (validated whole),
        or the :class:`~prescribed.scenario.flight.FlightScenario` of a flight sweep's."""
        from ..scenario.flight import is_flight, parse_flight

        if is_flight(document) != self.flight:
            kind = "flight" if self.flight else "attitude"
            raise ScenarioError(
                "plant.model",
                f"every run of a {kind} sweep is a {kind} "
                'scenario (model = "rigid-body" flies a vehicle)',
            )
        if self.flight:
            return parse_flight(document, folder=self.folders)
        return parse_scenario(document, folder=self.folders)

    @property
    def cells(self) -> list[dict]:
        """Grid cells in order: dicts of field → value (one empty cell without a grid)."""
        return [self.cell(i) for i in range(self.cell_count)]

    @property
    def cell_count(self) -> int:
        """Number of grid cells (the product of the grid's lengths; 1 without a grid)."""
        return math.prod(len(v) for v in self.grid.values())

    def cell(self, index: int) -> dict:
        """Cell ``index`` in the order of :attr:`cells`, without listing the others.

        The last grid key (in sorted order) varies fastest, as in ``itertools.product``.
        """
        out = {}
        for key in reversed(sorted(self.grid)):
            index, position = divmod(index, len(self.grid[key]))
            out[key] = self.grid[key][position]
        return dict(sorted(out.items()))

    @property
    def total(self) -> int:
        """Total number of runs (runs × cells)."""
        return self.runs * self.cell_count

    def fingerprint(self) -> str:
        """Hash of everything that determines the rows (not the chunk size): the documents
        and their :meth:`provenance`."""
        payload = {
            "base": self.base,
            "runs": self.runs,
            "seed": self.seed,
            "vary": {k: v.model_dump() for k, v in sorted(self.vary.items())},
            "grid": self.grid,
            "provenance": self.provenance(),
        }
        return hashlib.sha256(json.dumps(payload, sort_keys=True).encode()).hexdigest()[:16]

    def provenance(self) -> dict[str, str]:
        """:func:`prescribed.provenance.provenance` of every block and data file the sweep
        reaches, with its backend (computed once).

        The scenarios looked at are those of the first and last runs, of the first run
        of each of the first :data:`MAX_CHECKED_CELLS` grid cells, and of run 0 with each
        value of every ``choice`` in ``[vary]``; one that is invalid reaches nothing.
        """
        cached = self.__dict__.get("_provenance")
        if cached is not None:
            return cached
        from ..provenance import provenance, scenario_blocks, scenario_files
        from ..scenario.provenance import lanes_of

        cells = range(0, min(self.cell_count, MAX_CHECKED_CELLS) * self.runs, self.runs)
        runs = [self.values(i) for i in dict.fromkeys([0, self.total - 1, *cells])]
        for key, distribution in sorted(self.vary.items()):
            runs.extend({**runs[0], key: item} for item in distribution.choice or ())
        blocks, files, seen = [], [], set()
        for values in runs:
            doc = self.document_of(values)
            text = json.dumps(doc, sort_keys=True, default=repr)
            if text in seen:
                continue
            seen.add(text)
            files.extend(scenario_files(doc, self.folders))
            try:
                blocks.extend(scenario_blocks(self.parse(doc)))
            except ScenarioError:
                continue
        backend = "numba" if self.flight else self.backend  # flights run one loop
        made = provenance(
            blocks, files, backend=backend, roots=self.folders, lanes=lanes_of(backend)
        )
        self.__dict__["_provenance"] = made
        return made

    def values(self, index: int) -> dict:
        """What run ``index`` is given: its draws from ``[vary]`` and its grid cell's values."""
        cell_index, sample = divmod(index, self.runs)
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(sample,)))
        values = {key: self.vary[key].draw(rng) for key in sorted(self.vary)}  # draw order
        if self.grid:
            values.update(self.cell(cell_index))
        return values

    def document(self, index: int) -> tuple[dict, dict]:
        """The scenario document of run ``index`` and the values it was given.

        A flight's Dryden wind flies stream ``run = index`` unless the sweep sets
        ``wind.run`` (:func:`~prescribed.study.flight_chunks.wind_of_run`).
        """
        values = self.values(index)
        if self.flight:
            from .flight_chunks import flight_document

            return flight_document(self, values, index), values
        return self.document_of(values), values

    def scenario(self, values: dict):
        """The :class:`~prescribed.scenario.Scenario` of the run given ``values``
        (``parse(document_of(values))``).

        Raises
        ------
        ScenarioError
            As :meth:`parse` does.
        """
        return self.parse(self.document_of(values))

    def document_of(self, values: dict) -> dict:
        """The base document with ``values`` set (tables copied where they change).

        Where ``values`` change the vehicle, the law's fields that read it keep the base
        scenario's vehicle (:func:`~prescribed._from_plant.nominal_fields`).
        """
        doc = dict(self.base)  # tables are copied where they change, the rest is shared
        if self.flight:  # the controllers read the run's vehicle, as `prescribed run` does
            for key, value in values.items():
                _set_path(doc, key, _copy_document(value))
            if isinstance(doc.get("initial"), dict):
                _one_attitude_form(doc["initial"], values)
            return doc
        for name in ("initial", "controller"):  # edited below
            if isinstance(doc.get(name), dict):
                doc[name] = dict(doc[name])
        for key, value in values.items():
            _set_path(doc, key, _copy_document(value))
        if isinstance(doc.get("initial"), dict):
            _one_attitude_form(doc["initial"], values)
        controller = doc.get("controller")
        if not isinstance(controller, dict):
            return doc
        try:
            cls = law_class(controller.get("kind"), self.folders)
            fields = {f.name for f in dataclasses.fields(cls)}
        except (UnknownLawError, TypeError):
            return doc
        if "controller.kind" in values:  # keep the keys the kind has
            for key in [k for k in controller if k != "kind" and k not in fields]:
                del controller[key]
        varied = {k.removeprefix("controller.") for k in values}
        for name, value in nominal_fields(cls, set(values), _nominal(self.base)).items():
            if name not in varied:  # a field the sweep sets itself is its own
                controller.setdefault(name, value)
        return doc


def _one_attitude_form(initial: dict, values: dict) -> None:
    """A sampled attitude replaces the other form in the ``[initial]`` table ``initial``."""
    for given, other in (("quaternion", "attitude"), ("attitude", "quaternion")):
        if f"initial.{given}" in values:
            initial.pop(other, None)


def _copy_document(node):
    """Deep copy of a TOML document (dicts, lists and scalars), much faster than deepcopy."""
    if isinstance(node, dict):
        return {k: _copy_document(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy_document(v) for v in node]
    return node


def _set_path(doc: dict, key: str, value):
    """Set ``doc[a][b]… = value`` for ``key`` "a.b…", copying each table on the way (the
    document shares its other tables with the sweep's base)."""
    parts = key.split(".")
    node = doc
    for part in parts[:-1]:
        child = node.get(part, {})
        if not isinstance(child, dict):
            raise ScenarioError(f"vary.{key}", f"{part} is not a table")
        node[part] = child = dict(child)
        node = child
    node[parts[-1]] = value


def load_sweep(path, max_bytes: int = MAX_DOCUMENT_BYTES) -> Sweep:
    """Read and validate a sweep file; the base scenario is checked too.

    Raises
    ------
    ScenarioError
        Naming the offending key of the sweep file (or of its scenario).
    """
    path = Path(path)
    document = read_document(path, max_bytes)
    try:
        spec = SweepFile.model_validate(document)
    except ValidationError as exc:
        field, message = describe_error(exc.errors()[0])
        raise ScenarioError(field, message) from None
    folders = [path.resolve().parent]
    if isinstance(spec.scenario, str):
        base_path = (path.parent / spec.scenario).resolve()
        folders.insert(0, base_path.parent)
        try:
            base = read_document(base_path, max_bytes)
        except ScenarioError as exc:
            raise ScenarioError("scenario", exc.message) from None
    else:
        base = copy.deepcopy(spec.scenario)
    sweep = Sweep(
        base=base,
        runs=spec.runs,
        seed=spec.seed,
        chunk=spec.chunk,
        vary=spec.vary,
        grid=spec.grid,
        trajectories=spec.trajectories,
        title=spec.title,
        backend=spec.backend,
        folders=tuple(dict.fromkeys(folders)),
    )
    try:
        sweep.parse(base)
    except ScenarioError as exc:
        raise ScenarioError(f"scenario.{exc.field}", exc.message) from None
    # the fields exist and are accepted where they land: the first and last runs, and the
    # first run of each of the first MAX_CHECKED_CELLS cells
    cells = range(0, min(sweep.cell_count, MAX_CHECKED_CELLS) * sweep.runs, sweep.runs)
    for index in dict.fromkeys([0, sweep.total - 1, *cells]):
        doc, values = sweep.document(index)
        try:
            scenario = sweep.parse(doc)
        except ScenarioError as exc:
            # a cell whose values break a rule runs as `invalid` rows; a key or kind that does
            # not exist is a mistake in the file, in any cell
            if index in (0, sweep.total - 1) or exc.message.startswith(_STRUCTURAL):
                if sweep.flight:
                    raise ScenarioError(
                        _blame_flight(exc.field, values, sweep.grid), f"run {index}: {exc.message}"
                    ) from None
                raise ScenarioError(_blame(exc.field, values, sweep.grid), exc.message) from None
            continue
        adaptive = isinstance(getattr(scenario, "method", None), Adaptive)  # flights: fixed
        if adaptive and index in (0, sweep.total - 1):
            raise ScenarioError("scenario.simulation.method", "sweeps need a fixed-step method")
    return sweep


#: load_sweep checks one run of each of at most this many grid cells.
MAX_CHECKED_CELLS = 1000
_STRUCTURAL = (
    "unknown key",
    "required key is missing",
    "unknown kind",
    "cannot import",
    "module ",
    "is not used with",
    "importing ",
)


def _blame(field: str, values: dict, grid: dict) -> str:
    """The sweep-file key behind a scenario error: a sampled or grid key, else the scenario's."""
    for key in sorted(grid, key=len, reverse=True):
        if field == key or field.startswith(f"{key}.") or field.startswith(f"{key}["):
            return f"grid.{key}"
    if field in values:
        return field
    return f"scenario.{field}"


def _blame_flight(field: str, values: dict, grid: dict) -> str:
    """:func:`_blame` for a flight sweep, where a misspelt table (``wnd.seed``) is refused
    as the table (``wnd``): the sweep key inside it."""
    blamed = _blame(field, values, grid)
    if blamed.startswith("scenario."):
        inside = sorted(k for k in (*values, *grid) if k.startswith(f"{field}."))
        if inside:
            return f"grid.{inside[0]}" if inside[0] in grid else inside[0]
    return blamed


# --------------------------------------------------------------------------- running chunks


def run_chunk(sweep: Sweep, start: int, stop: int):
    """Simulate runs [start, stop) and return their rows as a pandas DataFrame.

    Runs whose scenario is invalid get status ``invalid`` and the message.
    Runs sharing a law, step, duration and tableau go through one batch call.
    """
    return simulate_chunk(prepare_chunk(sweep, start, stop))


def prepare_chunk(sweep: Sweep, start: int, stop: int):
    """The Python half of :func:`run_chunk`: sample, validate and pack (no simulation);
    a :class:`~prescribed.study.columns.PreparedChunk`."""
    if sweep.flight:
        from .flight_chunks import prepare_flights

        return prepare_flights(sweep, start, stop)
    from .columns import prepare

    return prepare(sweep, start, stop)


def simulate_chunk(prepared):
    """The compiled half of :func:`run_chunk`: run the packed groups, return the rows."""
    from .flight_chunks import FlightChunk, simulate_flight_chunk

    if isinstance(prepared, FlightChunk):
        return simulate_flight_chunk(prepared)
    from .columns import simulate

    return simulate(prepared)


def chunk_bounds(total: int, chunk: int) -> list[tuple[int, int]]:
    """[(start, stop), …] covering range(total) in pieces of ``chunk`` runs."""
    return [(a, min(a + chunk, total)) for a in range(0, total, chunk)]


def _nominal(base: dict):
    """``quantity → value`` of the base document's vehicle, as a scenario table writes it
    (None where the base vehicle has no such quantity of its own)."""

    def value(quantity: str):
        if quantity == "inertia":
            nominal = base.get("plant", {}).get("inertia")
            plant = Plant() if nominal is None else Plant(inertia=nominal)
            return plant.inertia.tolist()  # 3×3, as from_plant reads it
        actuator = base.get("actuator", {})
        if quantity == "actuator_lag" and actuator.get("model") == "rotors":
            return actuator.get("time_constant", RotorActuator().time_constant)
        return None

    return value
