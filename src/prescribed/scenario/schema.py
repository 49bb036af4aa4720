"""Scenario files: TOML → validated schema → parameter objects. Strings end here.

The schema is public (see the README). Unknown keys are errors, every number
must be finite, and each error names its field, e.g.
``controller.ts: must be ≤ duration (30.0), got 40.0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, field_validator, model_validator

from .._checks import inertia_matrix
from .._from_plant import bind
from ..control.law import deadline_of
from ..errors import ScenarioError
from ..model.actuators import IDEAL_ACTUATOR, IdealActuator, RotorActuator
from ..model.disturbances import Disturbance
from ..model.plant import Plant, PlantModel
from ..model.quaternion import quaternion_to_euler, wrap_angles
from ..model.sensors import PERFECT_SENSORS, Sensors
from ..sim.integrators import TABLEAUS
from ..sim.kernel import RECORD_WIDTH
from ..sim.simulate import (
    TRAJECTORY_LIMIT_BYTES,
    Adaptive,
    FixedStep,
    simulate,
    step_count,
    trajectory_bytes,
)
from .document import MAX_DOCUMENT_BYTES, read_document
from .laws import build_controller
from .references import build_disturbance, build_reference
from .tables import (
    ActuatorTable,
    Inertia,
    Positive,
    SensorsTable,
    Table,
    Vec3,
    Vec4,
    _build,
    _folders,
    describe_error,
)


class PlantTable(Table):
    inertia: Inertia
    gimbal_margin: Annotated[
        float, Field(gt=0, lt=math.pi / 2, allow_inf_nan=False, strict=True)
    ] = 0.01
    model: Literal["euler", "quaternion", "rigid-body"] = "euler"

    @field_validator("inertia")
    @classmethod
    def _positive_definite(cls, v):
        inertia_matrix(v, "inertia")
        return v


class InitialTable(Table):
    attitude: Vec3 | None = None
    quaternion: Vec4 | None = None
    rate: Vec3

    @model_validator(mode="after")
    def _one_attitude(self):
        if (self.attitude is None) == (self.quaternion is None):
            raise ScenarioError(
                "attitude",
                "give exactly one of attitude (ZYX Euler angles, rad) or quaternion ([w, x, y, z])",
            )
        if self.quaternion is not None and math.hypot(*self.quaternion) < 1e-12:
            raise ScenarioError("quaternion", "must be nonzero (it is normalised)")
        return self

    @property
    def state(self) -> np.ndarray:
        """(Θ, ω), shape (6,), or (q, ω), shape (7,), in rad, rad/s."""
        attitude = self.attitude if self.quaternion is None else self.quaternion
        return np.array([*attitude, *self.rate], dtype=float)


class SimulationTable(Table):
    method: Literal["rk4", "rk3", "midpoint", "euler", "adaptive"] = "rk4"
    dt: Positive = 1e-3
    control_dt: Positive | None = None
    rtol: Positive | None = None
    atol: Positive | None = None
    solver: Literal["RK45", "DOP853", "Radau", "BDF", "LSODA"] | None = None
    record_every: Annotated[int, Field(ge=1, strict=True)] | None = None

    @model_validator(mode="after")
    def _adaptive_only(self):
        if self.method == "adaptive" and self.record_every is not None:
            raise ScenarioError("record_every", 'is not used with method = "adaptive"')
        if self.method != "adaptive":
            for name in ("rtol", "atol", "solver"):
                if getattr(self, name) is not None:
                    raise ScenarioError(name, 'is only used with method = "adaptive"')
        elif self.control_dt is not None:
            raise ScenarioError("control_dt", 'is not used with method = "adaptive"')
        if self.control_dt is not None:
            ratio = self.control_dt / self.dt
            if ratio < 1 - 1e-9 or abs(ratio - round(ratio)) > 1e-9 * ratio:
                rule = f"must be a whole multiple of dt ({self.dt}), got {self.control_dt}"
                raise ScenarioError("control_dt", rule)
        return self

    @property
    def period(self) -> float:
        """The control period and output grid spacing, s."""
        return self.dt if self.control_dt is None else self.control_dt

    def build(self):
        if self.method == "adaptive":
            defaults = Adaptive()
            return Adaptive(
                dt=self.dt,
                rtol=self.rtol or defaults.rtol,
                atol=self.atol or defaults.atol,
                solver=self.solver or defaults.solver,
            )
        substeps = round(self.period / self.dt)
        return FixedStep(
            dt=self.period,
            tableau=TABLEAUS[self.method],
            substeps=substeps,
            record_every=self.record_every or 1,
        )


class MetricsTable(Table):
    tol: Positive = 0.01


RECORD_BYTES = RECORD_WIDTH * 8  # one recorded control instant

#: Durations beyond this (s, about 11.6 days) are refused when they leave too many periods.
MAX_DURATION = 1e6


class ScenarioFile(Table):
    title: str | None = None
    duration: Annotated[float, Field(ge=0, allow_inf_nan=False, strict=True)]
    plant: PlantTable
    initial: InitialTable
    reference: dict[str, Any]
    disturbance: dict[str, Any] | None = None
    controller: dict[str, Any]
    actuator: ActuatorTable = ActuatorTable()
    sensors: SensorsTable = SensorsTable()
    simulation: SimulationTable = SimulationTable()
    metrics: MetricsTable = MetricsTable()

    @model_validator(mode="after")
    def _consistent(self):
        try:
            steps = step_count(self.duration, self.simulation.period)
        except ValueError as exc:
            if self.duration > MAX_DURATION:  # the duration, not the step, is out of range
                raise ScenarioError(
                    "duration", f"must be at most {MAX_DURATION:g} s, got {self.duration:g}"
                ) from None
            key = "control_dt" if self.simulation.control_dt is not None else "dt"
            raise ScenarioError(f"simulation.{key}", str(exc).removeprefix("dt ")) from None
        adaptive = self.simulation.method == "adaptive"
        every = self.simulation.record_every or 1
        need = trajectory_bytes(1, steps, every)
        if need > TRAJECTORY_LIMIT_BYTES:  # what `run` would refuse, refused here already
            if adaptive:
                raise ScenarioError(
                    "simulation.dt",
                    f"the output grid would take "
                    f"{need / 1e9:.2f} GB (> {TRAJECTORY_LIMIT_BYTES / 1e9:.2f} "
                    "GB): raise dt",
                )
            least = -(-steps * RECORD_BYTES // TRAJECTORY_LIMIT_BYTES) + 1
            raise ScenarioError(
                "simulation.record_every",
                f"the recorded trajectory would take "
                f"{need / 1e9:.2f} GB (> {TRAJECTORY_LIMIT_BYTES / 1e9:.2f} "
                f"GB): set record_every ≥ {least}",
            )
        if adaptive and (self.actuator.model != "ideal" or self.sensors != SensorsTable()):
            raise ScenarioError(
                "simulation.method", '"adaptive" needs an ideal actuator and perfect sensors'
            )
        return self


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario as parameter objects, ready to simulate.

    The controller's :func:`~prescribed.from_plant` fields take this plant's and
    actuator's values.
    """

    duration: float
    plant: Plant
    initial: np.ndarray
    reference: object
    disturbance: Disturbance
    controller: object
    method: FixedStep | Adaptive
    tol: float = 0.01
    title: str | None = None
    actuator: IdealActuator | RotorActuator = IDEAL_ACTUATOR
    sensors: Sensors = PERFECT_SENSORS
    folder: Path | None = None

    def __post_init__(self):
        bound = bind(self.controller, self.plant, self.actuator)  # see prescribed.from_plant
        object.__setattr__(self, "controller", bound)

    @property
    def deadline(self):
        """The scenario's prescribed time ts (s) if its controller has one, else None."""
        return deadline_of(self.controller)

    @property
    def initial_error(self) -> np.ndarray:
        """Θ(0) − Θd(0), shape (3,), rad; wrapped into (−π, π] on the quaternion plant."""
        return initial_errors(self, self.initial)

    def simulate(self, initial=None, method=None, deadline=None):
        """Simulate this scenario; ``initial`` ((Θ, ω) of shape (6,) or (N, 6), or (q, ω) of
        shape (7,) or (N, 7)) overrides the file's state.

        ``deadline`` sets the time at which ``error_at_ts`` is read (default the
        controller's ts).
        """
        return simulate(
            plant=self.plant,
            controller=self.controller,
            reference=self.reference,
            initial=self.initial if initial is None else initial,
            duration=self.duration,
            disturbance=self.disturbance,
            method=self.method if method is None else method,
            tol=self.tol,
            actuator=self.actuator,
            sensors=self.sensors,
            deadline=deadline,
        )


