"""Names of laws: the built-in kinds, installed plugins and ``module:Class`` references.

Scenario files name a law by ``kind``: a built-in name (``"paper-ppt"``), a
name registered by an installed package under the entry-point group
``prescribed.controllers`` (``name = "package.module:Class"``), or
``"module:Class"``, imported from the scenario file's folder, then the
working directory. Any of these with ``+eso`` or ``+ndo`` appended names the
same law with a disturbance observer attached (:mod:`.observer_attachment`).
"""

from __future__ import annotations

import functools
import importlib
import importlib.metadata
import os
import sys
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType
from typing import Any

from .._messages import one_line
from .backstepping import Backstepping
from .cascade_pid import CascadePID
from .disturbance_observers import ObserverKind
from .finite_time import FiniteTime
from .fixed_time import FixedTime
from .law import require_law
from .observer_attachment import inner_law, with_observer
from .open_loop import ZeroTorque
from .paper_ppt import PaperPPT
from .predefined_time import PredefinedTime
from .pt_observer import PTObserver
from .pt_scaling import PTScaling
from .px4 import PX4Attitude
from .se3_attitude import SE3Attitude
from .sliding_mode import SlidingMode

ENTRY_POINT_GROUP = "prescribed.controllers"

#: The built-in kinds.
BUILTIN = {
    "paper-ppt": PaperPPT,
    "backstepping": Backstepping,
    "px4": PX4Attitude,
    "cascade-pid": CascadePID,
    "smc": SlidingMode,
    "finite-time": FiniteTime,
    "fixed-time": FixedTime,
    "pt-scaling": PTScaling,
    "predefined-time": PredefinedTime,
    "pt-observer": PTObserver,
    "se3-attitude": SE3Attitude,
    "none": ZeroTorque,
}

#: Kinds that were renamed: the old name and the new one (the old name is refused, saying so).
RENAMED = {"px4-cascade": "cascade-pid"}

#: Suffixes of a kind that attach an observer, e.g. ``"backstepping+eso"``.
OBSERVER_SUFFIXES = {f"+{k.value}": k for k in ObserverKind}


class UnknownLawError(LookupError):
    """A ``kind`` that names no law; the message says what was tried."""


def plugins() -> dict[str, importlib.metadata.EntryPoint]:
    """Laws registered by installed packages (entry-point group ``prescribed.controllers``).

    Read once per import path (``sys.path``): scanning every installed package's metadata
    takes about 0.1 s, and a scenario names its law several times while it is checked.
    """
    return dict(_plugins_on(tuple(sys.path)))


@functools.lru_cache(maxsize=4)
def _plugins_on(path: tuple[str, ...]) -> dict[str, importlib.metadata.EntryPoint]:
    return {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}


def known_kinds() -> list[str]:
    """Built-in and plugin kinds, in that order."""
    return [*BUILTIN, *(k for k in plugins() if k not in BUILTIN)]


def _import_from(module_name: str, search: list[Path]) -> ModuleType:
    existing = sys.modules.get(module_name)
    if existing is not None:
        return existing
    for folder in search:
        if (folder / f"{module_name.split('.')[0]}.py").is_file() or (
            folder / module_name.split(".")[0] / "__init__.py"
        ).is_file():
            sys.path.insert(0, str(folder))
            try:
                return importlib.import_module(module_name)
            finally:
                sys.path.remove(str(folder))
    return importlib.import_module(module_name)


def _law_class(
    obj: object, kind: str, marker: str = "__prescribed_law__", decorator: str = "law"
) -> type:
    if not (isinstance(obj, type) and marker in obj.__dict__):
        raise UnknownLawError(f"{kind!r} is not a class registered with @prescribed.{decorator}")
    return obj


