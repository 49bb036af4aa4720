"""Compiled entry points for blocks written on a protocol (laws, signals), cached on disk.

A block is a frozen dataclass with a staticmethod in Numba's nopython subset.
The simulator's loop is compiled once and calls every block through a C
function pointer, so a new or edited block compiles only itself (about a
second), never the loop.

The entry point is a small ``numba.cfunc`` wrapper that turns raw pointers
into arrays and the parameter record. For a block whose class can be imported
by name, the wrapper is written to a generated module in the cache folder whose
name hashes the package's sources and every user file the block reaches (its
module and the user modules it imports, transitively, helpers in subfolders
included: :func:`prescribed.provenance.closure_digest`), and compiled with
``cache=True``: an unchanged block loads in milliseconds, an edited one or one
whose helper was edited compiles afresh, on every path. Blocks that cannot be imported by
name (defined in ``__main__`` or inside a function) compile without a cache.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import os
import sys
import threading
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numba

from ._jit import JIT_OPTIONS, cache_folder
from ._messages import numba_reason

if TYPE_CHECKING:
    from .control.layout import Layout

_LOCK = threading.Lock()
_MODULES: dict[str, object] = {}


class BlockCompileError(TypeError):
    """A block's compiled function is outside what Numba can compile."""


def _source_digest(cls) -> str | None:
    """Hash of this package's sources and of every user file block ``cls`` reaches (its
    module and the user modules imported from it, transitively: the closure of
    :func:`prescribed.provenance.closure_digest`), or None if it has no importable file."""
    module = sys.modules.get(cls.__module__)
    if module is None or cls.__module__ == "__main__" or "<locals>" in cls.__qualname__:
        return None
    path = getattr(module, "__file__", None)
    if not path or not Path(path).is_file():
        return None
    target = module
    for part in cls.__qualname__.split("."):  # the generated module imports it by this name
        target = getattr(target, part, None)
    if target is not cls:
        return None
    from .provenance import closure_digest

    for other in cls.__dict__.get("__prescribed_depends__", ()):  # blocks it is made from
        if _source_digest(other) is None:
            return None
    return closure_digest(cls)  # covers the blocks it is made from


def where(function) -> str:
    """``file:line`` of a Python function, for error messages."""
    try:
        return f"{inspect.getsourcefile(function)}:{inspect.getsourcelines(function)[1]}"
    except (OSError, TypeError):
        return getattr(function, "__qualname__", repr(function))


def compile_entry(cls, template: str, key: str, function):
    """Compile the entry point of block ``cls`` from ``template``; returns the cfunc.

    Parameters
    ----------
    cls : type
        The block's class (for caching and messages).
    template : str
        Python source of a module defining ``entry``; it reads the global
        ``_block`` (the class).
    key : str
        What distinguishes one compiled form of the class from another
        (layout, sizes), hashed into the module name.
    function : callable
        The block's Python function, named in a compile error.
    """
    digest = _source_digest(cls)
    with _LOCK:
        _isolate_cached_helpers(cls)
        try:
            if digest is None:
                return _compile_in_memory(cls, template)
            tag = hashlib.sha256(f"{cls.__module__}:{cls.__qualname__}:{key}:{digest}".encode())
            name = f"_prescribed_entry_{tag.hexdigest()[:20]}"
            if name not in _MODULES:
                try:
                    _MODULES[name] = _compile_on_disk(cls, template, name)
                except OSError:  # no writable cache folder
                    return _compile_in_memory(cls, template)
            return _MODULES[name].entry
        except (numba.core.errors.NumbaError, KeyError) as exc:  # KeyError: a record's field
            detail = numba_reason(exc)
            raise BlockCompileError(
                f"{cls.__qualname__}.{function.__name__} ({where(function)}) cannot be compiled "
                f"by Numba: {detail.strip()}. Write it in Numba's nopython subset, or register "
                "the class with compiled=False to run it as plain Python (slowly)."
            ) from exc


def _isolate_cached_helpers(cls) -> None:
    """Give the user's own ``cache=True`` functions that block ``cls`` reaches a cache folder
    named by the block's closure (:func:`prescribed.provenance.closure_digest`).

    Numba keys such a cache by the function's own file only, so a cached helper would
    keep the old code of a helper it calls from another file after that file is edited.
    Only functions not compiled yet in this process are moved.
    """
    from numba.core.caching import NullCache
    from numba.core.dispatcher import Dispatcher

    from .provenance import block_modules, closure_digest

    modules = block_modules([cls])
    helpers = [value for module in modules for value in vars(module).values()
               if isinstance(value, Dispatcher) and not isinstance(value._cache, NullCache)
               and not value.overloads]  # fmt: skip
    if not helpers:
        return
    folder = cache_folder() / "user" / closure_digest(cls)
    previous = numba.config.CACHE_DIR
    numba.config.CACHE_DIR = str(folder)
    try:
        for helper in helpers:
            helper.enable_caching()  # its cache locator reads CACHE_DIR now
    finally:
        numba.config.CACHE_DIR = previous


