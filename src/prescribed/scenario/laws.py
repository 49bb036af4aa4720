"""The ``[controller]`` table: ``kind`` names a law class, the other keys are its fields.

One path for built-in and user laws: the keys are the law dataclass's fields,
checked strictly (numbers must be TOML numbers, never strings or booleans;
enums take their string values), then the class validates its own values.
A field left out keeps its default; a default :func:`~prescribed.from_plant`
marker then takes the scenario's plant or actuator value, as it does from
Python (see :mod:`prescribed._from_plant`).
"""

from __future__ import annotations

import dataclasses
import enum
import math
import numbers

import numpy as np

from .._from_plant import is_from_plant, vehicle_values
from ..blocks.layout import default_of, default_shapes, plant_default
from ..control.law import deadline_of
from ..control.registry import UnknownLawError, law_class
from ..errors import ScenarioError


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def _numbers(value, key):
    """A nested list of finite numbers, as a float array."""

    def check(v):
        if isinstance(v, list | tuple):
            for item in v:
                check(item)
        elif not _is_number(v):
            raise ScenarioError(key, f"must be a number or a list of numbers, got {v!r}")
        elif not math.isfinite(v):
            raise ScenarioError(key, f"must be finite, got {v!r}")

    check(value)
    try:
        return np.array(value, dtype=float)
    except ValueError:
        raise ScenarioError(key, f"must be a list of numbers of one shape, got {value!r}") from None


def convert(field: dataclasses.Field, value, key: str, held_shape=None):
    """A TOML value for a law field, checked against the field's default (or annotation).

    ``held_shape`` is the shape the class holds the default in once built (see
    :func:`~prescribed.blocks.layout.default_shapes`); where it differs from
    the declared default's, the class reshapes the value itself and checks it.
    """
    default = default_of(field)
    annotation = str(field.type)
    if isinstance(default, enum.Enum):
        choices = [m.value for m in type(default)]
        if value not in choices:
            shown = ", ".join(repr(c) for c in choices)
            raise ScenarioError(key, f"must be one of {shown}, got {value!r}")
        return type(default)(value)
    if isinstance(default, bool) or annotation == "bool":
        if not isinstance(value, bool):
            raise ScenarioError(key, f"must be true or false, got {value!r}")
        return value
    if (isinstance(default, numbers.Integral) and not isinstance(default, bool)) or (
        annotation == "int"
    ):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ScenarioError(key, f"must be an integer, got {value!r}")
        return value
    if _is_number(default) or annotation == "float":
        if not _is_number(value):
            raise ScenarioError(key, f"must be a number, got {value!r}")
        if not math.isfinite(value):
            raise ScenarioError(key, f"must be finite, got {value!r}")
        return float(value)
    expected = np.shape(default) if default is not dataclasses.MISSING else ()
    marker = plant_default(field)
    inertia = marker is not None and marker.quantity == "inertia"  # diagonal or 3×3
    reshaped = held_shape is not None and held_shape != expected
    if expected and not (inertia or reshaped):
        if not isinstance(value, list):  # an array field takes a list of its default's shape
            raise ScenarioError(key, f"must be a list of shape {expected}, got {value!r}")
        arr = _numbers(value, key)
        if arr.shape != expected:
            raise ScenarioError(key, f"must have shape {expected}, got {arr.shape}")
        return arr
    if _is_number(value):
        if not math.isfinite(value):
            raise ScenarioError(key, f"must be finite, got {value!r}")
        return value
    return _numbers(value, key)


def build_block(cls, table: dict, section: str, defaults: dict):
    """An instance of ``cls`` from a TOML table whose keys (besides ``kind``) are its fields.

    ``defaults`` fill fields the table leaves out. Errors name ``<section>.<field>``.
    """
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    shapes = default_shapes(cls)
    kwargs = {}
    for key, value in table.items():
        if key == "kind":
            continue
        if key not in fields:
            known = ", ".join(fields) or "none"
            raise ScenarioError(
                f"{section}.{key}",
                f"unknown key for kind {table.get('kind')!r} (its keys: {known})",
            )
        kwargs[key] = convert(fields[key], value, f"{section}.{key}", shapes.get(key))
    for key, value in defaults.items():
        if key in fields and key not in kwargs:
            kwargs[key] = value
    missing = [
        n for n, f in fields.items() if n not in kwargs and default_of(f) is dataclasses.MISSING
    ]
    if missing:
        raise ScenarioError(f"{section}.{missing[0]}", "required key is missing")
    try:
        return cls(**kwargs)
    except ScenarioError as exc:
        raise ScenarioError(f"{section}.{exc.field}", exc.message) from None
    except (ValueError, TypeError) as exc:
        text = str(exc)
        name, _, rule = text.partition(" ")
        name = name.removesuffix(":")  # "path: <file> line 4: …" names its field too
        if name in fields:
            raise ScenarioError(f"{section}.{name}", rule) from None
        raise ScenarioError(section, text) from None