def block_class(
    kind: str,
    search: Iterable[str | os.PathLike[str]] = (),
    marker: str = "__prescribed_reference__",
    decorator: str = "reference",
) -> type:
    """The class a ``"module:Class"`` kind names, registered with ``@prescribed.<decorator>``."""
    module_name, sep, qualname = kind.partition(":") if isinstance(kind, str) else ("", "", "")
    if not sep or not module_name or not qualname:
        raise UnknownLawError(f"unknown kind {kind!r}")
    folders = [Path(p) for p in search] + [Path.cwd()]
    try:
        module = _import_from(module_name, folders)
    except ImportError as exc:
        where = ", ".join(str(f) for f in folders)
        raise UnknownLawError(
            f"cannot import module {module_name!r} (looked in {where}): {exc}"
        ) from None
    except (Exception, SystemExit) as exc:  # the user's module raised (or exited) importing
        raise UnknownLawError(
            one_line(f"importing {module_name!r} raised {type(exc).__name__}: {exc}")
        ) from None
    target: object = module
    for part in qualname.split("."):
        target = getattr(target, part, None)
        if target is None:
            raise UnknownLawError(f"module {module_name!r} has no {qualname!r}")
    return _law_class(target, kind, marker, decorator)


def law_class(kind: str, search: Iterable[str | os.PathLike[str]] = ()) -> type:
    """The law class a ``kind`` names.

    Parameters
    ----------
    kind : str
        A built-in name, a plugin name or ``"module:Class"``.
    search : sequence of path
        Folders searched for ``module`` before the usual import path.

    Raises
    ------
    UnknownLawError
        With a one-line message.
    """
    if not isinstance(kind, str) or not kind:
        raise UnknownLawError(f"must be a string naming a law, got {kind!r}")
    base, plus, suffix = kind.rpartition("+")
    if plus and f"+{suffix}" in OBSERVER_SUFFIXES:
        cls = law_class(base, search)
        try:
            return with_observer(cls, OBSERVER_SUFFIXES[f"+{suffix}"])
        except TypeError as exc:
            raise UnknownLawError(f"{kind!r}: {exc}") from None
    if kind in BUILTIN:
        return BUILTIN[kind]
    if kind in RENAMED:
        raise UnknownLawError(
            f"kind {kind!r} was renamed {RENAMED[kind]!r} (an Euler-angle "
            "cascade in PX4's style, not PX4's controller); PX4's attitude "
            "and rate controller is kind 'px4'"
        )
    found = plugins().get(kind)
    if found is not None:
        try:
            return _law_class(found.load(), kind)
        except UnknownLawError:
            raise
        except (Exception, SystemExit) as exc:
            raise UnknownLawError(
                one_line(
                    f"plugin {kind!r} ({found.value}) failed to load: {type(exc).__name__}: {exc}"
                )
            ) from None
    if ":" not in kind:
        raise UnknownLawError(
            f"unknown kind {kind!r}; use one of {', '.join(known_kinds())} or 'module:Class'"
        )
    return block_class(kind, search, "__prescribed_law__", "law")


def kind_of(obj: Any) -> str:
    """The ``kind`` that names a law instance's class (built-in, plugin or module:Class;
    ``<kind>+eso`` or ``+ndo``, after the instance's observer, for a law with one attached)."""
    cls = type(require_law(obj))
    inner = inner_law(cls)
    if inner is not None and cls not in BUILTIN.values():
        return f"{_kind_of_class(inner)}+{obj.observer.value}"
    return _kind_of_class(cls)


def _kind_of_class(cls: type) -> str:
    for name, known in BUILTIN.items():
        if cls is known:
            return name
    for name, ep in plugins().items():
        if ep.value == f"{cls.__module__}:{cls.__qualname__}":
            return name
    return f"{cls.__module__}:{cls.__qualname__}"


def controller(kind: str, **params: Any) -> Any:
    """A law instance from its ``kind`` and parameters, e.g. ``controller("paper-ppt", ts=6)``."""
    try:
        cls = law_class(kind)
    except UnknownLawError as exc:
        raise ValueError(str(exc)) from None
    return cls(**params)