def initial_errors(scenario: Scenario, initial) -> np.ndarray:
    """Θ(0) − Θd(0) of initial states ``initial`` under ``scenario``'s reference and plant.

    Parameters
    ----------
    scenario : Scenario
    initial : array_like, shape (..., 6) or (..., 7)
        (Θ, ω) in rad, rad/s, or (q, ω) with q = [w, x, y, z].

    Returns
    -------
    ndarray, shape (..., 3)
        rad; wrapped into (−π, π] on the quaternion plant.
    """
    initial = np.asarray(initial, dtype=float)
    attitude = initial[..., :3]
    if initial.shape[-1] == 7:
        attitude = quaternion_to_euler(initial[..., :4])
    error = attitude - scenario.reference(0.0)[0]
    return wrap_angles(error) if scenario.plant.model is PlantModel.QUATERNION else error


def parse_scenario(document: dict, folder=None) -> Scenario:
    """Validate a parsed TOML document and build the :class:`Scenario`.

    ``folder`` (the scenario file's folder, or a sequence of folders) is
    searched first for the module of a ``module:Class`` controller kind.

    Raises
    ------
    ScenarioError
        Naming the first offending field.

    A document whose ``[plant]`` has ``model = "rigid-body"`` is a flight scenario
    (:mod:`prescribed.scenario.flight`) and gives a
    :class:`~prescribed.scenario.flight.FlightScenario`.
    """
    from .flight import is_flight, parse_flight

    if is_flight(document):
        return parse_flight(document, folder)  # type: ignore[return-value]
    try:
        spec = ScenarioFile.model_validate(document)
    except ValidationError as exc:
        errors = exc.errors()
        # A misspelt key also makes its intended key "missing": report the typo first.
        errors.sort(key=lambda e: e["type"] != "extra_forbidden")
        field, message = describe_error(errors[0])
        raise ScenarioError(field, message) from None
    except ScenarioError:
        raise
    plant = Plant(spec.plant.inertia, spec.plant.gimbal_margin, spec.plant.model)
    actuator = _build("actuator", spec.actuator.build)
    return _compiled(
        Scenario(
            duration=spec.duration,
            plant=plant,
            initial=spec.initial.state,
            reference=build_reference(spec.reference, _folders(folder)),
            disturbance=build_disturbance(spec.disturbance, _folders(folder)),
            controller=build_controller(
                spec.controller, plant, spec.duration, search=_folders(folder), actuator=actuator
            ),
            method=spec.simulation.build(),
            tol=spec.metrics.tol,
            title=spec.title,
            actuator=actuator,
            sensors=spec.sensors.build(),
            folder=(_folders(folder) or [None])[0],
        )
    )


