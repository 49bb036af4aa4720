"""The lane backend: a batch advanced in blocks of 8 runs in lock step, in vectorised C.

Why C generated from the law rather than Numba: LLVM, as Numba drives it,
vectorises neither the calls to sin, cos and exp nor a loop with the law's
branches in it, and a polynomial sin/cos/exp of our own would be a second
implementation of the math library to keep accurate. The export translator
already turns a law's ``torque`` and its helpers into C99 (one source of
truth); GCC vectorises the lane loops around them (:mod:`.lanes_source` says what
that takes), if-converting the law's branches and calling glibc's vector math
library (libmvec, within 4 ulp) for sin, cos and exp: AVX-512 where the CPU
has it, AVX2 or SSE otherwise, and plain scalar code with any other compiler
(correct, only slower). The source is compiled at first use with the system
compiler (about 0.5 s) into a cache folder keyed by a hash of the source, the
flags and the machine, and loaded with :mod:`ctypes`.

What the lanes cover: fixed-step runs with any explicit tableau and sub-step
count, the Euler and the quaternion plant, the ideal actuator or rotors
(allocation, speed limits, motor lag), sensor delay and Gaussian noise (each
run's SplitMix64 stream, drawn in the kernel's order), metrics only
(``record_every = 0``), for a law, reference and disturbance that the translator
accepts and that run compiled (not calling back into Python). Everything else,
and any machine without a C compiler, runs on the Numba kernel;
:func:`lane_support` says why in one line.

Before a batch runs on the lanes, the law's lane translation is checked against its
numba entry (:func:`lane_support`): the same calls, through ``pr_law_steps`` of the
library the batch would run, for a few of the batch's parameter records, on random
states and times both sides of the deadline, memory carried over a few steps
(:mod:`prescribed.export.agreement`). Where they disagree the batch runs on the numba kernel and a
:class:`LaneFallbackWarning` says why, in one line naming the law and the worst
difference. The verdict is kept per library and records, so the check runs once.

Accuracy: the arithmetic is the kernel's, operation for operation; only the
vector math differs from the scalar libm by a few ulp, so results are not
bit-identical to the Numba kernel. Over the paper scenario and 1,000 random
initial states (``tests/conformance/test_lanes.py``) the largest relative difference
of the final states and of the continuous metrics is below 1e-9 (the
README gives the measured figures); statuses are equal. Metrics that are thresholds of the error
(``settling_time``, ``reach_time``) are equal except where e_k lies within
rounding of ``tol``, where they may move by one control period. Each lane's
result depends only on its own run: a run gives the same bits in any batch,
block or position: the rows of a batch are run in groups sharing the values of
the law's integer, enum and boolean fields, each on the library specialised for
those values (those within ±:data:`SPECIALISED_RANGE`; larger ones are read as
columns), so a run always runs the same code.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import platform
import subprocess
import tempfile
import time
from functools import lru_cache
from pathlib import Path

import numpy as np

from ...blocks.cache import MAX_AGE_DAYS, cap_from_env
from ...blocks.layout import enum_code
from ...control.law import spec_of_class
from ...export.build import CompileError, build
from ...model.plant import PlantModel
from ..simulate import register_backend
from .lanes_source import ACTUATOR_LAYOUT, METRICS_LAYOUT, WIDTH

#: Flags of the lane library. ``-fno-math-errno`` lets GCC call sin, cos and exp
#: unconditionally and in vector form (it changes no result, only errno);
#: ``-fno-trapping-math`` lets it if-convert the law's branches (no result changes:
#: exceptions are not trapped). No -ffast-math: the arithmetic is IEEE.
FLAGS = (
    "-std=gnu99",
    "-O3",
    "-march=native",
    "-mprefer-vector-width=512",
    "-fopenmp",
    "-fno-math-errno",
    "-fno-trapping-math",
    "-fdisable-tree-sincos",
    "-ffp-contract=off",
    "-Werror=implicit-function-declaration",
)

#: What any C99 compiler builds the lanes with when it refuses GCC's flags (clang without
#: OpenMP, for one): correct, single-threaded, vectorised as far as it manages.
PORTABLE_FLAGS = (
    "-std=gnu99",
    "-O3",
    "-fno-math-errno",
    "-ffp-contract=off",
    "-Werror=implicit-function-declaration",
)

_QUATERNION = enum_code(PlantModel.QUATERNION)


class _Job(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_void_p)
        for name in (
            "x0",
            "memory",
            "J",
            "J_inv",
            "B",
            "limit",
            "spec",
            "law",
            "ref",
            "dist",
            "metrics",
            "final",
            "status",
            "delay",
            "attitude_noise",
            "rate_noise",
            "seeds",
            "actuator",
        )
    ] + [
        ("dt", ctypes.c_double),
        ("substeps", ctypes.c_long),
        ("steps", ctypes.c_long),
        ("history", ctypes.c_long),
        ("stop", ctypes.c_void_p),
        ("fault", ctypes.c_void_p),
    ]


def compiler() -> str | None:
    """The C compiler the lanes are built with (``$CC``, else ``cc``), or None."""
    from ...export.build import compiler as find

    return find()


@lru_cache(maxsize=4)
def _compiler_version(cc: str) -> str:
    """What ``cc --version`` prints (asked once per compiler and process)."""
    return subprocess.run([cc, "--version"], capture_output=True, text=True).stdout


#: Vector extensions, widest first, by the names /proc/cpuinfo gives them.
_VECTOR_EXTENSIONS = ("avx512f", "avx2", "avx", "sse2", "asimd")


def _cpu_flags() -> set[str]:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("flags", "Features")):
                return set(line.split(":", 1)[1].split())
    except OSError:
        pass
    return set()


@lru_cache(maxsize=1)
def lane_target() -> str:
    """What the lanes are built for on this machine, one line for a result's provenance.

    The block is :data:`WIDTH` runs on every CPU: on AVX-512 one register of doubles,
    on AVX2 two (measured 5 % faster than blocks of 4 on a 2-core AMD EPYC with AVX2);
    the instructions are the CPU's own (``-march=native``, at first use), so the
    extension named is the widest the CPU reports (a compiler that refuses GCC's flags
    builds generic code, :data:`PORTABLE_FLAGS`, whatever the CPU). Each run's result
    depends on the CPU's vector math, not on its batch.
    """
    cc = compiler()
    if cc is None:
        return "no C compiler: batches run on the numba kernel"
    flags = _cpu_flags()
    isa = next((name for name in _VECTOR_EXTENSIONS if name in flags), platform.machine())
    first = (_compiler_version(cc).splitlines() or [cc])[0]
    return f"{WIDTH} runs per block, {isa}, {first}"


def lane_support(batch, method) -> str | None:
    """None when ``batch`` can run on the lanes with ``method``, else the reason, one line."""
    inputs = batch.inputs
    if method.record_every != 0:
        return "recorded trajectories (record_every > 0) run on the numba kernel"
    rotors = inputs.actuator["rotors"]
    if np.any(rotors != rotors[0]):
        return "a batch mixing the ideal actuator and rotors runs on the numba kernel"
    if any(block.python for block in batch.blocks):
        return "a block that calls back into Python runs on the numba kernel"
    models = inputs.plant["model"]
    if np.any(models != models[0]):
        return "a batch mixing the Euler and quaternion plants runs on the numba kernel"
    if os.environ.get("PRESCRIBED_LANES", "").lower() in ("0", "off", "no"):
        return "the lanes are switched off (PRESCRIBED_LANES=0)"
    if compiler() is None:
        return "no C compiler (cc or $CC) to build the lanes"
    try:
        for constants, rows in _partitions(batch):
            key = _key(batch, method, constants)
            _library(*key)
            why = _disagreement(batch, key, rows)
            if why is not None:
                return why
    except LaneError as exc:
        return str(exc)
    return None


#: Calls of the translation check: segments of a few steps, memory carried within each.
CHECK_SEGMENTS, CHECK_STEPS = 16, 4
#: Parameter records of a partition the check calls the law with (the first, the last and
#: some between, each distinct record once).
CHECK_ROWS = 4
_VERDICTS: dict = {}


def _disagreement(batch, key, rows) -> str | None:
    """None when the law's lane translation in the library of ``key`` computes what its
    numba entry computes for a few of the parameter records ``rows`` of ``batch`` (on
    random states and times both sides of the deadline, memory carried over a few steps);
    else why the batch runs on the numba kernel, in one line, also given as a warning.
    The verdict is kept per library and records."""
    law = batch.law
    picked = rows[np.unique(np.linspace(0, len(rows) - 1, CHECK_ROWS).round().astype(int))]
    records = [bytes(batch.inputs.law[i]) for i in picked]
    deadlines = [_deadline(batch, i) for i in picked]
    verdict_key = (key, tuple(dict.fromkeys(zip(records, deadlines, strict=True))))
    if verdict_key not in _VERDICTS:
        if len(_VERDICTS) >= 4096:  # a long sweep's chunks: keep the memory bounded
            _VERDICTS.clear()
        _VERDICTS[verdict_key] = _check(law, _library(*key), verdict_key[1])
        if _VERDICTS[verdict_key] is not None:
            import warnings

            # one line: no source line under it (the reason is the law's, not the caller's)
            warnings.warn_explicit(
                _VERDICTS[verdict_key], LaneFallbackWarning, "prescribed.lanes", 0
            )
    return _VERDICTS[verdict_key]


class LaneFallbackWarning(RuntimeWarning):
    """A batch the lanes would run runs on the numba kernel: the law's lane translation
    disagrees with its numba entry (the message names the law and the worst difference)."""


def _deadline(batch, i: int) -> float:
    """Run ``i``'s deadline for the check: its law's ``ts`` field where it has one, else the
    metrics' deadline (NaN when neither: the check then draws times around 6 s)."""
    layout = batch.law.layout
    if any(name == "ts" and not shape for name, _, shape in layout.fields):
        return float(np.ascontiguousarray(batch.inputs.law[i]).view(layout.dtype)["ts"].ravel()[0])
    return float(batch.inputs.spec["deadline_time"][i])


