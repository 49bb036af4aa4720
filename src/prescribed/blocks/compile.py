"""Compiled entry points of blocks, made on first use and cached on disk.

A block is a frozen dataclass with a staticmethod in Numba's nopython subset,
registered on a kind's :class:`~prescribed.blocks.spec.Protocol` (a law, a
reference). The simulator's loop is compiled once and calls every block
through a C function pointer, so a new or edited block compiles only itself
(about a second), never the loop.

The entry point (:mod:`prescribed.blocks.entry`) is compiled with
``cache=True`` in a generated module of the cache folder, named by a hash of
the code it is made of: the block's function and every function it reaches,
transitively, with the constants they read (:mod:`prescribed.blocks.digest`),
the entry's source (which holds the parameter layout) and the package, Numba
and NumPy versions. An unchanged block loads in milliseconds, on every path; an
edited one, or one whose helper was edited in any module, compiles afresh; an
edit to a file it does not call compiles nothing. See
:mod:`prescribed.blocks.cache` for the folder and its caps.
"""

from __future__ import annotations

import inspect
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numba

from .._messages import numba_reason
from . import cache
from .digest import cache_version, code_closure
from .entry import entry_source, python_entry

if TYPE_CHECKING:
    from .layout import Layout

_LOCK = threading.Lock()
_MODULES: dict[str, object] = {}


class BlockCompileError(TypeError):
    """A block's compiled function is outside what Numba can compile."""


class BlockError(RuntimeError):
    """A block written in Python raised an exception while it ran."""


def where(function) -> str:
    """``file:line`` of a Python function, for error messages."""
    try:
        return f"{inspect.getsourcefile(function)}:{inspect.getsourcelines(function)[1]}"
    except (OSError, TypeError):
        return getattr(function, "__qualname__", repr(function))


def compile_entry(cls: type, source: str, function, boundscheck: bool, method: str):
    """Compile (or load from the disk cache) the entry point of ``source``; returns the cfunc.

    Parameters
    ----------
    cls : type
        The block's class, handed to the generated module as ``_block``.
    source : str
        The entry module's source (:func:`prescribed.blocks.entry.entry_source`) with
        ``cache=True``.
    function : callable
        The block's Python function: its closure keys the cache and a compile error
        names it.
    boundscheck : bool
        Whether the block's function is compiled with bounds checks.
    method : str
        The staticmethod's name.
    """
    import hashlib

    try:
        closure = code_closure(function)
        text = f"{source}\0{closure.digest}\0{cache_version()}"
        name = cache.entry_name(hashlib.sha256(text.encode()).hexdigest()[:24])
        with _LOCK:
            cache.isolate_cached_helpers(closure)
            if name not in _MODULES:
                try:
                    _MODULES[name] = cache.load_entry(name, source, cls)
                except OSError:  # no writable cache folder
                    return _compile_in_memory(cls, source)
            return _MODULES[name].entry
    except (numba.core.errors.NumbaError, KeyError) as exc:  # KeyError: a record's field
        detail = numba_reason(exc)
        raise BlockCompileError(
            f"{cls.__qualname__}.{function.__name__} ({where(function)}) cannot be compiled "
            f"by Numba: {detail.strip()}. Write it in Numba's nopython subset, or register "
            "the class with compiled=False to run it as plain Python (slowly)."
        ) from exc


def _compile_in_memory(cls, source):
    namespace = {"_block": cls}
    exec(
        compile(
            source.replace("cache=True", "cache=False"), f"<entry of {cls.__qualname__}>", "exec"
        ),
        namespace,
    )
    return namespace["entry"]


