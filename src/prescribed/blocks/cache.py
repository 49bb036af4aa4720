"""The on-disk cache of compiled entry points, with its size and age caps.

An entry point is a generated module ``entries/<name>.py`` in the cache folder
(:func:`prescribed._jit.cache_folder`), whose ``numba.cfunc`` is compiled with
``cache=True``. Its name hashes what the compiled code is made of
(:func:`prescribed.blocks.digest.code_digest` of the block's function, the
entry's source, which holds the layout, and :func:`~prescribed.blocks.digest.cache_version`),
so the same name always holds the same code: a file is written once and never
replaced, and two processes compiling the same block at once write the same
bytes. The class is handed to the module before it runs; it is never imported
by name, so a block defined in ``__main__`` or in a function is cached too.

Each load touches ``entries/<name>.used``. After each new compilation the
cache keeps the :data:`MAX_ENTRIES` most recently used entry points
(``PRESCRIBED_CACHE_ENTRIES``, default 256) and drops those unused for
:data:`MAX_AGE_DAYS` days (``PRESCRIBED_CACHE_DAYS``, default 30), with their
Numba files; so do the caches of a user's own ``cache=True`` helpers
(``user/<digest>``). :data:`STATS` counts, in this process, the entry points
compiled and those loaded from the cache.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import shutil
import sys
import threading
import time
from pathlib import Path

from .._jit import cache_folder

#: Entry points compiled (``"compiled"``) and loaded from the disk cache (``"loaded"``) in
#: this process.
STATS = {"compiled": 0, "loaded": 0}

_PREFIX = "_prescribed_entry_"


def cap_from_env(name: str, default: float) -> float:
    """The non-negative number in environment variable ``name``, else ``default``."""
    try:
        return max(float(os.environ.get(name, default)), 0.0)
    except ValueError:
        return default


#: How many entry points the cache keeps (``PRESCRIBED_CACHE_ENTRIES``).
MAX_ENTRIES = int(cap_from_env("PRESCRIBED_CACHE_ENTRIES", 256))
#: After how many days unused an entry point is dropped (``PRESCRIBED_CACHE_DAYS``).
MAX_AGE_DAYS = cap_from_env("PRESCRIBED_CACHE_DAYS", 30)


def entries_folder() -> Path:
    """The folder of the generated entry modules."""
    return cache_folder() / "entries"


def entry_name(tag: str) -> str:
    """The module name of the entry point whose code hashes to ``tag``."""
    return f"{_PREFIX}{tag}"


def load_entry(name: str, source: str, cls: type):
    """The module ``name`` of ``source`` (written to the cache folder once), run with
    ``_block = cls``; raises OSError if the folder cannot be written."""
    folder = entries_folder()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.py"
    _write_once(path, source)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    module._block = cls  # read by the entry's source
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    with contextlib.suppress(OSError):
        (folder / f"{name}.used").touch()
    if module.entry.cache_hits:
        STATS["loaded"] += 1
    else:
        STATS["compiled"] += 1
        evict()
    return module


def _write_once(path: Path, source: str) -> None:
    """Write ``path`` unless it holds ``source`` already; never replace a good file (its
    modification time is the stamp of Numba's cache of it)."""
    try:
        if path.read_text(encoding="utf-8") == source:
            return
    except (OSError, UnicodeDecodeError):
        pass
    tmp = path.with_name(f"{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    tmp.write_text(source, encoding="utf-8")
    try:
        os.link(tmp, path)  # atomic, and fails if another process wrote it first
    except FileExistsError:
        if path.read_text(encoding="utf-8") != source:  # a damaged file: replace it
            tmp.replace(path)
    except OSError:  # a file system without hard links
        tmp.replace(path)
    finally:
        with contextlib.suppress(OSError):
            tmp.unlink()


def evict(now: float | None = None) -> list[str]:
    """Drop entry points beyond :data:`MAX_ENTRIES` (least recently used first) and those
    unused for :data:`MAX_AGE_DAYS`, with their Numba files; returns the names dropped."""
    now = time.time() if now is None else now
    folder = entries_folder()
    try:
        sources = list(folder.glob(f"{_PREFIX}*.py"))
    except OSError:
        return []
    used = {}
    for path in sources:
        with contextlib.suppress(OSError):
            marker = path.with_suffix(".used")
            used[path.stem] = (marker if marker.exists() else path).stat().st_mtime
    ranked = sorted(used, key=used.get, reverse=True)
    oldest = now - MAX_AGE_DAYS * 86400
    dropped = [n for i, n in enumerate(ranked) if i >= MAX_ENTRIES or used[n] < oldest]
    if dropped:
        numba_files = _numba_files()
        for name in dropped:
            for path in [
                folder / f"{name}.py",
                folder / f"{name}.used",
                *numba_files.get(name, ()),
            ]:
                with contextlib.suppress(OSError):
                    path.unlink()
    for path in folder.glob("*.tmp"):  # left by a process that was killed while writing
        with contextlib.suppress(OSError):
            if path.stat().st_mtime < now - 3600:
                path.unlink()
    _evict_helpers(oldest)
    return dropped


def _numba_files() -> dict[str, list[Path]]:
    """Numba's index and data files of the entry modules, by module name."""
    found: dict[str, list[Path]] = {}
    for path in cache_folder().rglob(f"{_PREFIX}*.nb[ic]"):
        found.setdefault(path.name.split(".")[0], []).append(path)
    return found


def _evict_helpers(oldest: float) -> None:
    """Drop the caches of a user's ``cache=True`` helpers unused since ``oldest``."""
    root = cache_folder() / "user"
    with contextlib.suppress(OSError):
        for folder in root.iterdir():
            if folder.is_dir() and folder.stat().st_mtime < oldest:
                shutil.rmtree(folder, ignore_errors=True)


def isolate_cached_helpers(closure) -> None:
    """Give each user's ``cache=True`` function in a block's closure a cache folder named by
    its own code (:func:`prescribed.blocks.digest.code_digest`).

    Numba keys such a cache by the function's own file only, so a cached helper would
    keep the old code of a helper it calls from another file after that file is edited.
    Only functions not compiled yet in this process are moved.
    """
    import numba

    from .digest import code_digest

    helpers = [d for d in closure.cached if not d.overloads]
    if not helpers:
        return
    previous = numba.config.CACHE_DIR
    try:
        for helper in helpers:
            folder = cache_folder() / "user" / code_digest(helper)
            with contextlib.suppress(OSError):
                folder.mkdir(parents=True, exist_ok=True)
                os.utime(folder)
            numba.config.CACHE_DIR = str(folder)
            helper.enable_caching()  # its cache locator reads CACHE_DIR now
    finally:
        numba.config.CACHE_DIR = previous