def _check(law, lib, cases) -> str | None:
    from ...export.agreement import check_inputs, describe_difference, numba_steps

    rng = np.random.default_rng(20261220)
    for record, deadline in cases:
        row = np.frombuffer(record, dtype=np.uint8).copy()
        t, x, ref = check_inputs(rng, CHECK_SEGMENTS, CHECK_STEPS, deadline)
        expected = numba_steps(law, row, t, x, ref, CHECK_STEPS)
        got = lane_steps(lib, law, row, t, x, ref, CHECK_STEPS)
        if len(got) != len(expected):  # a fault (a raise, a write outside) at another call
            return (
                f"the lanes' translation of {law.cls.__qualname__} faults at call "
                f"{len(got)} of the check where its numba entry faults at call "
                f"{len(expected)}; the batch runs on the numba kernel"
            )
        why = describe_difference(got, expected, t[: len(got)])
        if why is not None:
            return (
                f"the lanes' translation of {law.cls.__qualname__} disagrees with its numba "
                f"entry ({why}); the batch runs on the numba kernel"
            )
    return None


def lane_steps(lib, law, row, t, x, ref, every: int) -> np.ndarray:
    """τ and memory after each call of the law as lane library ``lib`` computes it (record
    ``row``, memory zero at every ``every``-th call); shape (k, 3 + memory_size), k < n the
    call at which the law wrote outside tau or its memory (guard values around both), else
    n."""
    n, m = len(t), law.memory_size
    records = _c_records(np.repeat(row[None, :], n, axis=0), law.layout)
    out = np.zeros((n, max(m, 1) + 3))
    arrays = [np.ascontiguousarray(a, dtype=float) for a in (t, x, ref)]
    done = lib.pr_law_steps(
        n, *(a.ctypes.data for a in arrays), records.ctypes.data, every, out.ctypes.data
    )
    return out[:done, : 3 + m]


