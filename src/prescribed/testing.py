"""Public checks for laws: :func:`check_law` is the conformance suite a law must pass.

Like scikit-learn's ``check_estimator``, :func:`check_law` runs a list of
properties against a law instance and raises :class:`LawCheckError` naming
the first that fails; it returns quietly when all pass. The package's own
laws are held to it in the test suite. :func:`evaluate` calls a law once,
through the same compiled entry point the simulator uses.
"""

from __future__ import annotations

import ctypes
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .control.law import (
    ENTRY_TYPE,
    LawError,
    compiled_law,
    deadline_of,
    describe,
    law_exception,
    require_law,
    spec_of,
)
from .model.disturbances import NO_DISTURBANCE
from .model.plant import Plant
from .model.references import PAPER_REFERENCE
from .model.signals import Constant
from .sim.simulate import FixedStep, simulate

#: Values written around a law's memory and torque to detect writes out of bounds.
_GUARD = 8
_SENTINEL = -7.25e300


class LawCheckError(AssertionError):
    """A law failed a property of :func:`check_law`; ``prop`` names it."""

    def __init__(self, law: object, prop: str, detail: str) -> None:
        super().__init__(f"check_law({type(law).__name__}): {prop}: {detail}")
        self.prop = prop


def _guarded(n: int) -> tuple[np.ndarray, np.ndarray]:
    buf = np.full(n + 2 * _GUARD, _SENTINEL)
    return buf, buf[_GUARD : _GUARD + n]


def evaluate(
    law: object, t: float, x: ArrayLike, ref: ArrayLike, memory: np.ndarray | None = None
) -> np.ndarray:
    """The torque of ``law`` at time ``t`` (s), state ``x`` (6,) and reference ``ref`` (9,).

    Calls the law's compiled entry point, as the simulator does. ``memory``
    (shape (memory_size,)) is updated in place; zeros when omitted.

    Returns
    -------
    ndarray, shape (3,)
        τ in N·m.
    """
    compiled = compiled_law(law)
    row = compiled.layout.row(law)
    x = np.ascontiguousarray(x, dtype=float).copy()
    ref = np.ascontiguousarray(ref, dtype=float).copy()
    if memory is None:
        memory = np.zeros(compiled.memory_size)
    if memory.shape != (compiled.memory_size,) or memory.dtype != float:
        raise ValueError(f"memory must be a float array of shape ({compiled.memory_size},)")
    tau = np.zeros(3)
    _call(compiled, t, x, ref, row, memory, tau)
    return tau


def _call(
    compiled: Any,
    t: float,
    x: np.ndarray,
    ref: np.ndarray,
    row: np.ndarray,
    memory: np.ndarray,
    tau: np.ndarray,
) -> None:
    function = ENTRY_TYPE(compiled.address)
    pointer = ctypes.c_void_p
    before = memory.copy()
    raised = function(
        float(t),
        pointer(x.ctypes.data),
        pointer(ref.ctypes.data),
        pointer(row.ctypes.data),
        pointer(memory.ctypes.data),
        pointer(tau.ctypes.data),
    )
    compiled.raise_errors()
    if raised:  # a compiled law raised: its exception, raised again from Python
        exc = law_exception(compiled, t, x, ref, row, before)
        what = f"{type(exc).__name__}: {exc}" if exc is not None else "an exception"
        raise LawError(f"{compiled.cls.__qualname__}.torque raised {what}")


def _states(rng: np.random.Generator, n: int) -> np.ndarray:
    attitude = rng.uniform([-1.0, -1.2, -1.0], [1.0, 1.2, 1.0], (n, 3))
    return np.column_stack([attitude, rng.uniform(-2.0, 2.0, (n, 3))])


def _times(rng: np.random.Generator, n: int, deadline: float | None) -> np.ndarray:
    if deadline is None:
        return rng.uniform(0.0, 20.0, n)
    before = rng.uniform(0.0, 0.5 * deadline, n)
    after = rng.uniform(deadline, deadline + 10.0, n)
    return np.where(rng.random(n) < 0.5, before, after)


def _references(rng: np.random.Generator, n: int) -> np.ndarray:
    value = rng.uniform(-0.5, 0.5, (n, 3))
    return np.column_stack([value, rng.uniform(-1, 1, (n, 3)), rng.uniform(-1, 1, (n, 3))])


