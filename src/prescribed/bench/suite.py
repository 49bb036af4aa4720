"""Bench suites: TOML files of tracks, each a scenario flown from many sampled states.

A suite file (``version = 1``; the shipped ones are in ``prescribed/suites/``)::

    version = 1
    title = "standard"
    deadline = 6.0          # s: every law is judged here (a law with a ts field gets ts = deadline)
    tol = 0.01              # rad: success = status ok and max|z1| at the deadline ≤ tol
    position_tol = 0.2      # m: a flight track's success tolerance (see below)
    runs = 200              # per track
    seed = 20261222
    [scenario]              # the base scenario of every track (a scenario file's tables)
    [vary]                  # draws of every track, in the form of a sweep file's [vary]
    [tracks.NAME]
    description = "..."
    scenario = { ... }      # tables replacing the base's tables of the same name
    vary = { ... }          # draws added to (or replacing) the suite's; a drawn
                            # initial.quaternion replaces a drawn initial.attitude
    position_tol = 0.2      # m: a flight track's own tolerance (else the suite's)

A track whose scenario has ``[plant] model = "rigid-body"`` is a flight track: the law
under test is the inner loop of the scenario's position loop (``[position]``) flying
its ``[trajectory]``, and the track's sweep is a flight sweep
(:mod:`prescribed.study.flight_chunks`). A run of a flight track succeeds when its
status is ``ok`` (not ``crashed``, ``flyaway``, ``diverged`` or ``law_error``) and its
position RMSE over the flight, √(mean‖p − r_d‖²), is ≤ ``position_tol`` (m; the
track's, else the suite's top-level ``position_tol``, which a suite with a flight track
must give). A law with a ``ts`` field flies ``ts = deadline`` there too.

Each track becomes a :class:`~prescribed.study.sweep.Sweep` over its runs, whose
controller table is the law under test; the sweep's sampling, validation,
batching and provenance apply unchanged.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError

from ..errors import ScenarioError
from ..scenario.document import MAX_DOCUMENT_BYTES
from ..scenario.schema import describe_error, read_document
from ..study.sweep import MAX_RUNS, Distribution, Sweep

SUITE_FOLDER = Path(__file__).resolve().parent.parent / "suites"
"""The folder of the shipped suites (``standard.toml``, …)."""


class TrackTable(BaseModel):
    """One ``[tracks.NAME]`` table."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    description: str = ""
    scenario: dict[str, dict[str, Any]] = {}
    vary: dict[str, Distribution] = {}
    position_tol: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None


class SuiteFile(BaseModel):
    """The validated suite file (see the module docstring)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    version: Literal[1]
    title: str = ""
    deadline: Annotated[float, Field(gt=0, allow_inf_nan=False)]
    tol: Annotated[float, Field(gt=0, allow_inf_nan=False)] = 0.01
    position_tol: Annotated[float, Field(gt=0, allow_inf_nan=False)] | None = None
    runs: Annotated[int, Field(ge=1, le=MAX_RUNS, strict=True)] = 200
    seed: Annotated[int, Field(ge=0, lt=2**63, strict=True)] = 0
    scenario: dict[str, Any]
    vary: dict[str, Distribution] = {}
    tracks: Annotated[dict[str, TrackTable], Field(min_length=1)]


@dataclass(frozen=True)
class Track:
    """One track: its name, what it tests, its base scenario document and its draws;
    ``position_tol`` (m) is a flight track's success tolerance on the position RMSE."""

    name: str
    description: str
    scenario: dict
    vary: dict
    position_tol: float | None = None

    @property
    def flight(self) -> bool:
        """Whether the track flies a vehicle (``[plant] model = "rigid-body"``)."""
        from ..scenario.flight import is_flight

        return is_flight(self.scenario)


@dataclass(frozen=True)
class Suite:
    """A validated suite ready to run (see the module docstring).

    Attributes
    ----------
    document : dict
        The suite file as read (recorded in every card, so that a card can be rerun).
    """

    version: int
    title: str
    deadline: float
    tol: float
    runs: int
    seed: int
    tracks: tuple[Track, ...]
    document: dict
    folders: tuple = ()
    position_tol: float | None = None

    def track(self, name: str) -> Track:
        """The track called ``name``; a ScenarioError naming it if there is none."""
        for track in self.tracks:
            if track.name == name:
                return track
        raise ScenarioError(
            "tracks",
            f"unknown track {name!r}; the suite has {', '.join(t.name for t in self.tracks)}",
        )

    def with_runs(self, runs: int | None = None, seed: int | None = None) -> Suite:
        """The same suite with ``runs`` per track and root ``seed`` where given."""
        return dataclasses.replace(
            self, runs=self.runs if runs is None else runs, seed=self.seed if seed is None else seed
        )

    def sweep(self, track: Track, law: str, law_fields=(), parameters=None) -> BenchSweep:
        """The sweep of ``track`` flown by ``law`` (a kind): its controller table is
        ``{kind = law}`` with ``parameters`` (a tuned law's fields, by name) and
        ``ts = deadline`` if the law has a ``ts`` field, and its metrics read at the
        suite's deadline and tolerance (a flight's metrics have neither)."""
        base = copy.deepcopy(track.scenario)
        controller = {"kind": law, **(parameters or {})}
        if "ts" in law_fields:
            controller["ts"] = self.deadline
        base["controller"] = controller
        if not track.flight:
            base["metrics"] = {"tol": self.tol}
        return BenchSweep(
            base=base,
            runs=self.runs,
            seed=self.seed,
            chunk=max(self.runs, 1),
            vary=track.vary,
            grid={},
            title=f"{self.title}: {track.name}",
            folders=self.folders,
            deadline=self.deadline,
        )