class LaneError(RuntimeError):
    """The lane library could not be generated or built; the message says why."""


def _sensed(batch) -> bool:
    """Whether any run of ``batch`` has sensor delay or noise."""
    sensors = batch.inputs.sensors
    return bool(
        np.any(sensors["delay"] != 0)
        or np.any(sensors["attitude_noise"] != 0.0)
        or np.any(sensors["rate_noise"] != 0.0)
    )


def _partitions(batch):
    """The batch's rows grouped by the code they run: ``(constants, rows)`` pairs, where
    ``constants`` are the ``(name, value)`` pairs of the law's integer, enum and
    boolean scalar fields compiled into that group's library.

    A field is compiled in where its value lies within ±:data:`SPECIALISED_RANGE`
    (codes, flags, orders); a larger value is read from its column. The choice
    depends on the run's own values only, so a run runs the same code, and gives
    the same bits, whatever batch or chunk it is in; and a law whose integer field
    varies run by run over a wide range needs at most a few libraries.
    """
    fields = batch.law.layout.fields
    records = np.ascontiguousarray(batch.inputs.law).view(batch.law.layout.dtype).reshape(-1)
    names = [name for name, fmt, shape in fields if fmt in ("?", "i8") and not shape]
    if not names:
        return [((), np.arange(batch.runs))]
    values = np.column_stack([records[name].astype(np.int64) for name in names])
    small = np.abs(values) <= SPECIALISED_RANGE
    keyed = np.where(small, values, SPECIALISED_RANGE + 1)  # every larger value alike
    distinct, group = np.unique(keyed, axis=0, return_inverse=True)
    return [
        (
            tuple(
                (name, int(v))
                for name, v in zip(names, row, strict=True)
                if abs(v) <= SPECIALISED_RANGE
            ),
            np.flatnonzero(group.ravel() == k),
        )
        for k, row in enumerate(distinct)
    ]


