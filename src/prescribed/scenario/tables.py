"""Scenario tables for controllers, actuators and sensors (the TOML schema's edge).

Each controller kind has a table whose keys are the parameters of its class
in :mod:`prescribed.control`; keys left out take the class defaults.
Every table forbids unknown keys.
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import BaseModel, ConfigDict, Field, field_validator

from .._checks import inertia_matrix
from ..control import (
    AfterTs,
    Backstepping,
    FiniteTime,
    FixedTime,
    PaperPPT,
    PredefinedTime,
    PTScaling,
    PX4Cascade,
    SlidingMode,
    ZeroTorque,
)
from ..errors import ScenarioError
from ..model.actuators import IDEAL_ACTUATOR, RotorActuator
from ..model.rotors import RotorParams
from ..model.sensors import Sensors

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Vec3 = tuple[Finite, Finite, Finite]
Inertia = Vec3 | tuple[Vec3, Vec3, Vec3]


class Table(BaseModel):
    """A TOML table: frozen, unknown keys are errors."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    def given(self, *exclude) -> dict:
        """The keys the file set (others keep the class defaults), minus ``exclude``."""
        skip = {"kind", "inertia", *exclude}
        return {k: getattr(self, k) for k in self.model_fields_set if k not in skip}


class _ControllerTable(Table):
    inertia: Inertia | None = None

    @field_validator("inertia")
    @classmethod
    def _positive_definite(cls, v):
        if v is not None:
            inertia_matrix(v, "inertia")
        return v

    def _model_inertia(self, plant):
        return plant.inertia if self.inertia is None else self.inertia


class PaperPPTTable(_ControllerTable):
    kind: Literal["paper-ppt"]
    ts: Positive
    eta1: Positive = 1.76
    eta2: Positive = 2.32
    c1: Positive = 5.0
    c2: Positive = 5.0
    after_ts: Literal["as-printed", "corrected"] = "as-printed"

    def build(self, plant):
        kw = self.given("after_ts")
        return PaperPPT(**kw, after_ts=AfterTs(self.after_ts), inertia=self._model_inertia(plant))


class BacksteppingTable(_ControllerTable):
    kind: Literal["backstepping"]
    c1: Positive = 5.0
    c2: Positive = 5.0
    after_ts: Literal["as-printed", "corrected"] = "as-printed"

    def build(self, plant):
        kw = self.given("after_ts")
        return Backstepping(**kw, after_ts=AfterTs(self.after_ts),
                            inertia=self._model_inertia(plant))  # fmt: skip


class PX4CascadeTable(_ControllerTable):
    kind: Literal["px4-cascade"]
    attitude_p: Vec3 | None = None
    rate_p: Vec3 | None = None
    rate_i: Vec3 | None = None
    rate_d: Vec3 | None = None
    rate_ff: Vec3 | None = None
    integrator_limit: Vec3 | None = None
    rate_max: Vec3 | None = None
    torque_limit: Vec3 | None = None

    def build(self, plant):
        return PX4Cascade(**self.given(), inertia=self._model_inertia(plant))


class SlidingModeTable(_ControllerTable):
    kind: Literal["smc"]
    lam: Positive | None = None
    delta: NonNegative | None = None
    eta: Positive | None = None
    width: Positive | None = None
    boundary: Literal["sat", "tanh"] | None = None

    def build(self, plant):
        return SlidingMode(**self.given(), inertia=self._model_inertia(plant))


class FiniteTimeTable(_ControllerTable):
    kind: Literal["finite-time"]
    k1: Positive | None = None
    k2: Positive | None = None
    a2: Annotated[float, Field(gt=0, lt=1)] | None = None

    def build(self, plant):
        return FiniteTime(**self.given(), inertia=self._model_inertia(plant))


class FixedTimeTable(_ControllerTable):
    kind: Literal["fixed-time"]
    alpha1: Positive | None = None
    beta1: Positive | None = None
    alpha2: Positive | None = None
    beta2: Positive | None = None
    p: Annotated[float, Field(gt=0, lt=1)] | None = None
    q: Annotated[float, Field(gt=1, allow_inf_nan=False)] | None = None
    epsilon: Positive | None = None

    def build(self, plant):
        return FixedTime(**self.given(), inertia=self._model_inertia(plant))


class PTScalingTable(_ControllerTable):
    kind: Literal["pt-scaling"]
    ts: Positive
    h: Positive | None = None
    k1: Positive | None = None
    k2: Positive | None = None

    def build(self, plant):
        return PTScaling(**self.given(), inertia=self._model_inertia(plant))


class PredefinedTimeTable(_ControllerTable):
    kind: Literal["predefined-time"]
    t1: Positive | None = None
    t2: Positive | None = None
    p: Annotated[float, Field(gt=0, le=1)] | None = None
    epsilon: Positive | None = None

    def build(self, plant):
        return PredefinedTime(**self.given(), inertia=self._model_inertia(plant))


class ZeroTorqueTable(Table):
    kind: Literal["none"]

    def build(self, plant):
        return ZeroTorque()


ControllerTable = Annotated[
    PaperPPTTable | BacksteppingTable | PX4CascadeTable | SlidingModeTable | FiniteTimeTable
    | FixedTimeTable | PTScalingTable | PredefinedTimeTable | ZeroTorqueTable,
    Field(discriminator="kind"),
]  # fmt: skip
CONTROLLER_TAGS = ("paper-ppt", "backstepping", "px4-cascade", "smc", "finite-time",
                   "fixed-time", "pt-scaling", "predefined-time", "none")  # fmt: skip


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
        rotor_keys = ("arm_length", "lift_coefficient", "drag_coefficient", "speed_min",
                      "speed_max", "mass")  # fmt: skip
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
