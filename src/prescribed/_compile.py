"""Compiled entry points for blocks written on a protocol (laws, signals), cached on disk.

A block is a frozen dataclass with a staticmethod in Numba's nopython subset.
The simulator's loop is compiled once and calls every block through a C
function pointer, so a new or edited block compiles only itself (about a
second), never the loop.

The entry point is a small ``numba.cfunc`` wrapper that turns raw pointers
into arrays and the parameter record. For a block whose class can be imported
by name, the wrapper is written to a generated module in the cache folder whose
name hashes the block's source file (or, for built-in blocks, the package's
sources), and compiled with ``cache=True``: an unchanged block loads in
milliseconds, an edited one compiles afresh. Blocks that cannot be imported by
name (defined in ``__main__`` or inside a function) compile without a cache.
"""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import sys
import threading
from pathlib import Path

import numba

from ._jit import JIT_OPTIONS, cache_folder

_LOCK = threading.Lock()
_MODULES: dict[str, object] = {}


class BlockCompileError(TypeError):
    """A block's compiled function is outside what Numba can compile."""


def _source_digest(cls) -> str | None:
    """Hash of the file defining ``cls``, or None if it has no importable file."""
    module = sys.modules.get(cls.__module__)
    if module is None or cls.__module__ == "__main__" or "<locals>" in cls.__qualname__:
        return None
    path = getattr(module, "__file__", None)
    if not path or not Path(path).is_file():
        return None
    from ._jit import source_digest

    digest = hashlib.sha256(Path(path).read_bytes())
    digest.update(source_digest().encode())
    return digest.hexdigest()[:16]


def where(function) -> str:
    """``file:line`` of a Python function, for error messages."""
    try:
        return f"{inspect.getsourcefile(function)}:{inspect.getsourcelines(function)[1]}"
    except (OSError, TypeError):
        return getattr(function, "__qualname__", repr(function))


def compile_entry(cls, template: str, key: str, function, names: dict):
    """Compile the entry point of block ``cls`` from ``template``; returns the cfunc.

    Parameters
    ----------
    cls : type
        The block's class (for caching and messages).
    template : str
        Python source of a module defining ``entry``; it reads the globals
        ``_block`` (the class) and the items of ``names``.
    key : str
        What distinguishes one compiled form of the class from another
        (layout, sizes), hashed into the module name.
    function : callable
        The block's Python function, named in a compile error.
    names : dict
        Extra globals of the generated module (for the uncached path).
    """
    digest = _source_digest(cls)
    with _LOCK:
        try:
            if digest is None:
                return _compile_in_memory(cls, template, names)
            tag = hashlib.sha256(f"{cls.__module__}:{cls.__qualname__}:{key}:{digest}".encode())
            name = f"_prescribed_entry_{tag.hexdigest()[:20]}"
            if name not in _MODULES:
                try:
                    _MODULES[name] = _compile_on_disk(cls, template, name)
                except OSError:  # no writable cache folder
                    return _compile_in_memory(cls, template, names)
            return _MODULES[name].entry
        except numba.core.errors.NumbaError as exc:
            first = str(exc).strip().splitlines()
            detail = next((line for line in first if line.strip()), "")
            raise BlockCompileError(
                f"{cls.__qualname__}.{function.__name__} ({where(function)}) cannot be compiled "
                f"by Numba: {detail.strip()}. Write it in Numba's nopython subset, or register "
                "the class with compiled=False to run it as plain Python (slowly)."
            ) from exc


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
        tmp = path.with_suffix(f".{threading.get_ident()}.tmp")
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


def _compile_in_memory(cls, template, names):
    namespace = {"_block": cls, **names}
    exec(compile(template.replace("{cache}", "False"), f"<entry of {cls.__qualname__}>", "exec"),
         namespace)  # fmt: skip
    return namespace["entry"]


def jit_options() -> dict:
    """The project's Numba options for a block's own function (no on-disk cache)."""
    return {**JIT_OPTIONS, "cache": False}
