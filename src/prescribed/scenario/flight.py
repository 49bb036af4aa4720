"""Flight scenarios: ``[plant] model = "rigid-body"``, a vehicle flying a trajectory.

Tables (unknown keys are errors; each error names its field):

- ``[plant]``: ``model = "rigid-body"``; ``drag`` (false: parasitic drag off);
  ``ground`` (z of a ground plane, m; the run ends ``crashed`` below it; none by
  default); ``flyaway`` (position error, m, beyond which the run ends ``flyaway``;
  default 100).
- ``[vehicle]``: ``preset`` (``"crazyflie"``, ``"hummingbird"``, ``"paper"``) and any
  field of :class:`~prescribed.model.vehicle.Vehicle` overriding it, plus
  ``yaw_priority`` (``"low"``: the allocation gives up yaw first; ``"normal"``:
  every rotor clipped alike, as RotorPy).
- ``[initial]``: ``position`` (m), ``velocity`` (m/s), ``attitude`` (ZYX Euler, rad)
  or ``quaternion`` ([w, x, y, z]), ``rate`` (rad/s), ``rotor_speeds`` (rad/s;
  default the hover speeds); all but ``position`` default to rest, level.
- ``[trajectory]``: ``kind`` (``"hover"``, ``"circle"``, … or ``"module:Class"``) and
  its fields (:mod:`prescribed.model.trajectories`).
- ``[position]``: ``kind = "se3"`` and its fields
  (:class:`~prescribed.control.position.SE3Position`; ``mass`` defaults to the
  vehicle's) or ``kind = "px4-position"`` and its fields
  (:class:`~prescribed.control.px4_position.PX4Position`; ``max_thrust``
  defaults to the vehicle's Σ k_η η_max² and ``MPC_THR_HOVER`` to its m·g over
  that), and ``rate`` (Hz; default the attitude rate; the attitude rate must be
  a whole multiple of it).
- ``[controller]``: the attitude law, as in every scenario; its
  :func:`~prescribed.from_plant` fields read the vehicle.
- ``[wind]`` (optional): ``kind`` and its fields. The wind acts only through the
  parasitic drag, so a wind needs ``[plant] drag = true`` and a ``[vehicle] drag`` > 0
  on some axis; without them it is refused (it would change nothing).
- ``[sensors]``: as in every scenario (they measure (Θ, ω) for the law), and ``run``
  (default 0): the noise is the stream of (``seed``, ``run``), run ``run`` of a batch
  seeded ``seed`` (:func:`~prescribed.model.sensors.run_seeds`); a flight sweep sets
  it to the run index.
- ``[simulation]``: ``method`` (``"rk4"``, ``"rk3"``, ``"midpoint"``, ``"euler"``),
  ``dt`` (integration step, s), ``control_dt`` (attitude period, a whole multiple
  of ``dt``), ``record_every``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import Field, ValidationError, model_validator

from ..control.position import SE3Position
from ..control.px4_position import PX4Position
from ..control.registry import UnknownLawError, block_class
from ..errors import ScenarioError
from ..model import min_snap, wind
from ..model import trajectories as trajectory_module
from ..model.actuators import RotorActuator
from ..model.plant import Plant
from ..model.quaternion import euler_to_quaternion, normalised
from ..model.rotors import RotorParams
from ..model.sensors import Sensors
from ..model.vehicle import PRESETS, Vehicle
from ..sim.flight import FlightResult, simulate_flight
from ..sim.integrators import TABLEAUS
from .laws import build_block, build_controller
from .tables import (
    Finite,
    NonNegative,
    Positive,
    SensorsTable,
    Table,
    Vec3,
    Vec4,
    _build,
    _folders,
    describe_error,
)

#: Trajectory kinds by name.
TRAJECTORY_KINDS = {
    "hover": trajectory_module.Hover,
    "circle": trajectory_module.Circle,
    "lissajous": trajectory_module.Lissajous,
    "minimum-snap": min_snap.MinimumSnap,
    "csv": min_snap.CsvTrajectory,
}
#: Wind kinds by name.
WIND_KINDS = {
    "constant": wind.ConstantWind,
    "sinusoid": wind.SinusoidWind,
    "gust": wind.Gust,
    "dryden": wind.Dryden,
}
#: Position-controller kinds by name.
POSITION_KINDS = {"se3": SE3Position, "px4-position": PX4Position}


class FlightPlantTable(Table):
    model: Literal["rigid-body"]
    drag: bool = False
    ground: Finite | None = None
    flyaway: Positive = 100.0


class VehicleTable(Table):
    preset: Literal["crazyflie", "hummingbird", "paper"] = "crazyflie"
    mass: Positive | None = None
    inertia: Vec3 | tuple[Vec3, Vec3, Vec3] | None = None
    frame: Literal["x", "+"] | None = None
    arm_length: Positive | None = None
    rotors: Annotated[int, Field(ge=4, le=64, strict=True)] | None = None
    rotor_positions: Annotated[list[Vec3], Field(min_length=4, max_length=64)] | None = None
    rotor_directions: Annotated[list[Finite], Field(min_length=4, max_length=64)] | None = None
    thrust_coefficient: Positive | None = None
    moment_coefficient: Positive | None = None
    motor_time_constant: NonNegative | None = None
    speed_min: NonNegative | None = None
    speed_max: Positive | None = None
    drag: Vec3 | None = None
    yaw_priority: Literal["low", "normal"] = "low"

    def build(self) -> Vehicle:
        return Vehicle.preset(
            self.preset,
            **self.given("preset", "yaw_priority"),
            **({"inertia": self.inertia} if self.inertia else {}),
        )


class FlightInitialTable(Table):
    position: Vec3
    velocity: Vec3 = (0.0, 0.0, 0.0)
    attitude: Vec3 | None = None
    quaternion: Vec4 | None = None
    rate: Vec3 = (0.0, 0.0, 0.0)
    rotor_speeds: Annotated[list[NonNegative], Field(min_length=4, max_length=64)] | None = None

    @model_validator(mode="after")
    def _one_attitude(self):
        if self.attitude is not None and self.quaternion is not None:
            raise ScenarioError(
                "attitude",
                "give at most one of attitude (ZYX Euler angles, rad) or quaternion ([w, x, y, z])",
            )
        if self.quaternion is not None and math.hypot(*self.quaternion) < 1e-12:
            raise ScenarioError("quaternion", "must be nonzero (it is normalised)")
        return self

    def state(self, vehicle: Vehicle) -> np.ndarray:
        """(p, v, q, ω, η), 13 + n entries."""
        if self.quaternion is not None:
            q = normalised(self.quaternion)
        else:
            q = euler_to_quaternion(self.attitude or (0.0, 0.0, 0.0))
        speeds = vehicle.hover_speeds()
        if self.rotor_speeds is not None:
            if len(self.rotor_speeds) != vehicle.rotors:
                raise ScenarioError(
                    "initial.rotor_speeds",
                    f"must have {vehicle.rotors} entries "
                    f"(one per rotor), got {len(self.rotor_speeds)}",
                )
            speeds = np.array(self.rotor_speeds, dtype=float)
        return np.concatenate([self.position, self.velocity, q, self.rate, speeds])


class FlightSimulationTable(Table):
    method: Literal["rk4", "rk3", "midpoint", "euler"] = "rk4"
    dt: Positive = 1e-3
    control_dt: Positive | None = None
    record_every: Annotated[int, Field(ge=1, strict=True)] = 1

    @property
    def period(self) -> float:
        """The attitude period, s."""
        return self.dt if self.control_dt is None else self.control_dt


class FlightSensorsTable(SensorsTable):
    run: Annotated[int, Field(ge=0, lt=2**32, strict=True)] = 0


class FlightScenarioFile(Table):
    title: str | None = None
    duration: Annotated[float, Field(gt=0, le=1e5, allow_inf_nan=False, strict=True)]
    plant: FlightPlantTable
    vehicle: VehicleTable = VehicleTable()
    initial: FlightInitialTable
    trajectory: dict[str, Any]
    position: dict[str, Any]
    controller: dict[str, Any]
    wind: dict[str, Any] | None = None
    sensors: FlightSensorsTable = FlightSensorsTable()
    simulation: FlightSimulationTable = FlightSimulationTable()


def _whole(ratio: float) -> int | None:
    """``ratio`` as a whole number ≥ 1, or None."""
    near = round(ratio)
    return near if near >= 1 and abs(ratio - near) <= 1e-9 * max(ratio, 1.0) else None


@dataclass(frozen=True, eq=False)
class FlightScenario:
    """A validated flight scenario, ready to fly (:meth:`simulate`)."""

    duration: float
    vehicle: Vehicle
    initial: np.ndarray
    trajectory: object
    position: object
    controller: object
    wind: object | None
    method: str
    dt: float
    substeps: int
    position_every: int
    record_every: int
    drag: bool
    yaw_low: bool
    ground: float | None
    flyaway: float
    sensors: Sensors
    title: str | None = None
    folder: Path | None = None
    noise_run: int = 0

    @property
    def blocks(self) -> list:
        """The blocks the flight runs: law, position controller, trajectory (and wind)."""
        return [
            b for b in (self.controller, self.position, self.trajectory, self.wind) if b is not None
        ]

    @property
    def period(self) -> float:
        """The attitude period, s."""
        return self.dt * self.substeps

    def simulate(self) -> FlightResult:
        """Fly the scenario."""
        return simulate_flight(
            self.vehicle,
            self.controller,
            self.position,
            self.trajectory,
            self.initial,
            self.duration,
            wind=self.wind,
            tableau=TABLEAUS[self.method],
            dt=self.period,
            substeps=self.substeps,
            position_every=self.position_every,
            record_every=self.record_every,
            drag=self.drag,
            yaw_low=self.yaw_low,
            ground=self.ground,
            flyaway=self.flyaway,
            sensors=self.sensors,
            noise_run=self.noise_run,
        )


def is_flight(document: dict) -> bool:
    """Whether a parsed document is a flight scenario (``[plant] model = "rigid-body"``)."""
    plant = document.get("plant") if isinstance(document, dict) else None
    return isinstance(plant, dict) and plant.get("model") == "rigid-body"


def vehicle_plant(vehicle: Vehicle) -> tuple[Plant, RotorActuator]:
    """The attitude plant and rotor actuator a law's :func:`~prescribed.from_plant` fields
    read for ``vehicle``: its inertia, mass, mean arm, coefficients, limits and lag."""
    arm = float(np.mean(np.hypot(vehicle.rotor_positions[:, 0], vehicle.rotor_positions[:, 1])))
    rotors = RotorParams(
        arm_length=arm,
        lift_coefficient=vehicle.thrust_coefficient,
        drag_coefficient=vehicle.moment_coefficient,
        speed_min=vehicle.speed_min,
        speed_max=vehicle.speed_max,
        mass=vehicle.mass,
    )
    return (
        Plant(vehicle.inertia, model="quaternion"),
        RotorActuator(rotors=rotors, time_constant=vehicle.motor_time_constant),
    )


def _kind_class(table, section: str, kinds: dict, search, marker: str, decorator: str):
    if not isinstance(table, dict):
        raise ScenarioError(section, "must be a table")
    kind = table.get("kind")
    if kind is None:
        raise ScenarioError(f"{section}.kind", "required key is missing")
    if isinstance(kind, str) and kind in kinds:
        return kinds[kind]
    if not isinstance(kind, str) or ":" not in kind:
        raise ScenarioError(
            f"{section}.kind",
            f"unknown kind {kind!r}; use one of {', '.join(kinds)} or 'module:Class'",
        )
    try:
        return block_class(kind, search, marker, decorator)
    except UnknownLawError as exc:
        raise ScenarioError(f"{section}.kind", str(exc)) from None


def _wind(table, search):
    if table is None:
        return None
    cls = _kind_class(table, "wind", WIND_KINDS, search, "__prescribed_wind__", "wind")
    return build_block(cls, table, "wind", {})


def _trajectory(table, search):
    cls = _kind_class(
        table, "trajectory", TRAJECTORY_KINDS, search, "__prescribed_trajectory__", "trajectory"
    )
    defaults = {}
    if cls is min_snap.CsvTrajectory:  # a file name, relative to the scenario's folder
        table = dict(table)
        name = table.pop("path", None)
        if not isinstance(name, str) or not name:
            raise ScenarioError("trajectory.path", "must name a CSV file (t,x,y,z[,yaw])")
        path = Path(name)
        defaults["path"] = path if path.is_absolute() or not search else search[0] / path
    return build_block(cls, table, "trajectory", defaults)


def parse_flight(document: dict, folder=None) -> FlightScenario:
    """Validate a flight document and build the :class:`FlightScenario`.

    Raises
    ------
    ScenarioError
        Naming the first offending field.
    """
    search = _folders(folder)
    try:
        spec = FlightScenarioFile.model_validate(document)
    except ValidationError as exc:
        errors = exc.errors()
        errors.sort(key=lambda e: e["type"] != "extra_forbidden")
        field, message = describe_error(errors[0])
        raise ScenarioError(field, message) from None
    vehicle = _build("vehicle", spec.vehicle.build)
    initial = spec.initial.state(vehicle)
    sim = spec.simulation
    substeps = _whole(sim.period / sim.dt)
    if substeps is None:
        raise ScenarioError(
            "simulation.control_dt",
            f"must be a whole multiple of dt ({sim.dt}), got {sim.control_dt}",
        )
    steps = _whole(spec.duration / sim.period)
    if steps is None:
        raise ScenarioError(
            "duration",
            f"must be a whole number of attitude periods ({sim.period:g} s), got {spec.duration:g}",
        )
    if steps > 20_000_000:
        raise ScenarioError(
            "duration",
            f"needs {steps} periods (at most 20000000): raise simulation.dt or shorten the flight",
        )
    table = dict(spec.position) if isinstance(spec.position, dict) else spec.position
    position_every = 1
    if isinstance(table, dict) and "rate" in table:
        rate = table.pop("rate")
        if (
            isinstance(rate, bool)
            or not isinstance(rate, int | float)
            or not (math.isfinite(rate) and rate > 0)
        ):
            raise ScenarioError("position.rate", f"must be a number of Hz > 0, got {rate!r}")
        attitude_rate = 1.0 / sim.period
        if rate > attitude_rate * (1 + 1e-9):
            raise ScenarioError(
                "position.rate",
                f"must be at most the attitude rate ({attitude_rate:g} Hz), got {rate:g}",
            )
        every = _whole(attitude_rate / rate)
        if every is None:
            raise ScenarioError(
                "position.rate",
                f"must divide the attitude rate "
                f"({attitude_rate:g} Hz) a whole number of times, got "
                f"{rate:g}",
            )
        position_every = every
    cls = _kind_class(
        table, "position", POSITION_KINDS, search, "__prescribed_position__", "position"
    )
    position = build_block(
        cls,
        table,
        "position",
        {
            "mass": vehicle.mass,
            "max_thrust": vehicle.max_thrust,
            "MPC_THR_HOVER": vehicle.weight / vehicle.max_thrust,
        },
    )
    trajectory = _trajectory(spec.trajectory, search)
    plant, actuator = vehicle_plant(vehicle)
    controller = build_controller(
        spec.controller, plant, spec.duration, search=search, actuator=actuator
    )
    from .._from_plant import bind

    controller = bind(controller, plant, actuator)
    wind = _wind(spec.wind, search)
    if wind is not None and not (spec.plant.drag and np.any(np.asarray(vehicle.drag) > 0)):
        raise ScenarioError(
            "wind",
            "moves the vehicle only through its parasitic drag, which "
            "is off: set [plant] drag = true and a [vehicle] drag > 0 on some "
            f"axis (the {spec.vehicle.preset} preset's is "
            f"{tuple(float(c) for c in vehicle.drag)} N/(m/s)²)",
        )
    scenario = FlightScenario(
        duration=spec.duration,
        vehicle=vehicle,
        initial=initial,
        trajectory=trajectory,
        position=position,
        controller=controller,
        wind=wind,
        method=sim.method,
        dt=sim.dt,
        substeps=substeps,
        position_every=position_every,
        record_every=sim.record_every,
        drag=spec.plant.drag,
        yaw_low=spec.vehicle.yaw_priority == "low",
        ground=spec.plant.ground,
        flyaway=spec.plant.flyaway,
        sensors=spec.sensors.build(),
        title=spec.title,
        folder=(search or [None])[0],
        noise_run=spec.sensors.run,
    )
    _compile_blocks(scenario)
    return scenario


def _compile_blocks(scenario: FlightScenario) -> None:
    """Compile (or load) the flight's blocks; name the section whose block fails."""
    from ..blocks.compile import BlockCompileError
    from ..control.law import compiled_law
    from ..control.position import compiled_position
    from ..model.trajectories import compiled_trajectory
    from ..model.wind import compiled_wind

    for section, compile_block in (
        ("controller", lambda: compiled_law(scenario.controller)),
        ("position", lambda: compiled_position(scenario.position)),
        ("trajectory", lambda: compiled_trajectory(scenario.trajectory)),
        ("wind", lambda: scenario.wind is not None and compiled_wind(scenario.wind)),
    ):
        try:
            compile_block()
        except (BlockCompileError, TypeError) as exc:
            raise ScenarioError(f"{section}.kind", str(exc)) from None
        except ValueError as exc:
            name, _, rule = str(exc).partition(" ")
            raise ScenarioError(f"{section}.{name}", rule) from None


__all__ = ["PRESETS", "FlightScenario", "is_flight", "parse_flight", "vehicle_plant"]