#: Integer law fields of at most this magnitude are compiled into the lanes as constants.
SPECIALISED_RANGE = 8


def _key(batch, method, constants=()):
    quaternion = int(batch.inputs.plant["model"][0]) == _QUATERNION
    singular = bool(spec_of_class(batch.law.cls).euler_singular)
    return (
        batch.law,
        batch.reference,
        batch.disturbance,
        quaternion,
        singular,
        method.tableau,
        _sensed(batch),
        bool(batch.inputs.actuator["rotors"][0]),
        constants,
    )


@lru_cache(maxsize=64)
def _library(
    law,
    reference,
    disturbance,
    quaternion,
    singular,
    tableau,
    sensors,
    rotors,
    constants=(),
    floor=False,
):
    from ...export.translate import ExportError
    from .lanes_source import lane_source

    try:
        source = lane_source(
            law, reference, disturbance, quaternion, singular, tableau, sensors, rotors, constants
        )
    except ExportError as exc:
        raise LaneError(f"the law is outside what the lanes translate ({exc})") from None
    return _build(("#define PR_LANES_FLOOR 1\n" if floor else "") + source)


def _machine() -> str:
    """What -march=native depends on: the compiler's version and the CPU's flags."""
    cc = compiler()
    version = _compiler_version(cc)
    cpu = " ".join(sorted(_cpu_flags())) or platform.processor()
    return f"{cc}\n{version}\n{platform.machine()}\n{cpu}"


def library_folder() -> Path:
    """Where built lane libraries are kept (beside the compiled-code cache)."""
    from ..._jit import cache_folder as numba_folder

    return numba_folder().parent / "lanes"


#: How many lane libraries the cache keeps (``PRESCRIBED_LANE_LIBRARIES``, default 64).
MAX_LIBRARIES = int(cap_from_env("PRESCRIBED_LANE_LIBRARIES", 64))
#: A library loaded this recently (s) is never dropped: another process may be loading it.
RECENT_S = 3600.0


