"""Attitude control laws, each a frozen dataclass registered with :func:`law`.

:mod:`.law` is the protocol every law follows (the package's and a user's),
:mod:`.registry` maps scenario names (``[controller] kind``) to classes.
"""

from .backstepping import Backstepping
from .cascade_pid import CascadePID
from .disturbance_observers import ObserverKind
from .finite_time import FiniteTime
from .fixed_time import FixedTime
from .law import LawError, deadline_of, is_law, law, require_law
from .observer_attachment import with_observer
from .open_loop import ZeroTorque
from .paper_ppt import AfterTs, PaperPPT
from .predefined_time import PredefinedTime
from .pt_observer import PTObserver
from .pt_scaling import AfterDeadline, PTScaling
from .px4 import PX4Attitude, PX4Version
from .registry import BUILTIN, controller, kind_of, law_class
from .sliding_mode import Boundary, SlidingMode

#: The built-in kinds (``[controller] kind``) and their classes.
CONTROLLERS = BUILTIN

__all__ = [
    "BUILTIN",
    "CONTROLLERS",
    "AfterDeadline",
    "AfterTs",
    "Backstepping",
    "Boundary",
    "CascadePID",
    "FiniteTime",
    "FixedTime",
    "LawError",
    "ObserverKind",
    "PTObserver",
    "PTScaling",
    "PX4Attitude",
    "PX4Version",
    "PaperPPT",
    "PredefinedTime",
    "SlidingMode",
    "ZeroTorque",
    "controller",
    "deadline_of",
    "is_law",
    "kind_of",
    "law",
    "law_class",
    "require_law",
    "with_observer",
]