def _pointwise(
    law: object, compiled: Any, row: np.ndarray, rng: np.random.Generator, samples: int
) -> None:
    """Finite output, memory and torque bounds, determinism."""
    m = compiled.memory_size
    deadline = deadline_of(law)
    for x, ref, t in zip(
        _states(rng, samples),
        _references(rng, samples),
        _times(rng, samples, deadline),
        strict=True,
    ):
        memory_buf, memory = _guarded(m)
        memory[:] = 0.0
        tau_buf, tau = _guarded(3)
        start = memory.copy()
        _call(compiled, t, x.copy(), ref.copy(), row, memory, tau)
        outside = np.concatenate([memory_buf[:_GUARD], memory_buf[_GUARD + m :]])
        if np.any(outside != _SENTINEL):
            raise LawCheckError(
                law,
                "memory size",
                f"wrote outside its memory of {m} floats (declare memory_size in @law)",
            )
        if np.any(tau_buf[:_GUARD] != _SENTINEL) or np.any(tau_buf[_GUARD + 3 :] != _SENTINEL):
            raise LawCheckError(law, "torque shape", "wrote outside tau[0:3]")
        if np.any(tau == _SENTINEL):
            raise LawCheckError(law, "torque shape", "did not write every entry of tau")
        if not np.all(np.isfinite(tau)):
            raise LawCheckError(
                law,
                "finite torque",
                f"τ = {tau.tolist()} at t = {t:.6g} s, x = {np.round(x, 6).tolist()}",
            )
        if not np.all(np.isfinite(memory)):
            raise LawCheckError(law, "finite memory", f"memory = {memory.tolist()}")
        again_memory = start.copy()
        again = np.zeros(3)
        _call(compiled, t, x.copy(), ref.copy(), row, again_memory, again)
        if not (np.array_equal(again, tau) and np.array_equal(again_memory, memory)):
            raise LawCheckError(law, "deterministic", "two calls with the same input differ")


def _rest(
    law: object, compiled: Any, row: np.ndarray, rng: np.random.Generator, samples: int, atol: float
) -> None:
    """Zero error at rest (constant Θd, ω = 0, zero memory) gives zero torque."""
    deadline = deadline_of(law)
    for value, t in zip(
        rng.uniform(-0.8, 0.8, (samples, 3)), _times(rng, samples, deadline), strict=True
    ):
        x = np.concatenate([value, np.zeros(3)])
        ref = np.concatenate([value, np.zeros(6)])
        tau = np.zeros(3)
        _call(compiled, t, x, ref, row, np.zeros(compiled.memory_size), tau)
        if np.abs(tau).max() > atol:
            raise LawCheckError(
                law,
                "zero error at rest gives zero torque",
                f"τ = {tau.tolist()} N·m at Θ = Θd = {np.round(value, 4).tolist()}"
                f" rad, ω = 0, t = {t:.6g} s",
            )


def _closed_loop(law: object, plant: Plant, rng: np.random.Generator, duration: float) -> None:
    """A batch equals its single runs bit for bit; a short run ends ok with finite metrics."""
    reference = Constant(rng.uniform(-0.3, 0.3, 3))
    x0 = _states(rng, 3) * 0.3
    method = FixedStep(dt=1e-3, record_every=1)
    kwargs: dict[str, Any] = {
        "plant": plant,
        "controller": law,
        "reference": reference,
        "duration": duration,
        "disturbance": NO_DISTURBANCE,
        "method": method,
    }
    batch = simulate(initial=x0, **kwargs)
    for i in range(x0.shape[0]):
        single = simulate(initial=x0[i], **kwargs)
        for name in ("state", "torque", "metrics", "status", "rows"):
            if not np.array_equal(
                getattr(batch, name)[i], getattr(single, name)[0], equal_nan=True
            ):
                raise LawCheckError(
                    law,
                    "batch equals single runs",
                    f"run {i} of a batch differs from the same run alone "
                    f"({name}); a law must keep its state in memory only",
                )
    paper = simulate(
        initial=np.array([0.3, 0.2, -0.4, 0.0, 0.0, 0.0]),
        plant=plant,
        controller=law,
        reference=PAPER_REFERENCE,
        duration=duration,
        method=FixedStep(dt=1e-3, record_every=0),
    )
    status = paper.statuses()[0]
    if status.label != "ok" or not np.isfinite(paper.metrics[0, 3]):
        raise LawCheckError(
            law,
            "closed loop",
            f"a {duration} s run of the paper's "
            f"reference from Θ(0) = [0.3, 0.2, −0.4] ended {status.label}",
        )


