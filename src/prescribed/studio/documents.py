"""The page's state as scenario documents: one mapping for the page, its downloads and the tests.

The page sends its state as JSON::

    {"base": {"scenario": "paper-ts6-accel"}            # a shipped (or the served) file,
     # or   {"upload": "<TOML text>", "name": "mine.toml"},
     "settings": {"duration": 30.0, "plant.model": "euler", "disturbance.enters": "torque",
                  "disturbance.amplitude": [-0.5, 0, -0.5], "actuator.model": "rotors",
                  "control_rate": 1000.0, "sensors.attitude_noise": 0.0,
                  "sensors.rate_noise": 0.0, "sensors.delay": 1},
     "controllers": [{"kind": "paper-ppt", "params": {"ts": 6.1}}, {"kind": "px4"}]}

A flight's state (``[plant] model = "rigid-body"``) takes the settings of
:data:`FLIGHT_SETTINGS` and the position controller as ``"position": {"kind":
"se3", "params": {"kp": [6.5, 6.5, 15.0]}}``, laid over the base file's
``[position]`` table as a controller's parameters are over ``[controller]``.

:func:`documents` turns it into one scenario document per controller, the
base file with the settings and the controller's ``[controller]`` table laid
over it; :func:`toml_text` writes a document as TOML that ``tomllib`` reads
back to the same document, so a downloaded file given to ``prescribed run``
gives the page's metrics. Every setting is optional (left out, the base
file's value stands) and every parameter left out takes its default, as in a
file. Errors are :class:`~prescribed.errors.ScenarioError` naming the field.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
import re
from dataclasses import dataclass
from pathlib import Path

from ..errors import ScenarioError
from ..scenario.document import MAX_DOCUMENT_BYTES, parse_document, read_document
from ..scenario.flight import is_flight

#: Longest simulated duration a request may ask for, s.
MAX_DURATION = 120.0
#: Most control periods one run may have (120 s at 1 kHz).
MAX_PERIODS = 120_000
#: Most plant integration steps one run may have.
MAX_PLANT_STEPS = 480_000
#: Most controllers simulated side by side.
MAX_CONTROLLERS = 4
#: Largest uploaded scenario, bytes.
MAX_UPLOAD_BYTES = MAX_DOCUMENT_BYTES

#: The settings the page may send, each a dotted key of the scenario document
#: (``control_rate`` in Hz sets ``simulation.control_dt`` and ``simulation.dt``).
SETTINGS = (
    "duration",
    "plant.model",
    "disturbance.enters",
    "disturbance.amplitude",
    "disturbance.value",
    "actuator.model",
    "control_rate",
    "sensors.attitude_noise",
    "sensors.rate_noise",
    "sensors.delay",
)
#: The settings of a flight (``position.rate`` in Hz, a whole divisor of the control rate).
FLIGHT_SETTINGS = (
    "duration",
    "control_rate",
    "position.rate",
    "sensors.attitude_noise",
    "sensors.rate_noise",
    "sensors.delay",
)


class PageError(ScenarioError):
    """A :class:`ScenarioError` that says which controller's table it is in (or None).

    ``line`` replaces the message's text where the command line would print
    more than ``field: rule`` (an uploaded file's name first).
    """

    def __init__(
        self, field: str, message: str, controller: int | None = None, line: str | None = None
    ):
        super().__init__(field, message)
        self.controller = controller
        self.line = line

    def __str__(self) -> str:
        return self.line if self.line is not None else super().__str__()


@dataclass(frozen=True)
class Base:
    """The file a page state starts from: its document, its name and its folder."""

    document: dict
    name: str
    folder: Path | None


def read_base(path) -> Base:
    """A scenario file as a :class:`Base` (its folder is searched for ``module:Class`` laws)."""
    path = Path(path)
    return Base(read_document(path, MAX_UPLOAD_BYTES), path.name, path.resolve().parent)


def base_of(state: dict, served: dict[str, Base], folder: Path | None = None) -> Base:
    """The :class:`Base` a state names: a served file by name, or an uploaded TOML text.

    An upload's errors name the uploaded file, as ``prescribed validate`` would.
    """
    base = state.get("base") or {}
    if not isinstance(base, dict):
        raise ScenarioError("base", "must be an object")
    if "upload" in base:
        text, name = base["upload"], str(base.get("name") or "upload.toml")[:200]
        if not isinstance(text, str):
            raise ScenarioError("upload", "must be the text of a TOML file")
        raw = text.encode("utf-8")
        if len(raw) > MAX_UPLOAD_BYTES:
            raise PageError(
                "upload",
                f"{name} is larger than the {MAX_UPLOAD_BYTES} byte limit on input files",
                line=f"{name} is larger than the {MAX_UPLOAD_BYTES} byte limit on input files",
            )
        try:
            return Base(parse_document(raw), name, folder)
        except ScenarioError as exc:
            raise PageError("upload", str(exc), line=f"{name}: {exc}") from None
    name = base.get("scenario")
    if name not in served:
        shown = ", ".join(served)
        raise ScenarioError("scenario", f"must be one of {shown}, got {name!r}")
    return served[name]


def _set(doc: dict, dotted: str, value) -> None:
    table, _, key = dotted.rpartition(".")
    node = doc
    for part in table.split(".") if table else ():
        if not isinstance(node.get(part), dict):
            node[part] = {}
        node = node[part]
    node[key] = value


def _period(doc: dict) -> tuple[float, float]:
    """(dt, control period) of a document's ``[simulation]`` table, s."""
    sim = doc.get("simulation") if isinstance(doc.get("simulation"), dict) else {}
    dt = sim.get("dt", 1e-3)
    dt = dt if isinstance(dt, int | float) and not isinstance(dt, bool) and dt > 0 else 1e-3
    control = sim.get("control_dt", dt)
    ok = isinstance(control, int | float) and not isinstance(control, bool) and control > 0
    return float(dt), float(control) if ok else float(dt)


def _control_rate(doc: dict, rate) -> None:
    """Set the control period to 1/rate, the plant step at most the base file's dt."""
    if isinstance(rate, bool) or not isinstance(rate, int | float) or not math.isfinite(rate):
        raise ScenarioError("control_rate", f"must be a number of Hz, got {rate!r}")
    if not 0 < rate <= 10_000:
        raise ScenarioError("control_rate", f"must be in (0, 10000] Hz, got {rate!r}")
    dt, period = _period(doc)
    control = 1.0 / rate
    if control == period:
        return  # the base file's own grid stands as written
    substeps = max(1, math.ceil(control / dt - 1e-9))
    _set(doc, "simulation.dt", control / substeps)
    _set(doc, "simulation.control_dt", control)


def _actuator(doc: dict, model) -> None:
    if model not in ("ideal", "rotors"):
        raise ScenarioError("actuator.model", f'must be "ideal" or "rotors", got {model!r}')
    table = doc.get("actuator") if isinstance(doc.get("actuator"), dict) else {}
    if table.get("model", "ideal") != model:  # the base file's rotor keys stay with rotors
        doc["actuator"] = {"model": model}


def apply_settings(doc: dict, settings: dict, allowed: tuple[str, ...] = SETTINGS) -> None:
    """Lay the page's ``settings`` (keys of ``allowed``) over a scenario document, in place."""
    if not isinstance(settings, dict):
        raise ScenarioError("settings", "must be an object")
    for key, value in settings.items():
        if key not in allowed:
            raise ScenarioError(str(key)[:60], "unknown setting")
        if key == "control_rate":
            _control_rate(doc, value)
        elif key == "actuator.model":
            _actuator(doc, value)
        elif key.startswith("disturbance.") and key != "disturbance.enters":
            table = doc.get("disturbance")
            have = isinstance(table, dict) and key.split(".")[1] in table
            if not have:
                raise ScenarioError(key, "the base file's disturbance has no such key")
            _set(doc, key, value)
        else:
            _set(doc, key, value)


def controller_tables(state: dict, base: Base) -> list[dict]:
    """The ``[controller]`` table of each controller the state names, base parameters first.

    A controller of the base file's kind starts from the base file's table;
    the page's parameters are laid over it. Without controllers the base
    file's own is used.
    """
    own = base.document.get("controller")
    own = own if isinstance(own, dict) else {}
    chosen = state.get("controllers") or [{"kind": own.get("kind")}]
    if not isinstance(chosen, list) or len(chosen) > MAX_CONTROLLERS:
        raise ScenarioError("controllers", f"choose 1 to {MAX_CONTROLLERS} controllers")
    tables = []
    for entry in chosen:
        params = entry.get("params") or {} if isinstance(entry, dict) else None
        if not isinstance(params, dict):
            raise ScenarioError("controllers", "each must be an object with kind and params")
        kind = entry.get("kind")
        table = {k: v for k, v in own.items()} if kind == own.get("kind") else {"kind": kind}
        table.update({k: v for k, v in params.items() if v is not None and k != "kind"})
        tables.append(table)
    kinds = [t.get("kind") for t in tables]
    if len(set(map(str, kinds))) != len(kinds):
        raise ScenarioError("controllers", "choose each controller once")
    return tables


def documents(state: dict, served: dict[str, Base], folder: Path | None = None):
    """One scenario document per controller, and the :class:`Base` they start from.

    Parameters
    ----------
    state : dict
        The page's state (see the module docstring).
    served : dict of Base
        The files the page may name, by name.
    folder : path, optional
        Searched for ``module:Class`` laws of an uploaded file.

    Returns
    -------
    list of dict, Base
    """
    if not isinstance(state, dict):
        raise ScenarioError("state", "must be an object")
    base = base_of(state, served, folder)
    common = copy.deepcopy(base.document)
    flight = is_flight(common)
    apply_settings(common, state.get("settings") or {}, FLIGHT_SETTINGS if flight else SETTINGS)
    if flight:
        common["position"] = position_table(common.get("position"), state.get("position"))
    elif state.get("position") is not None:
        raise ScenarioError(
            "position", 'only a flight ([plant] model = "rigid-body") has a position controller'
        )
    out = []
    for table in controller_tables(state, base):
        doc = copy.deepcopy(common)
        doc["controller"] = table
        out.append(doc)
    return out, base


def position_table(own, chosen) -> dict:
    """A flight's ``[position]`` table: the page's ``{"kind", "params"}`` over the base's.

    A kind other than the base file's starts from ``{"kind": kind}`` (and the
    base file's ``rate``, which is the loop's, not the controller's).
    """
    own = own if isinstance(own, dict) else {}
    if chosen is None:
        return own
    params = chosen.get("params") or {} if isinstance(chosen, dict) else None
    if not isinstance(params, dict):
        raise ScenarioError("position", "must be an object with kind and params")
    kind = chosen.get("kind", own.get("kind"))
    if kind == own.get("kind"):
        table = dict(own)
    else:
        table = {"kind": kind, **({"rate": own["rate"]} if "rate" in own else {})}
    table.update({k: v for k, v in params.items() if v is not None and k not in ("kind", "rate")})
    return table


def check_bounds(scenario) -> None:
    """Refuse a scenario larger than one request may simulate (naming the field)."""
    from ..scenario.flight import FlightScenario
    from ..sim.simulate import Adaptive, step_count

    if isinstance(scenario, FlightScenario):
        return check_flight_bounds(scenario)
    if isinstance(scenario.method, Adaptive):
        raise ScenarioError(
            "simulation.method",
            'the studio runs fixed-step methods; set method = "rk4" (or rk3, midpoint, euler)',
        )
    if scenario.duration > MAX_DURATION:
        raise ScenarioError(
            "duration",
            f"the studio simulates at most {MAX_DURATION:g} s, got {scenario.duration:g}",
        )
    periods = step_count(scenario.duration, scenario.method.dt)
    if periods > MAX_PERIODS:
        raise ScenarioError(
            "control_rate",
            f"{periods} control periods: the studio takes at "
            f"most {MAX_PERIODS}; lower the rate or the duration",
        )
    if periods * scenario.method.substeps > MAX_PLANT_STEPS:
        raise ScenarioError(
            "simulation.dt",
            f"{periods * scenario.method.substeps} plant "
            f"steps: the studio takes at most {MAX_PLANT_STEPS}; raise dt",
        )


def check_flight_bounds(scenario) -> None:
    """Refuse a flight longer, or of more periods or plant steps, than one request may fly."""
    if scenario.duration > MAX_DURATION:
        raise ScenarioError(
            "duration",
            f"the studio simulates at most {MAX_DURATION:g} s, got {scenario.duration:g}",
        )
    periods = round(scenario.duration / scenario.period)
    if periods > MAX_PERIODS:
        raise ScenarioError(
            "control_rate",
            f"{periods} control periods: the studio takes at "
            f"most {MAX_PERIODS}; lower the rate or the duration",
        )
    if periods * scenario.substeps > MAX_PLANT_STEPS:
        raise ScenarioError(
            "simulation.dt",
            f"{periods * scenario.substeps} plant "
            f"steps: the studio takes at most {MAX_PLANT_STEPS}; raise dt",
        )


def share_deadline(docs: list[dict], deadline: float | None, fields_of) -> None:
    """Give controllers after the first the first one's ts where they have a ts and none is set.

    ``fields_of(kind)`` gives the field names of a kind (as compare does, so that
    ``error_at_ts`` is read at the same time for every law).
    """
    if deadline is None:
        return
    for doc in docs[1:]:
        table = doc["controller"]
        if "ts" not in table and "ts" in fields_of(table.get("kind")):
            table["ts"] = deadline


# --------------------------------------------------------------------------- TOML text

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else json.dumps(key, ensure_ascii=False)


def _value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # JSON's escapes are TOML's
    if isinstance(value, list | tuple):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        items = ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items())
        return "{ " + items + " }" if items else "{}"
    raise ScenarioError("", f"cannot write {type(value).__name__} values as TOML")