def _compiled(scenario: Scenario) -> Scenario:
    """Compile (or load) the scenario's law, reference and disturbance; name the one that fails.

    A law with memory is refused on the adaptive path, which has no memory to keep.
    """
    from ..blocks.compile import BlockCompileError
    from ..control.law import compiled_law, spec_of
    from ..model.reference_protocol import compiled_reference

    for section, compile_block in (
        ("controller", lambda: compiled_law(scenario.controller)),
        ("reference", lambda: compiled_reference(scenario.reference)),
        ("disturbance", lambda: compiled_reference(scenario.disturbance.signal, True)),
    ):
        try:
            compile_block()
        except (BlockCompileError, TypeError) as exc:
            raise ScenarioError(f"{section}.kind", str(exc)) from None
        except ValueError as exc:  # a field whose shape differs from its default's
            name, _, rule = str(exc).partition(" ")
            raise ScenarioError(f"{section}.{name}", rule) from None
    memory = spec_of(scenario.controller).memory_size
    if isinstance(scenario.method, Adaptive) and memory:
        raise ScenarioError(
            "simulation.method",
            f'"adaptive" needs a law without memory; '
            f"{type(scenario.controller).__name__} keeps {memory} floats",
        )
    return scenario


def load_scenario(path, max_bytes: int = MAX_DOCUMENT_BYTES) -> Scenario:
    """Read and validate a scenario file of at most ``max_bytes`` bytes (default 1 MiB)."""
    return parse_scenario(read_document(path, max_bytes), folder=Path(path).resolve().parent)
