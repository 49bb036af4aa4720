"""The project's Numba settings, in one place.

``error_model="numpy"`` makes a division by zero give ±inf/NaN (then caught as
status ``diverged``) instead of raising inside compiled code, and drops the
per-division checks from the hot path. FMA contraction is allowed, but no
other fast-math flags: the simulator's finiteness checks and bit-for-bit batch
reproducibility depend on IEEE semantics.

Compiled code is cached on disk. Numba invalidates a cached function only when
its own file changes, not when a function it inlines from another file does.
The cache therefore lives in a folder named by a hash of all of this
package's sources (``$XDG_CACHE_HOME/prescribed/numba-<hash>``), so any edit
starts a fresh cache. A ``NUMBA_CACHE_DIR`` set by the user takes precedence.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numba
from numba import njit


def _source_digest() -> str:
    root = Path(__file__).resolve().parent
    digest = hashlib.sha256(numba.__version__.encode())
    for path in sorted(root.rglob("*.py")):
        digest.update(path.relative_to(root).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


def _configure_cache() -> None:
    if os.environ.get("NUMBA_CACHE_DIR"):
        return
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folder = base / "prescribed" / f"numba-{_source_digest()}"
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # read-only home: Numba's own default locations apply
    numba.config.CACHE_DIR = str(folder)


_configure_cache()


def jit(*args, **kwargs):
    """``numba.njit`` with on-disk caching and NumPy's floating-point error model."""
    options = {"cache": True, "error_model": "numpy", "fastmath": {"contract"}, **kwargs}
    if args and callable(args[0]):
        return njit(**options)(args[0])
    return njit(**options)