def _lanes_agree(law: object, plant: Plant) -> None:
    """The law's lane translation computes what its numba entry computes (the check run
    before a batch goes on the lanes); skipped without a C compiler, or when the law is
    outside what the lanes translate (its batches then run on the numba kernel)."""
    from .sim.backends import lanes as lane_backend
    from .sim.metrics import MetricSpec
    from .sim.simulate import FixedStep, pack

    if lane_backend.compiler() is None:
        return
    batch = pack(
        plant,
        law,
        PAPER_REFERENCE,
        NO_DISTURBANCE,
        np.zeros(6),
        MetricSpec(deadline=deadline_of(law)),
    )
    key = lane_backend._key(batch, FixedStep(record_every=0))
    try:
        lib = lane_backend._library(*key)
    except lane_backend.LaneError:
        return
    record = bytes(batch.inputs.law[0])
    why = lane_backend._check(batch.law, lib, [(record, deadline_of(law) or 6.0)])
    if why is not None:
        raise LawCheckError(law, "lanes agree with numba", why)


def check_law(
    law: object,
    *,
    plant: Plant | None = None,
    seed: int = 0,
    samples: int = 200,
    duration: float = 2.0,
    rest_atol: float = 1e-9,
) -> None:
    """Check that ``law`` satisfies the law protocol; raise on the first property that fails.

    Properties, in order: the class is a registered law; the torque has three
    finite entries on random finite states and times (before and after a
    deadline); the law writes only inside its memory and ``tau``;
    evaluation is deterministic; zero error at rest gives zero torque (within
    ``rest_atol`` N·m); a batch equals its single runs bit for bit; a short
    closed-loop run of the paper's reference ends ``ok``; where a C compiler is installed
    and the lanes translate the law, its lane translation computes what its numba entry
    computes (random states and times both sides of the deadline, memory carried over a
    few steps: the check a batch passes before it runs on the lanes).

    Parameters
    ----------
    law : a law instance
    plant : Plant, optional
        For the closed-loop properties (default: the paper's).
    seed : int
        Seed of the random states.
    samples : int
        Random states per pointwise property.
    duration : float
        Length of the closed-loop runs, s (at least the law's ts + 1 s).
    rest_atol : float
        Tolerance of the rest property, N·m.

    Raises
    ------
    LawCheckError
        Naming the law and the property.
    """
    try:
        require_law(law, "law")
        spec_of(law)
    except TypeError as exc:
        raise LawCheckError(law, "protocol", str(exc)) from None
    rng = np.random.default_rng(seed)
    try:
        compiled = compiled_law(law)
    except TypeError as exc:  # the first call found a write outside tau or the memory
        prop = "memory size" if "memory" in str(exc) else "torque shape"
        raise LawCheckError(law, prop, str(exc)) from None
    row = compiled.layout.row(law)
    _pointwise(law, compiled, row, rng, samples)
    _rest(law, compiled, row, rng, samples // 4 or 1, rest_atol)
    ts = deadline_of(law)
    _closed_loop(law, plant or Plant(), rng, max(duration, ts + 1.0) if ts else duration)
    _lanes_agree(law, plant or Plant())


def sample_driver(prefix: str, memory_size: int) -> str:
    """C source of ``pr_samples``, for checking an exported law against the Python law.

    Compiled beside the files of :func:`prescribed.export.export_law` (prefix
    ``prefix``), it steps the law over n samples with its memory carried along,
    so that a test calls it through :mod:`ctypes` and compares τ with
    :func:`evaluate` at the same samples (as the package's own export tests do).

    ``pr_samples(n, t, x, ref, tau, memory)`` reads t (n), x (n × 6), ref (n × 9) as
    doubles and writes τ (n × 3) and the memory after each call (n × memory_size).
    """
    copy = (
        f"        for (j = 0; j < {memory_size}; ++j) {{\n"
        f"            memory[{memory_size} * k + j] = s.memory[j];\n        }}\n"
        if memory_size
        else "        (void)memory;\n"
    )
    return f"""#include "{prefix}.h"

void pr_samples(long n, const double *t, const double *x, const double *ref, double *tau,
                double *memory);

void pr_samples(long n, const double *t, const double *x, const double *ref, double *tau,
                double *memory)
{{
    {prefix}_state s;
    long k;
    int j;
    {prefix}_init(&s, &{prefix}_defaults);
    for (k = 0; k < n; ++k) {{
        prescribed_real xr[6], rr[9], tr[3];
        for (j = 0; j < 6; ++j) {{
            xr[j] = (prescribed_real)x[6 * k + j];
        }}
        for (j = 0; j < 9; ++j) {{
            rr[j] = (prescribed_real)ref[9 * k + j];
        }}
        {prefix}_step(&s, &{prefix}_defaults, (prescribed_real)t[k], xr, rr, tr);
        for (j = 0; j < 3; ++j) {{
            tau[3 * k + j] = tr[j];
        }}
{copy}    }}
}}
"""


__all__ = ["LawCheckError", "check_law", "describe", "evaluate", "sample_driver"]