def build_controller(table, plant, duration=None, search=(), actuator=None):
    """The law instance of a ``[controller]`` table.

    Parameters
    ----------
    table : dict
        The TOML table; ``kind`` names the law (see :mod:`prescribed.control.registry`).
    plant : Plant
    actuator : IdealActuator or RotorActuator, optional
        The vehicle the law is bound to: they give the fields whose default is
        a :func:`~prescribed.from_plant` marker and that the table leaves out.
    duration : float, optional
        The scenario's duration; a law's ts must not exceed it.
    search : sequence of path
        Folders searched for a ``module:Class`` kind's module.

    Raises
    ------
    ScenarioError
        Naming ``controller.kind`` or ``controller.<field>``.
    """
    if not isinstance(table, dict):
        raise ScenarioError("controller", "must be a table")
    if "kind" not in table:
        raise ScenarioError("controller.kind", "required key is missing")
    try:
        cls = law_class(table["kind"], search)
    except UnknownLawError as exc:
        raise ScenarioError("controller.kind", str(exc)) from None
    law = build_block(cls, table, "controller", vehicle_values(cls, plant, actuator))
    ts = deadline_of(law)
    if duration is not None and ts is not None and ts > duration:
        fields = {f.name for f in dataclasses.fields(cls)}
        key = "controller.ts" if "ts" in fields else "controller"
        raise ScenarioError(key, f"must be ≤ duration ({duration}), got {ts}")
    return law


def option_value(text: str):
    """A ``KEY=VALUE`` option's value: a TOML value (5.0, [1, 2, 3], "x"), else the bare text."""
    import tomllib

    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def _textual_fields(cls) -> set[str]:
    """Fields of a law class whose values are text (enums, strings)."""
    return {f.name for f in dataclasses.fields(cls) if isinstance(f.default, enum.Enum | str)}


def options_table(kind: str, pairs, search=()) -> dict:
    """The ``[controller]`` table of ``kind`` with fields from ``KEY=VALUE`` texts, as
    ``export c --controller KIND KEY=VALUE …`` takes them.

    Each value is read as TOML (``k=5.0``, ``gains=[1, 2, 3]``), except for fields
    whose default is text (an enum or a string), which keep the text as given
    (``px4_version=1.15`` is a version, not a number); quotes round such a value are
    dropped. :func:`build_controller` then checks the table.

    Raises
    ------
    ValueError
        A text that is not ``KEY=VALUE`` with a field name, or a key given twice.
    """
    table: dict = {"kind": kind}
    try:
        textual = _textual_fields(law_class(kind, search))
    except (UnknownLawError, TypeError, ImportError):
        textual = set()  # build_controller names the unknown kind
    for pair in pairs:
        key, _, value = pair.partition("=")
        key = key.strip()
        if not key or key == "kind":
            raise ValueError(f"{pair!r}: must be KEY=VALUE with a field of the law")
        if key in table:
            raise ValueError(f"{key} is given twice")
        table[key] = value.strip().strip("\"'") if key in textual else option_value(value.strip())
    return table


def controller_table(law) -> dict:
    """The ``[controller]`` table that rebuilds ``law`` (enums as their values, arrays as lists)."""
    from ..control.registry import kind_of

    table = {"kind": kind_of(law)}
    for f in dataclasses.fields(law):
        value = getattr(law, f.name)
        if is_from_plant(value):  # left out: the plant's value again when rebuilt
            continue
        if isinstance(value, enum.Enum):
            value = value.value
        elif isinstance(value, np.ndarray):
            value = value.tolist()
        elif isinstance(value, np.generic):
            value = value.item()
        table[f.name] = value
    return table
