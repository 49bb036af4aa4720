"""Attitude control laws. Each law is a pure compiled function plus a frozen parameter object.

``CONTROLLERS`` maps the scenario names (``[controller] kind``) to classes.
"""

from .backstepping import Backstepping
from .finite_time import FiniteTime
from .fixed_time import FixedTime
from .open_loop import ZeroTorque
from .paper_ppt import AfterTs, PaperPPT
from .predefined_time import PredefinedTime
from .pt_scaling import PTScaling
from .px4_cascade import PX4Cascade
from .sliding_mode import SlidingMode

Controller = (
    PaperPPT | Backstepping | PX4Cascade | SlidingMode | FiniteTime | FixedTime | PTScaling
    | PredefinedTime | ZeroTorque
)  # fmt: skip

CONTROLLERS = {
    "paper-ppt": PaperPPT,
    "backstepping": Backstepping,
    "px4-cascade": PX4Cascade,
    "smc": SlidingMode,
    "finite-time": FiniteTime,
    "fixed-time": FixedTime,
    "pt-scaling": PTScaling,
    "predefined-time": PredefinedTime,
    "none": ZeroTorque,
}

__all__ = [
    "CONTROLLERS",
    "AfterTs",
    "Backstepping",
    "Controller",
    "FiniteTime",
    "FixedTime",
    "PTScaling",
    "PX4Cascade",
    "PaperPPT",
    "PredefinedTime",
    "SlidingMode",
    "ZeroTorque",
]
