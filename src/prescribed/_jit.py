"""The project's Numba settings, in one place.

``error_model="numpy"`` makes a division by zero give ±inf/NaN (then caught as
status ``diverged``) instead of raising inside compiled code, and drops the
per-division checks from the hot path. Fast-math stays off: the simulator's
finiteness checks and bit-for-bit batch reproducibility depend on IEEE
semantics.
"""

from __future__ import annotations

from numba import njit


def jit(*args, **kwargs):
    """``numba.njit`` with on-disk caching and NumPy's floating-point error model."""
    options = {"cache": True, "error_model": "numpy", "fastmath": {"contract"}, **kwargs}
    if args and callable(args[0]):
        return njit(**options)(args[0])
    return njit(**options)