def toml_text(document: dict, header: str | None = None) -> str:
    """A TOML document that :func:`tomllib.loads` reads back equal to ``document``.

    Top-level scalars come first, then one ``[table]`` per top-level table
    (nested tables as ``[a.b]``); lists and tables inside lists are inline.
    """
    lines = [f"# {line}".rstrip() for line in (header or "").splitlines()]

    def table(node: dict, path: list[str]):
        scalars = [(k, v) for k, v in node.items() if not isinstance(v, dict)]
        tables = [(k, v) for k, v in node.items() if isinstance(v, dict)]
        if path:
            lines.append("")
            lines.append("[" + ".".join(_key(p) for p in path) + "]")
        lines.extend(f"{_key(k)} = {_value(v)}" for k, v in scalars)
        for k, v in tables:
            table(v, [*path, k])

    table(document, [])
    return "\n".join(lines).lstrip("\n") + "\n"


def law_fields(kind, folder=None) -> set[str]:
    """The field names of the law a kind names (empty for an unknown kind)."""
    from ..control.registry import UnknownLawError, law_class

    try:
        cls = law_class(kind, [folder] if folder is not None else [])
    except UnknownLawError:
        return set()
    return {f.name for f in dataclasses.fields(cls)}


def effective(law) -> dict:
    """A law's field values as the page shows them (enums as values, arrays as lists)."""
    from ..scenario.laws import controller_table

    table = controller_table(law)
    table.pop("kind")
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in table.items()
    }
