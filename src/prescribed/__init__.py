"""prescribed: prescribed-time attitude control of quadrotor UAVs.

The seed paper's plant (eqs. 1-2), mixer (eq. 3) and practically
prescribed-time backstepping law (eqs. 17, 21), a fast compiled simulator, and
tools to reproduce and test the paper's Section IV claims.
"""

from ._from_plant import from_plant
from .control import (
    CONTROLLERS,
    AfterDeadline,
    AfterTs,
    Backstepping,
    Boundary,
    CascadePID,
    FiniteTime,
    FixedTime,
    LawError,
    ObserverKind,
    PaperPPT,
    PredefinedTime,
    PTObserver,
    PTScaling,
    PX4Attitude,
    PX4Version,
    SlidingMode,
    ZeroTorque,
    controller,
    deadline_of,
    kind_of,
    law,
    with_observer,
)
from .model.actuators import IdealActuator, RotorActuator
from .model.disturbances import NO_DISTURBANCE, BandLimitedNoise, Disturbance, DisturbanceInput
from .model.plant import PAPER_INERTIA, Plant, PlantModel
from .model.reference_protocol import reference
from .model.references import PAPER_REFERENCE
from .model.rotors import RotorParams
from .model.sensors import Sensors
from .model.signals import Constant, Sinusoid
from .model.waypoints import SmoothSteps, Waypoints
from .provenance import package_version
from .sim.backends import lanes as _lanes  # noqa: F401  (registers backend "lanes")
from .sim.integrators import RK4, TABLEAUS, Tableau
from .sim.metrics import METRIC_NAMES, MetricSpec, compute_metrics
from .sim.result import TRAJECTORY_COLUMNS, SimResult, Status
from .sim.simulate import Adaptive, FixedStep, simulate

__version__ = package_version()  # the version lives in pyproject.toml only

__all__ = [
    "CONTROLLERS",
    "METRIC_NAMES",
    "NO_DISTURBANCE",
    "PAPER_INERTIA",
    "PAPER_REFERENCE",
    "RK4",
    "TABLEAUS",
    "TRAJECTORY_COLUMNS",
    "Adaptive",
    "AfterDeadline",
    "AfterTs",
    "Backstepping",
    "BandLimitedNoise",
    "Boundary",
    "CascadePID",
    "Constant",
    "Disturbance",
    "DisturbanceInput",
    "FiniteTime",
    "FixedStep",
    "FixedTime",
    "IdealActuator",
    "LawError",
    "MetricSpec",
    "ObserverKind",
    "PTObserver",
    "PTScaling",
    "PX4Attitude",
    "PX4Version",
    "PaperPPT",
    "Plant",
    "PlantModel",
    "PredefinedTime",
    "RotorActuator",
    "RotorParams",
    "Sensors",
    "SimResult",
    "Sinusoid",
    "SlidingMode",
    "SmoothSteps",
    "Status",
    "Tableau",
    "Waypoints",
    "ZeroTorque",
    "compute_metrics",
    "controller",
    "deadline_of",
    "from_plant",
    "kind_of",
    "law",
    "reference",
    "simulate",
    "with_observer",
]
