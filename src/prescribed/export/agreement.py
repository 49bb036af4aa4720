"""A translated law against its numba entry: the same calls, memory carried, worst difference.

The calls come in segments of a few consecutive control instants (1 ms apart), each
starting from zero memory, at random states, references and times on both sides of
the law's deadline (and within a millisecond of it). :func:`numba_steps` makes them
through the entry point the simulator calls; the translation under test makes the same
calls (``pr_law_steps`` of the lanes, ``pr_samples`` of
:func:`prescribed.testing.sample_driver` beside an exported library) and
:func:`worst_difference` says how far apart the two are.
"""

from __future__ import annotations

import ctypes

import numpy as np

#: Largest difference of τ or memory, relative to max(1, the call's largest |value|),
#: that counts as agreement (rounding, libmvec's few ulp and Numba's contracted
#: multiply-adds are below 1e-12; a mistranslation is far above).
TOLERANCE = 1e-8


def check_inputs(
    rng: np.random.Generator, segments: int, steps: int, deadline: float | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``segments`` runs of ``steps`` calls each: times t (n,), states x (n, 6), references
    ref (n, 9), n = segments × steps. A segment starts before the deadline ``deadline`` (s),
    after it, or within 1 ms of it (6 s when None); its calls are 1 ms apart."""
    ts = 6.0 if deadline is None or not np.isfinite(deadline) or deadline <= 0 else deadline
    start = np.where(
        rng.random(segments) < 0.5,
        rng.uniform(0.0, ts, segments),
        rng.uniform(ts, ts + 10.0, segments),
    )
    close = np.arange(segments) % 4 == 3
    start[close] = ts - 0.5e-3 * steps + rng.uniform(-1e-3, 1e-3, close.sum())
    t = (start[:, None] + 1e-3 * np.arange(steps)[None, :]).ravel()
    n = segments * steps
    attitude = rng.uniform([-1.0, -1.2, -1.0], [1.0, 1.2, 1.0], (n, 3))
    x = np.column_stack([attitude, rng.uniform(-2.0, 2.0, (n, 3))])
    ref = np.column_stack([rng.uniform(-0.5, 0.5, (n, 3)), rng.uniform(-1.0, 1.0, (n, 6))])
    return np.maximum(t, 0.0), x, ref


def numba_steps(block, row: np.ndarray, t, x, ref, every: int) -> np.ndarray:
    """τ and memory after each call of the compiled law ``block`` (a CompiledBlock) with
    parameter record ``row`` (bytes), memory zero at every ``every``-th call and carried
    otherwise. Returns shape (k, 3 + memory_size), k < n the call at which the law faulted
    (raised, or wrote outside tau or its memory), else n."""
    from ..control.law import ENTRY_TYPE

    entry = ENTRY_TYPE(block.address)
    m = block.memory_size
    row = np.ascontiguousarray(row)
    memory = np.zeros(max(m, 1))
    xb, rb, tb = np.zeros(6), np.zeros(9), np.zeros(3)
    out = np.zeros((len(t), 3 + m))
    pointer = ctypes.c_void_p
    pointers = [pointer(a.ctypes.data) for a in (xb, rb, row, memory, tb)]
    for k in range(len(t)):
        if k % every == 0:
            memory[:] = 0.0
        xb[:], rb[:] = x[k], ref[k]
        if entry(float(t[k]), *pointers) != 0:
            return out[:k]
        out[k, :3], out[k, 3:] = tb, memory[:m]
    block.raise_errors()
    return out


def worst_difference(c: np.ndarray, py: np.ndarray) -> tuple[float, int, int]:
    """The largest difference of ``c`` from ``py`` (n, k) relative to max(1, the row's
    largest finite |py|), and its (row, column). Equal non-finite values count as equal;
    NaN against a number is an infinite difference."""
    if py.size == 0:
        return 0.0, 0, 0
    same = (c == py) | (np.isnan(c) & np.isnan(py))
    with np.errstate(invalid="ignore"):
        diff = np.where(same, 0.0, np.abs(c - py))
    diff = np.where(np.isnan(diff), np.inf, diff)
    scale = np.maximum(np.abs(np.where(np.isfinite(py), py, 0.0)).max(axis=1, keepdims=True), 1.0)
    rel = diff / scale
    k = int(np.argmax(rel))
    return float(rel.flat[k]), k // py.shape[1], k % py.shape[1]


def describe_difference(c: np.ndarray, py: np.ndarray, t: np.ndarray) -> str | None:
    """None when ``c`` agrees with ``py`` within :data:`TOLERANCE`, else where they differ
    most, in a few words (``worst difference 0.05: tau[0] = 0.8 against 0.75 at t = 1.2 s``)."""
    worst, row, col = worst_difference(c, py)
    if worst <= TOLERANCE:
        return None
    what = f"tau[{col}]" if col < 3 else f"memory[{col - 3}]"
    return (
        f"worst difference {worst:.3g}: {what} = {c[row, col]:.6g} against "
        f"{py[row, col]:.6g} at t = {t[row]:.6g} s"
    )
