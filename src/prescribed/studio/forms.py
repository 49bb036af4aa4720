"""The page's fields, generated from a law's dataclass and from the scenario's settings.

Every init field of a law class becomes one field spec (a JSON object the
page renders): a number (``float``) or an integer becomes a slider with a
number field, its range from the default (0 to 4 × the default, or 0 to 1 for
a zero default; widened to hold the current value), a 3-vector three number
fields (a diagonal 3 × 3 inertia its diagonal), an enum a select, a boolean
a checkbox, and anything else a text field holding JSON. User laws
(``module:Class``) get the same fields, since they are the same dataclasses.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import numbers
import re

import numpy as np

from ..blocks.layout import default_of, plant_default


def nice_step(span: float, divisions: int = 200) -> float:
    """The largest 1, 2 or 5 × 10^k at most ``span / divisions`` (a slider's step)."""
    raw = span / divisions
    if not (math.isfinite(raw) and raw > 0):
        return 1.0
    power = 10.0 ** math.floor(math.log10(raw))
    return max(m * power for m in (1, 2, 5) if m * power <= raw * (1 + 1e-12))


def number_range(reference, value, integer: bool = False) -> dict:
    """``min``, ``max`` and ``step`` of a slider around a default ``reference``."""
    r = reference if _finite(reference) else value if _finite(value) else 1.0
    lo, hi = (0.0, 4.0 * r) if r > 0 else (4.0 * r, 0.0) if r < 0 else (0.0, 1.0)
    if _finite(value):
        lo, hi = min(lo, float(value)), max(hi, float(value))
    if integer:
        lo, hi = math.floor(lo), max(math.ceil(hi), math.floor(lo) + 4)
        return {"min": lo, "max": hi, "step": 1}
    return {"min": lo, "max": hi, "step": nice_step(hi - lo)}


def _finite(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


def _number(v):
    return float(v) if _finite(v) else None


def field_docs(cls) -> dict[str, str]:
    """The first sentence of each parameter in a numpydoc ``Parameters`` section."""
    text = cls.__doc__ or ""
    docs: dict[str, str] = {}
    names: list[str] = []
    for line in text.splitlines():
        head = re.match(r"^\s{0,4}([A-Za-z_][\w, ]*) : ", line)
        if head:
            names = [n.strip() for n in head.group(1).split(",")]
            continue
        if names and line.strip() and line.startswith(" " * 8):
            for name in names:
                docs.setdefault(name, "")
                if not docs[name].endswith("."):
                    docs[name] = (docs[name] + " " + line.strip()).strip()
        elif not line.strip():
            names = []
    return {k: v.split(". ")[0].rstrip(".") for k, v in docs.items()}


def _spec(name: str, default, value, doc: str = "", diagonal: bool = False) -> dict:
    """The page field of one law field; ``diagonal``: a diagonal 3×3 value is shown as its
    diagonal (a field that reads the plant's inertia, which the scenario file gives so)."""
    spec = {"name": name, "label": name, "doc": doc}
    member = value if isinstance(value, enum.Enum) else default
    if isinstance(member, enum.Enum):
        return {
            **spec,
            "type": "enum",
            "choices": [m.value for m in type(member)],
            "value": (value.value if isinstance(value, enum.Enum) else value),
        }
    if isinstance(default, bool | np.bool_) or isinstance(value, bool | np.bool_):
        return {**spec, "type": "bool", "value": bool(value)}
    if isinstance(default, numbers.Integral) and not isinstance(default, bool):
        return {
            **spec,
            "type": "int",
            "value": int(value),
            **number_range(default, value, integer=True),
        }
    if isinstance(default, numbers.Real) or isinstance(value, numbers.Real):
        return {**spec, "type": "number", "value": _number(value), **number_range(default, value)}
    arr = np.asarray(value if value is not None else default, dtype=float)
    if arr.shape == (3, 3) and diagonal and np.allclose(arr, np.diag(np.diag(arr)), rtol=0, atol=0):
        arr = np.diag(arr)  # shown as the diagonal the scenario file gives
    if arr.shape == (3,):
        ref = np.asarray(default, dtype=float) if default is not dataclasses.MISSING else arr
        ref = ref if ref.shape == (3,) else arr
        return {
            **spec,
            "type": "vector",
            "value": [_number(v) for v in arr],
            "ranges": [number_range(float(r), float(v)) for r, v in zip(ref, arr, strict=True)],
        }
    return {**spec, "type": "json", "value": arr.tolist()}


def law_form(cls, law=None) -> list[dict]:
    """One field spec per init field of the law class ``cls``, valued from the instance ``law``."""
    docs = field_docs(cls)
    specs = []
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        default = default_of(f)
        value = getattr(law, f.name) if law is not None else default
        if value is dataclasses.MISSING:
            value = None
        marker = plant_default(f)
        specs.append(
            _spec(
                f.name,
                default,
                value,
                docs.get(f.name, ""),
                diagonal=marker is not None and marker.quantity == "inertia",
            )
        )
    return specs


_LABELS = {
    "duration": "duration (s)",
    "plant.model": "plant model",
    "disturbance.enters": "disturbance enters as",
    "disturbance.amplitude": "disturbance amplitude",
    "disturbance.value": "disturbance value",
    "actuator.model": "actuator",
    "control_rate": "control rate (Hz)",
    "sensors.attitude_noise": "attitude noise σΘ (rad)",
    "sensors.rate_noise": "rate noise σω (rad/s)",
    "sensors.delay": "sensor delay (periods)",
}


def settings_form(document: dict, scenario) -> list[dict]:
    """The scenario-wide fields, valued from the base file (``document``) and its scenario."""
    from .documents import MAX_DURATION

    disturbance = (
        document.get("disturbance") if isinstance(document.get("disturbance"), dict) else {}
    )
    period = scenario.method.dt
    sensors = scenario.sensors
    specs = [
        {
            "name": "duration",
            "type": "number",
            "value": scenario.duration,
            "min": 0.0,
            "max": MAX_DURATION,
            "step": 0.5,
        },
        {
            "name": "plant.model",
            "type": "enum",
            "choices": ["euler", "quaternion"],
            "value": scenario.plant.model.value,
        },
        {
            "name": "disturbance.enters",
            "type": "enum",
            "choices": ["torque", "acceleration"],
            "value": disturbance.get("enters", "torque"),
        },
    ]
    for key in ("amplitude", "value"):
        vector = disturbance.get(key)
        if isinstance(vector, list) and len(vector) == 3 and all(map(_finite, vector)):
            spec = _spec(f"disturbance.{key}", [float(v) for v in vector], np.array(vector))
            specs.append(spec)
    specs += [
        {
            "name": "actuator.model",
            "type": "enum",
            "choices": ["ideal", "rotors"],
            "value": "rotors" if scenario.actuator.has_rotors else "ideal",
        },
        {
            "name": "control_rate",
            "type": "number",
            "value": 1.0 / period,
            "min": 50.0,
            "max": 4000.0,
            "step": 50.0,
        },
    ]
    from .flights import sensor_fields

    specs += sensor_fields(sensors)
    for spec in specs:
        spec.setdefault("label", _LABELS.get(spec["name"], spec["name"]))
        spec["label"] = _LABELS.get(spec["name"], spec["label"])
        spec.setdefault("doc", "")
    return specs


def page_form(state: dict, served: dict, folder=None) -> dict:
    """The fields of a page state: its settings and each chosen controller's law fields.

    Only the state's base file and kinds count here (the page lays the values
    it was given over them); values are those of the validated scenarios.
    """
    from ..control.registry import kind_of
    from .documents import PageError
    from .runs import prepare

    kinds = [{"kind": c.get("kind")} for c in state.get("controllers") or [] if isinstance(c, dict)]
    base = state.get("base")
    asked = {"base": base, "controllers": kinds}
    position = state.get("position")
    if isinstance(position, dict) and "kind" in position:
        asked["position"] = {"kind": position["kind"]}
    try:
        prepared = prepare(asked, served, folder)
    except PageError as exc:
        if exc.field == "upload" or not (isinstance(base, dict) and "upload" in base):
            raise
        if exc.field.startswith("controller") and kinds and exc.controller != 0:
            raise  # a chosen kind, not the file, is wrong
        name = str(base.get("name") or "upload.toml")[:200]  # as `prescribed validate` says it
        raise PageError("upload", str(exc), line=f"{name}: {exc}") from None
    first = prepared.scenarios[0]
    if prepared.flight:
        return flight_form(prepared, served, folder)
    return {
        "title": first.title,
        "flight": False,
        "settings": settings_form(prepared.documents[0], first),
        "controllers": [
            {"kind": kind_of(sc.controller), "fields": law_form(type(sc.controller), sc.controller)}
            for sc in prepared.scenarios
        ],
        "ts": prepared.deadline,
    }


def flight_form(prepared, served: dict, folder=None) -> dict:
    """The fields of a flight: its settings, each attitude law's and the position controller's."""
    from ..control.registry import kind_of
    from . import catalogue
    from .flights import flight_settings_form

    first = prepared.scenarios[0]
    folders = [p for p in (first.folder, folder) if p is not None]
    found = catalogue.find(folders, served).blocks.get("position", ())
    return {
        "title": first.title,
        "flight": True,
        "settings": flight_settings_form(first),
        "controllers": [
            {"kind": kind_of(sc.controller), "fields": law_form(type(sc.controller), sc.controller)}
            for sc in prepared.scenarios
        ],
        "position": position_form(first, prepared.documents[0], found),
        "ts": None,
    }


def position_form(scenario, document: dict, found=()) -> dict:
    """The position controller's kind, the kinds the page offers and its fields."""
    from ..scenario.flight import POSITION_KINDS
    from .flights import position_kind

    kind = position_kind(scenario, document)
    kinds = [*POSITION_KINDS, *(k for k in sorted(found) if k not in POSITION_KINDS)]
    if kind not in kinds:
        kinds.append(kind)
    fields = [f for f in law_form(type(scenario.position), scenario.position)]
    return {"kind": kind, "kinds": kinds, "fields": fields}
