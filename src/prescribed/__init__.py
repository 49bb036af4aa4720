"""prescribed: prescribed-time attitude control of quadrotor UAVs.

The seed paper's plant (eqs. 1-2), mixer (eq. 3) and practically
prescribed-time backstepping law (eqs. 17, 21), a fast compiled simulator, and
tools to reproduce and test the paper's Section IV claims.
"""

from .actuators import IdealActuator, RotorActuator
from .controllers import (
    CONTROLLERS,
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
from .disturbances import NO_DISTURBANCE, Disturbance, DisturbanceInput
from .integrators import RK4, TABLEAUS, Tableau
from .metrics import METRIC_NAMES, MetricSpec, compute_metrics
from .plant import PAPER_INERTIA, Plant
from .references import PAPER_REFERENCE
from .result import TRAJECTORY_COLUMNS, SimResult, Status
from .rotors import RotorParams
from .sensors import Sensors
from .signals import Constant, Sinusoid
from .simulate import Adaptive, FixedStep, simulate

__version__ = "0.1.0"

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
    "AfterTs",
    "Backstepping",
    "Constant",
    "Disturbance",
    "DisturbanceInput",
    "FiniteTime",
    "FixedStep",
    "FixedTime",
    "IdealActuator",
    "MetricSpec",
    "PTScaling",
    "PX4Cascade",
    "PaperPPT",
    "Plant",
    "PredefinedTime",
    "RotorActuator",
    "RotorParams",
    "Sensors",
    "SimResult",
    "Sinusoid",
    "SlidingMode",
    "Status",
    "Tableau",
    "ZeroTorque",
    "compute_metrics",
    "simulate",
]