def evict_libraries(now: float | None = None) -> list[str]:
    """Drop lane libraries beyond :data:`MAX_LIBRARIES` (least recently used first) and
    those unused for :data:`~prescribed.blocks.cache.MAX_AGE_DAYS` days, never one used
    within :data:`RECENT_S`; returns the file names dropped. Each load touches its file,
    so its modification time is its last use."""
    now = time.time() if now is None else now
    try:
        used = {path: path.stat().st_mtime for path in library_folder().glob("lanes-*.so")}
    except OSError:
        return []
    ranked = sorted(used, key=used.get, reverse=True)
    oldest = now - MAX_AGE_DAYS * 86400
    dropped = [
        path
        for i, path in enumerate(ranked)
        if (i >= MAX_LIBRARIES or used[path] < oldest) and used[path] < now - RECENT_S
    ]
    gone = []
    for path in dropped:
        with contextlib.suppress(OSError):
            if path.stat().st_mtime < now - RECENT_S:  # not loaded meanwhile
                path.unlink()
                gone.append(path.name)
    return gone


def _build(source: str):
    """Compile ``source`` (GCC's flags, else the portable ones) into the cache; load it.

    Each flag set has its own cached file, so a portable build left by a failed GCC
    build does not stand in for GCC's next time. A library that another process evicts
    between finding it and loading it is built again.
    """
    try:
        return _load(_cached_or_built(source))
    except FileNotFoundError:
        return _load(_cached_or_built(source))


def _touched(path: Path) -> bool:
    """Mark ``path`` used now (for :func:`evict_libraries`); whether it exists."""
    try:
        os.utime(path)
    except FileNotFoundError:
        return False
    except OSError:  # a cache this user may read but not write
        return path.exists()
    return True


def _cached_or_built(source: str) -> Path:
    folder = library_folder()
    machine = _machine()
    failure = None  # the first compiler error, GCC's flags'
    for flags in (FLAGS, PORTABLE_FLAGS):
        digest = hashlib.sha256("\0".join((source, *flags, machine)).encode()).hexdigest()[:24]
        so = folder / f"lanes-{digest}.so"
        if _touched(so):
            break
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory(dir=folder) as tmp:
            c_file = Path(tmp) / "lanes.c"
            c_file.write_text(source, encoding="utf-8")
            out = Path(tmp) / "lanes.so"
            try:
                build([c_file], out, flags=flags, strict=False)
            except CompileError as exc:
                lines = exc.diagnostics.splitlines() or [str(exc)]
                failure = failure or next((line for line in lines if "error" in line), lines[0])
                continue
            os.replace(out, so)
            evict_libraries()
            break
    else:
        raise LaneError(f"the C compiler could not build the lanes: {failure}")
    return so


def _load(so: Path):
    try:
        lib = ctypes.CDLL(str(so))
    except OSError as exc:
        if not so.exists():  # evicted by another process since it was found
            raise FileNotFoundError(so) from None
        raise LaneError(f"the lane library could not be loaded: {exc}") from None
    lib.pr_lanes.argtypes = [ctypes.POINTER(_Job), ctypes.c_long, ctypes.c_int]
    lib.pr_lanes.restype = None
    lib.pr_law_steps.argtypes = [
        ctypes.c_long,
        *(ctypes.c_void_p,) * 4,
        ctypes.c_long,
        ctypes.c_void_p,
    ]
    lib.pr_law_steps.restype = ctypes.c_long
    return lib


def _c_records(rows, layout):
    """The per-run records of ``layout`` as the C structs of :func:`.lanes_source.struct`."""
    source = np.ascontiguousarray(rows).view(layout.dtype).reshape(-1)
    target = np.dtype(
        [
            (name, {"?": np.int32, "i8": np.int64}.get(fmt, np.float64), shape)
            for name, fmt, shape in layout.fields
        ]
        or [("unused", np.int8)],
        align=True,
    )
    out = np.zeros(source.shape[0], target)
    for name, _, _ in layout.fields:
        out[name] = source[name]
    return out