@dataclass(frozen=True)
class BenchSweep(Sweep):
    """A sweep whose law, if it has no ts of its own, is judged at the suite's ``deadline``."""

    deadline: float | None = None

    def base_deadline(self):
        """The law's ts (s), else the suite's deadline."""
        if self.flight:  # a flight's metrics are read over the whole flight
            from ..control.law import deadline_of

            cache = self.__dict__.setdefault("_base", {})
            if "deadline" not in cache:
                cache["deadline"] = deadline_of(self.parse(self.base).controller)
            own = cache["deadline"]
        else:
            own = super().base_deadline()
        return own if own is not None else self.deadline

    def fingerprint(self) -> str:
        """The sweep's fingerprint with the suite's deadline, at which the rows are read."""
        import hashlib

        text = f"{super().fingerprint()} deadline {self.deadline!r}"
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def suite_path(name_or_path) -> Path:
    """The file of a shipped suite's name (``standard``), or ``name_or_path`` itself."""
    text = str(name_or_path)
    shipped = SUITE_FOLDER / f"{text}.toml"
    if "/" not in text and "\\" not in text and not text.endswith(".toml") and shipped.is_file():
        return shipped
    return Path(text)


def shipped_suites() -> list[str]:
    """Names of the suites shipped with the package."""
    return sorted(p.stem for p in SUITE_FOLDER.glob("*.toml"))


def load_suite(name_or_path="standard", max_bytes: int = MAX_DOCUMENT_BYTES) -> Suite:
    """Read and validate a suite (a shipped name or a file path).

    Raises
    ------
    ScenarioError
        Naming the offending key (``tracks.nominal.vary``, ``runs``, an unknown key …).
    """
    path = suite_path(name_or_path)
    if (
        not path.is_file()
        and "/" not in str(name_or_path)
        and not str(name_or_path).endswith(".toml")
    ):
        raise ScenarioError(
            "suite",
            f"unknown suite {str(name_or_path)!r}; shipped: "
            f"{', '.join(shipped_suites())}, or give a file path",
        )
    document = read_document(path, max_bytes)
    return suite_from_document(document, folders=(path.resolve().parent,))


def suite_from_document(document: dict, folders=()) -> Suite:
    """A :class:`Suite` from a parsed suite document (what a card records)."""
    try:
        spec = SuiteFile.model_validate(document)
    except ValidationError as exc:
        field, message = describe_error(exc.errors()[0])
        raise ScenarioError(field, message) from None
    tracks = []
    for name, table in spec.tracks.items():
        scenario = {**copy.deepcopy(spec.scenario), **copy.deepcopy(table.scenario)}
        if "controller" in scenario:
            raise ScenarioError(
                f"tracks.{name}.scenario.controller", "is set by the law under test; remove it"
            )
        inherited = dict(spec.vary)
        for given, other in (
            ("initial.quaternion", "initial.attitude"),
            ("initial.attitude", "initial.quaternion"),
        ):
            if given in table.vary:  # a track's attitude draw replaces the other form
                inherited.pop(other, None)
        track = Track(
            name=name,
            description=table.description,
            scenario=scenario,
            vary={**inherited, **table.vary},
            position_tol=table.position_tol
            if table.position_tol is not None
            else spec.position_tol,
        )
        if track.flight and track.position_tol is None:
            raise ScenarioError(
                f"tracks.{name}.position_tol",
                "a flight track needs a tolerance on the position RMSE (m): set position_tol "
                "in the track or at the top of the suite",
            )
        if not track.flight and table.position_tol is not None:
            raise ScenarioError(
                f"tracks.{name}.position_tol",
                'is for flight tracks ([plant] model = "rigid-body") only',
            )
        tracks.append(track)
    suite = Suite(
        version=spec.version,
        title=spec.title,
        deadline=spec.deadline,
        tol=spec.tol,
        runs=spec.runs,
        seed=spec.seed,
        tracks=tuple(tracks),
        document=copy.deepcopy(document),
        folders=tuple(folders),
        position_tol=spec.position_tol,
    )
    for track in suite.tracks:  # each track's scenario must hold with a law in it
        sweep = suite.sweep(track, "paper-ppt", ("ts",))
        try:
            sweep.parse(sweep.document(0)[0])
        except ScenarioError as exc:
            where = exc.field if exc.field in track.vary else f"scenario.{exc.field}"
            raise ScenarioError(f"tracks.{track.name}.{where}", exc.message) from None
    return suite
