"""The code a block's compiled function is made of, as a hash: the compile cache's key.

Numba compiles a block's function together with every function it calls, and
freezes the global values it reads into the machine code. :func:`code_digest`
therefore hashes, transitively, the source of the function, of every function
and Numba dispatcher it reaches through its globals (module attributes
included: ``helpers.scale``) and its closure, the options of those dispatchers,
and the values of the constants they read. Functions of installed packages
(NumPy, Numba, the standard library) are named, not read: their versions key the
cache folder (:func:`prescribed._jit.source_digest`) and :func:`cache_version`.

Sibling files of a block's module are not read: an edit to a function the block
does not call compiles nothing. Not seen: code reached only through Numba's
extension API (``@overload`` of a user's function), which the hash names by the
overloaded function alone.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import inspect
import re
import sys
import types
from pathlib import Path

import numpy as np

_PACKAGE_ROOT = Path(__file__).resolve().parents[1]
_ADDRESS = re.compile(r" at 0x[0-9a-fA-F]+")


def cache_version() -> str:
    """The package, Numba and NumPy versions, which every cached entry point depends on."""
    import numba

    from ..provenance import package_version

    return f"prescribed {package_version()}, numba {numba.__version__}, numpy {np.__version__}"


@dataclasses.dataclass
class Closure:
    """What :func:`code_closure` found.

    Attributes
    ----------
    digest : str
        SHA-256 (20 hex digits) of the code and constants reached.
    cached : list
        Numba dispatchers of user code with an on-disk cache of their own
        (``cache=True``), in the order met.
    """

    digest: str
    cached: list


def code_digest(function) -> str:
    """Hash (20 hex digits) of ``function`` and of everything it reaches (see module doc)."""
    return code_closure(function).digest


def code_closure(function) -> Closure:
    """The :class:`Closure` of ``function`` (a Python function or a Numba dispatcher)."""
    walk = _Walk()
    walk.value(function, frozenset())
    return Closure(walk.digest.hexdigest()[:20], walk.cached)


def _third_party(module_name: str | None) -> bool:
    """Whether a module is Python's, or an installed package's (not this package's, not the
    user's: those are read)."""
    if not module_name or module_name == "__main__":
        return False
    if module_name == "builtins" or module_name in sys.builtin_module_names:
        return True
    module = sys.modules.get(module_name)
    path = getattr(module, "__file__", None)
    if module is None or not isinstance(path, str):
        return False  # made at run time: read it
    resolved = Path(path).resolve()
    if resolved.is_relative_to(_PACKAGE_ROOT):
        return False
    from ..provenance import user_file

    return user_file(module) is None


def _code_names(code: types.CodeType) -> set[str]:
    """Global and attribute names read by ``code`` and the code objects nested in it."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _code_names(const)
    return names


def _code_text(code: types.CodeType) -> bytes:
    """The bytecode and constants of ``code`` (for a function whose source cannot be read)."""
    parts = [code.co_code, repr(code.co_names).encode(), repr(code.co_varnames).encode()]
    for const in code.co_consts:
        parts.append(
            _code_text(const) if isinstance(const, types.CodeType) else repr(const).encode()
        )
    return b"\0".join(parts)


class _Walk:
    def __init__(self):
        self.digest = hashlib.sha256()
        self.seen: set[int] = set()
        self.cached: list = []

    def add(self, *parts) -> None:
        for part in parts:
            self.digest.update(part if isinstance(part, bytes) else str(part).encode())
            self.digest.update(b"\0")

    def value(self, value, names: frozenset) -> None:
        """Hash one value a function reads; ``names`` are the names read where it was met (the
        attributes to follow on a module)."""
        from numba.core.dispatcher import Dispatcher
        from numba.core.extending import _Intrinsic

        if isinstance(value, bool | int | float | complex | str | bytes | type(None)):
            self.add("constant", type(value).__name__, repr(value))
        elif isinstance(value, enum.Enum):
            self.add("enum", type(value).__qualname__, value.name, repr(value.value))
        elif isinstance(value, np.ndarray | np.generic):
            array = np.ascontiguousarray(value)
            self.add("array", array.dtype.str, array.shape, array.tobytes())
        elif isinstance(value, tuple | list):
            self.add("sequence", len(value))
            for item in value:
                self.value(item, names)
        elif id(value) in self.seen:
            self.add("again", getattr(value, "__qualname__", type(value).__qualname__))
        else:
            self.seen.add(id(value))
            if isinstance(value, Dispatcher):
                self.dispatcher(value)
            elif isinstance(value, _Intrinsic):
                self.add("intrinsic", value._name)
                self.function(value._definition_func)
            elif isinstance(value, staticmethod | classmethod):
                self.value(value.__func__, names)
            elif isinstance(value, types.FunctionType):
                self.function(value)
            elif isinstance(value, types.ModuleType):
                self.module(value, names)
            elif isinstance(value, type):
                self.cls(value)
            else:
                self.add(
                    "object",
                    type(value).__module__,
                    type(value).__qualname__,
                    _ADDRESS.sub("", repr(value)),
                )

    def dispatcher(self, dispatcher) -> None:
        from numba.core.caching import NullCache

        options = sorted((k, repr(v)) for k, v in dispatcher.targetoptions.items())
        self.add("dispatcher", repr(options))
        function = dispatcher.py_func
        module = function.__module__ or ""
        if (
            not isinstance(dispatcher._cache, NullCache)
            and not _third_party(module)
            and module.partition(".")[0] != "prescribed"
        ):
            self.cached.append(dispatcher)
        self.function(function)

    def function(self, function: types.FunctionType) -> None:
        module = getattr(function, "__module__", None)
        self.add("function", module, function.__qualname__)
        if _third_party(module):
            return
        try:
            self.add(inspect.getsource(function))
        except (OSError, TypeError):
            self.add(_code_text(function.__code__))
        self.add(repr(function.__defaults__), repr(function.__kwdefaults__))
        names = frozenset(_code_names(function.__code__))
        scope = function.__globals__
        for name in sorted(names):
            if name in scope:
                self.add("global", name)
                self.value(scope[name], names)
        for name, cell in zip(
            function.__code__.co_freevars, function.__closure__ or (), strict=True
        ):
            self.add("free", name)
            try:
                self.value(cell.cell_contents, names)
            except ValueError:  # an empty cell
                self.add("empty")

    def module(self, module: types.ModuleType, names: frozenset) -> None:
        self.add("module", module.__name__)
        if _third_party(module.__name__):
            return
        for name in sorted(names):
            if name in vars(module):
                self.add("attribute", name)
                self.value(vars(module)[name], names)

    def cls(self, cls: type) -> None:
        self.add("class", cls.__module__, cls.__qualname__)
        if _third_party(cls.__module__):
            return
        try:
            self.add(inspect.getsource(cls))
        except (OSError, TypeError):
            pass
        for name, member in sorted(vars(cls).items()):
            if isinstance(member, staticmethod | classmethod | types.FunctionType):
                self.add("member", name)
                self.value(member, frozenset())