@dataclass(eq=False)
class CompiledBlock:
    """A block class compiled for one parameter layout.

    Attributes
    ----------
    cls : type
    method : str
        The protocol's function (``"torque"``, ``"evaluate"``).
    address : int
        The C entry point (compiled or loaded when first read, see :func:`compiled_block`).
    layout : Layout
        Its parameter record layout.
    python : bool
        True when the entry point calls back into Python (``compiled=False``);
        such blocks run on one thread.
    memory_size : int
        Floats of internal state (laws).
    loader : callable or None
        Makes the entry point (an object with ``.address``) when :attr:`address` is
        first read; None once it is made.
    check : callable or None
        ``check(block)``, run once the entry point exists; raises if it misbehaves.
    entry_address : int
        The entry point once made (0 before).
    """

    cls: type
    method: str
    layout: Layout
    python: bool
    memory_size: int = 0
    keep: object = None
    errors: list = field(default_factory=list)
    error_type: type = BlockError
    loader: Callable[[], object] | None = field(default=None, repr=False)
    check: Callable[[CompiledBlock], None] | None = field(default=None, repr=False)
    entry_address: int = 0
    _loading: bool = field(default=False, repr=False)

    @property
    def address(self) -> int:
        """The C entry point, compiled (or loaded from the cache) on first use."""
        if self.loader is not None:
            self._load()
        return self.entry_address

    @property
    def loaded(self) -> bool:
        """Whether the entry point exists yet (a built-in block's is made on first use)."""
        return self.loader is None

    def _load(self) -> None:
        """Make the entry point and run the check; until both succeed, ``loader`` stays
        set, so another thread waits on the lock and never reads an unchecked address."""
        with _LOAD_LOCK:
            if self.loader is None or self._loading:  # loaded, or read by its own check
                return
            self._loading = True
            try:
                entry = self.loader()
                self.keep, self.entry_address = entry, entry.address
                if self.check is not None:
                    self.check(self)
            except BaseException:
                self.keep, self.entry_address = None, 0
                raise
            else:
                self.loader = None
            finally:
                self._loading = False

    def raise_errors(self):
        """Re-raise the first exception a Python block raised during the last run."""
        if self.errors:
            exc = self.errors[0]
            self.errors.clear()
            raise self.error_type(
                f"{self.cls.__qualname__}.{self.method} raised {type(exc).__name__}: {exc}"
            ) from exc


_BLOCKS: dict[tuple, CompiledBlock] = {}
_BLOCKS_LOCK = threading.Lock()
_LOAD_LOCK = threading.RLock()


def _built_in(cls) -> bool:
    """Whether block ``cls`` and every block it is made from belong to this package.

    Those compile on first use: a run on the lanes never calls Numba's entry points,
    and loading them (about 0.6 s) would be the most of a sweep's start-up. A user's
    block, or a built-in one made from it (``with_observer(UserLaw)``), compiles at
    once, so that a failure is reported where the scenario naming it is parsed.
    """
    return cls.__module__.startswith("prescribed.") and all(
        _built_in(other) for other in cls.__dict__.get("__prescribed_depends__", ())
    )


def compiled_block(
    obj, protocol, *, method: str | None = None, check=None, error_type=BlockError
) -> CompiledBlock:
    """The compiled entry point of block ``obj`` (compiled on first use, then reused).

    Parameters
    ----------
    obj : a block instance (frozen dataclass)
        Of a class registered on ``protocol``.
    protocol : prescribed.blocks.spec.Protocol
        Its kind: the entry's arguments, status and bounds checks.
    method : str, optional
        The staticmethod the entry point calls (default: the protocol's).
    check : callable, optional
        ``check(block)`` runs once the entry point exists and raises if it misbehaves.
    error_type : type
        The exception :meth:`CompiledBlock.raise_errors` raises for a Python block.

    A user's block compiles here, so that a failure is reported where its scenario is
    parsed; a block of this package compiles when its :attr:`CompiledBlock.address` is
    first read.
    """
    from .layout import layout_of

    cls = type(obj)
    method = method or protocol.method
    layout = layout_of(obj)
    key = (cls, protocol.name, method, layout.key)
    with _BLOCKS_LOCK:
        found = _BLOCKS.get(key)
    if found is not None:
        return found
    spec = protocol.spec_of(cls)
    function = inspect.getattr_static(cls, method).__func__
    memory_size = spec.memory_size
    if spec.compiled and not numba.config.DISABLE_JIT:
        boundscheck = protocol.boundscheck and not cls.__module__.startswith("prescribed.")
        source = entry_source(
            protocol.arguments,
            protocol.status,
            method,
            layout.fields,
            memory_size,
            boundscheck,
            cache=True,
        )
        made = CompiledBlock(
            cls,
            method,
            layout,
            False,
            memory_size,
            error_type=error_type,
            check=check,
            loader=lambda: compile_entry(cls, source, function, boundscheck, method),
        )
        if not _built_in(cls):
            made.address  # noqa: B018 -- a user's block compiles now: its error names its field
    else:
        made = CompiledBlock(cls, method, layout, True, memory_size, error_type=error_type)
        made.keep, made.entry_address = python_entry(
            made, function, protocol.arguments, protocol.outputs, protocol.status
        )
    with _BLOCKS_LOCK:
        return _BLOCKS.setdefault(key, made)


__all__ = ["BlockCompileError", "BlockError", "CompiledBlock", "compiled_block", "where"]
