"""Scenario tables for actuators and sensors, and the shared field types (the schema's edge).

Every table forbids unknown keys. The ``[controller]`` table is generated
from the law's dataclass, see :mod:`prescribed.scenario.laws`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field

from ..errors import ScenarioError
from ..model.actuators import IDEAL_ACTUATOR, RotorActuator
from ..model.rotors import RotorParams
from ..model.sensors import Sensors

# Numbers must be TOML numbers: strict mode refuses strings and booleans (integers are floats).
Finite = Annotated[float, Field(allow_inf_nan=False, strict=True)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False, strict=True)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False, strict=True)]
Vec3 = tuple[Finite, Finite, Finite]
Vec4 = tuple[Finite, Finite, Finite, Finite]
Inertia = Vec3 | tuple[Vec3, Vec3, Vec3]


class Table(BaseModel):
    """A TOML table: frozen, unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    def given(self, *exclude) -> dict:
        """The keys the file set (others keep the class defaults), minus ``exclude``."""
        skip = {"kind", "inertia", *exclude}
        return {k: getattr(self, k) for k in self.model_fields_set if k not in skip}


class ActuatorTable(Table):
    model: Literal["ideal", "rotors"] = "ideal"
    time_constant: NonNegative | None = None
    yaw_priority: Literal["normal", "low"] | None = None
    arm_length: Positive | None = None
    lift_coefficient: Positive | None = None
    drag_coefficient: Positive | None = None
    speed_min: NonNegative | None = None
    speed_max: Positive | None = None
    mass: Positive | None = None

    def build(self):
        if self.model == "ideal":
            if self.model_fields_set - {"model"}:
                key = sorted(self.model_fields_set - {"model"})[0]
                raise ScenarioError(key, 'is only used with model = "rotors"')
            return IDEAL_ACTUATOR
        rotor_keys = (
            "arm_length",
            "lift_coefficient",
            "drag_coefficient",
            "speed_min",
            "speed_max",
            "mass",
        )
        given = self.given("model")
        rotors = RotorParams(**{k: given.pop(k) for k in rotor_keys if k in given})
        return RotorActuator(rotors=rotors, **given)


class SensorsTable(Table):
    delay: Annotated[int, Field(ge=0, le=10_000, strict=True)] = 0
    attitude_noise: NonNegative = 0.0
    rate_noise: NonNegative = 0.0
    seed: Annotated[int, Field(ge=0, lt=2**63, strict=True)] = 0

    def build(self):
        return Sensors(self.delay, self.attitude_noise, self.rate_noise, self.seed)


def _field_path(loc) -> str:
    parts = []
    for i, part in enumerate(loc):
        # Pydantic puts the union tag (e.g. "paper-ppt") into the location; drop it.
        if i == 1 and loc[0] in _UNION_TABLES and part in _TAGS:
            continue
        if isinstance(part, str) and ("[" in part or part in ("float", "str")):
            continue  # a union member's type name, e.g. "tuple[float, float, float]"
        if isinstance(part, int):
            parts[-1] = f"{parts[-1]}[{part}]" if parts else f"[{part}]"
            continue
        parts.append(str(part))
    return ".".join(parts)


_TAGS: set = set()
_UNION_TABLES: tuple = ()


def _list_rule(loc) -> str:
    if loc and loc[-1] == "quaternion":
        return "must be a list of 4 numbers [w, x, y, z]"
    return "must be a list of 3 numbers (or 3 lists of 3 for inertia)"


def describe_error(error: dict) -> tuple[str, str]:
    """(dotted field, rule) for one pydantic error, as the CLI prints it."""
    loc = error["loc"]
    if error["type"] in ("missing", "too_long", "too_short") and loc and isinstance(loc[-1], int):
        return _field_path(loc[:-1]), _list_rule(loc[:-1])
    if error["type"] == "too_long" or error["type"] == "too_short":
        return _field_path(loc), _list_rule(loc)
    field = _field_path(loc)
    ctx = error.get("ctx") or {}
    inner = ctx.get("error")
    if isinstance(inner, ScenarioError):
        prefix = f"{field}." if field else ""
        return prefix + inner.field, inner.message
    msg = error["msg"].removeprefix("Value error, ")
    if error["type"] == "extra_forbidden":
        return field, "unknown key"
    if error["type"] == "missing":
        return field, "required key is missing"
    if error["type"] == "union_tag_invalid":
        return f"{field}.kind", msg
    if error["type"] == "union_tag_not_found":
        return f"{field}.kind", "required key is missing"
    if "input" in error and error["type"] not in ("model_type", "dict_type"):
        shown = repr(error["input"])
        if len(shown) > 60:
            shown = shown[:57] + "..."
        msg = f"{msg} (got {shown})"
    return field, msg


def _folders(folder) -> list[Path]:
    if folder is None:
        return []
    if isinstance(folder, str | Path):
        return [Path(folder)]
    return [f if isinstance(f, Path) else Path(f) for f in folder]


def _build(table: str, build, *args):
    """Build a parameter object; its ValueError ("<key> must …") names the key."""
    try:
        return build(*args)
    except ScenarioError as exc:
        raise ScenarioError(f"{table}.{exc.field}", exc.message) from None
    except ValueError as exc:
        key, _, rule = str(exc).partition(" ")
        raise ScenarioError(f"{table}.{key}", rule) from None