def _header(cls) -> str:
    return (
        f"import importlib\n_module = importlib.import_module({cls.__module__!r})\n"
        f"_block = _module\nfor _part in {cls.__qualname__!r}.split('.'):\n"
        "    _block = getattr(_block, _part)\n"
    )


def _compile_on_disk(cls, template, name):
    folder = cache_folder() / "entries"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.py"
    source = _header(cls) + template.replace("{cache}", "True")
    if not path.exists() or path.read_text(encoding="utf-8") != source:
        tmp = path.with_suffix(f".{os.getpid()}.{threading.get_ident()}.tmp")
        tmp.write_text(source, encoding="utf-8")
        tmp.replace(path)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def _compile_in_memory(cls, template):
    namespace = {"_block": cls}
    exec(compile(template.replace("{cache}", "False"), f"<entry of {cls.__qualname__}>", "exec"),
         namespace)  # fmt: skip
    return namespace["entry"]


def jit_options() -> dict:
    """The project's Numba options for a block's own function (no on-disk cache)."""
    return {**JIT_OPTIONS, "cache": False}


class BlockError(RuntimeError):
    """A block written in Python raised an exception while it ran."""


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
            raise self.error_type(f"{self.cls.__qualname__}.{self.method} raised "
                                  f"{type(exc).__name__}: {exc}") from exc  # fmt: skip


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
        _built_in(other) for other in cls.__dict__.get("__prescribed_depends__", ()))


def compiled_block(obj, *, method: str, compiled: bool, template: str, entry_type,
                   arrays: tuple, memory_size: int = 0, error_type=BlockError,
                   check=None) -> CompiledBlock:
    """The compiled entry point of block ``obj`` (compiled on first use, then reused).

    Parameters
    ----------
    obj : a block instance (frozen dataclass)
    method : str
        Name of the staticmethod the entry point calls.
    compiled : bool
        Numba (``True``) or a Python callback through ctypes.
    template : str
        Source of the generated entry module; ``{fields}``, ``{memory}`` and
        ``{cache}`` are filled in.
    entry_type : ctypes.CFUNCTYPE
        The C signature: ``void(double t, pointers...)``.
    arrays : tuple of (name, length)
        The pointer arguments in order; the name ``"p"`` is the parameter record,
        a length ``None`` means ``memory_size``.
    check : callable, optional
        ``check(block)`` runs once the entry point exists and raises if it misbehaves.

    A user's block compiles here, so that a failure is reported where its scenario is
    parsed; a block of this package compiles when its :attr:`CompiledBlock.address` is
    first read.
    """
    import ctypes

    import numpy as np

    from .control.layout import layout_of

    cls = type(obj)
    layout = layout_of(obj)
    key = (cls, method, layout.key)
    with _BLOCKS_LOCK:
        found = _BLOCKS.get(key)
    if found is not None:
        return found
    function = inspect.getattr_static(cls, method).__func__
    if compiled and not numba.config.DISABLE_JIT:
        source = template.replace("{fields}", repr(list(layout.fields)))
        source = source.replace("{memory}", str(memory_size))
        tag = f"{method}:{layout.key}:{memory_size}"
        made = CompiledBlock(cls, method, layout, False, memory_size, error_type=error_type,
                             check=check,
                             loader=lambda: compile_entry(cls, source, tag, function))  # fmt: skip
        if not _built_in(cls):
            made.address  # noqa: B018 -- a user's block compiles now: its error names its field
    else:
        made = CompiledBlock(cls, method, layout, True, memory_size, error_type=error_type)
        dtype, size = layout.dtype, layout.dtype.itemsize
        double_p = ctypes.POINTER(ctypes.c_double)
        lengths = [memory_size if n is None else n for _, n in arrays]
        outputs = [i for i, (name, _) in enumerate(arrays) if name in ("tau", "out")]

        def view(address, n):
            if n == 0:
                return np.zeros(0)
            return np.ctypeslib.as_array(ctypes.cast(address, double_p), (n,))

        def callback(t, *pointers):
            args = []
            try:
                for (name, _), n, address in zip(arrays, lengths, pointers, strict=True):
                    if name == "p":
                        raw = (ctypes.c_uint8 * size).from_address(address)
                        args.append(np.frombuffer(raw, dtype=dtype).view(np.recarray)[0])
                    else:
                        args.append(view(address, n))
                function(t, *args)
            except BaseException as exc:  # reported after the run; NaN stops it as diverged
                made.errors.append(exc)
                for i in outputs:
                    view(pointers[i], lengths[i])[:] = np.nan

        made.keep = entry_type(callback)
        made.entry_address = ctypes.cast(made.keep, ctypes.c_void_p).value
    with _BLOCKS_LOCK:
        return _BLOCKS.setdefault(key, made)