def run_lanes(
    batch,
    steps: int,
    method,
    threads: int | None = None,
    floor: bool = False,
    control=None,
    faults=None,
):
    """Run ``batch`` on the lanes for ``steps`` periods of ``method``.

    ``control`` (:data:`prescribed.sim.kernel.Control`) is read at every control instant:
    its ``stop`` set ends the runs still going ``timeout``. ``faults``, (N, 2) floats, gets
    for each run that ended ``law_error`` what its law did (1: wrote outside ``tau``, 2:
    outside its memory; the guard values around both are checked after every call) and when
    (s).

    ``floor=True`` runs the SIMD C floor instead, for benchmarks: the same vectorised
    lane loops without the checks that end a run and without the metrics (statuses
    stay 0 and metrics NaN); what the law, reference, disturbance and plant alone cost.

    Returns
    -------
    metrics : ndarray, shape (N, len(METRIC_NAMES))
    status : ndarray, shape (N,), int64
    final : ndarray, shape (N, 6) or (N, 7)
        The plant state when each run ended: after the last period for a completed run,
        at the gimbal-lock instant, or the state that failed its check for a run stopped
        by one (NaN or inf after a non-finite state; the kernel's last row is the
        instant before).
    """
    from ..metrics import METRIC_NAMES

    if threads is None:
        import numba

        threads = numba.get_num_threads()
    inputs = batch.inputs
    n = batch.runs
    plant, spec, sensors, act = inputs.plant, inputs.spec, inputs.sensors, inputs.actuator
    arrays = {
        "x0": np.ascontiguousarray(inputs.initial, dtype=float),
        "memory": np.ascontiguousarray(inputs.memory, dtype=float),
        "J": np.ascontiguousarray(plant["inertia"].reshape(n, 9), dtype=float),
        "J_inv": np.ascontiguousarray(plant["inertia_inverse"].reshape(n, 9), dtype=float),
        "B": np.ascontiguousarray(inputs.disturbance_input, dtype=float),
        "limit": np.ascontiguousarray(plant["gimbal_limit"], dtype=float),
        "spec": _c_records(spec, METRICS_LAYOUT),
        "law": _c_records(inputs.law, batch.law.layout),
        "ref": _c_records(inputs.reference, batch.reference.layout),
        "dist": _c_records(inputs.disturbance, batch.disturbance.layout),
        "metrics": np.full((n, len(METRIC_NAMES)), np.nan),
        "final": np.full(inputs.initial.shape, np.nan),
        "status": np.zeros(n, dtype=np.int64),
        "delay": np.ascontiguousarray(sensors["delay"], dtype=np.int64),
        "attitude_noise": np.ascontiguousarray(sensors["attitude_noise"], dtype=float),
        "rate_noise": np.ascontiguousarray(sensors["rate_noise"], dtype=float),
        "seeds": np.ascontiguousarray(inputs.seeds, dtype=np.uint64),
        "actuator": _c_records(act, ACTUATOR_LAYOUT),
        "fault": np.zeros((n, 2)),
    }
    stop = np.zeros(1, dtype=np.int64) if control is None else control.stop
    history = int(np.max(sensors["delay"], initial=0)) + 1
    partitions = _partitions(batch)
    for constants, rows in partitions:
        lib = _library(*_key(batch, method, constants), floor)
        part = arrays if len(partitions) == 1 else {k: v[rows] for k, v in arrays.items()}
        job = _Job(
            **{k: v.ctypes.data for k, v in part.items()},
            dt=float(method.dt),
            substeps=int(method.substeps),
            steps=int(steps),
            history=history,
            stop=stop.ctypes.data,
        )
        lib.pr_lanes(ctypes.byref(job), len(rows), int(threads))
        for name in ("metrics", "status", "final", "fault"):
            arrays[name][rows] = part[name]
    if faults is not None:
        faults[:] = arrays["fault"]
    if np.any(arrays["status"] < 0):
        raise MemoryError(f"the lanes could not allocate {history} rows of sensor history")
    return arrays["metrics"], arrays["status"], arrays["final"]


__all__ = [
    "FLAGS",
    "WIDTH",
    "LaneError",
    "LaneFallbackWarning",
    "compiler",
    "evict_libraries",
    "lane_steps",
    "lane_support",
    "lane_target",
    "library_folder",
    "run_lanes",
]


register_backend("lanes", WIDTH, lane_support, run_lanes)
