"""Faults as statuses: a law's exception or stray write, a wall-clock limit, an interrupt.

The loop ends a run ``law_error`` when its law raises or writes outside ``tau``
or its memory (guard values around both are checked after every call, see
:mod:`.kernel`), and ``timeout`` when it is told to stop. :func:`fault_messages`
turns what the loop recorded into one line per run. :func:`run_stoppable`
runs a batch on a worker thread so that the calling thread stays responsive:
Ctrl-C (or the limit set by :func:`time_limit`) tells the loop to stop, and every
run still going ends ``timeout`` at its next control instant.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from .kernel import FAULT_FIELDS, FAULT_MEMORY, FAULT_RAISED, FAULT_TAU, Control
from .result import Status

#: Seconds a stopped batch is given to return before it is abandoned.
GRACE_SECONDS = 0.5

_STATE_LOCK = threading.Lock()
_ACTIVE: set[int] = set()  # ids of the running batches' stop flags
_FLAGS: dict[int, np.ndarray] = {}
_LIMIT: dict[str, object] = {"deadline": None, "seconds": None, "raise_": False}
_STARTS = {name: sum(w for _, w in FAULT_FIELDS[:i]) for i, (name, _) in enumerate(FAULT_FIELDS)}


class AbandonedError(RuntimeError):
    """A batch told to stop did not return (a law that never returns): its thread is left
    running, so the process should exit."""


class TimeLimitError(RuntimeError):
    """The limit of ``time_limit(..., raise_on_stop=True)`` stopped a batch."""


@contextlib.contextmanager
def time_limit(seconds: float | None, raise_on_stop: bool = False) -> Iterator[None]:
    """Give every batch run inside the block a wall-clock limit of ``seconds`` from now
    (process-wide: one limit at a time, as a command sets it).

    Runs still going when it passes end with status ``timeout``; batches started after it
    end all their runs so at once. ``None``: no limit. With ``raise_on_stop`` a batch the
    limit stopped raises :class:`TimeLimitError` instead of returning (a sweep then
    writes no chunk of timed-out runs, and ``--resume`` computes them).
    """
    if seconds is not None and not (np.isfinite(seconds) and seconds > 0):
        raise ValueError(f"the time limit must be finite and > 0 s, got {seconds!r}")
    before = dict(_LIMIT)
    _LIMIT.update(
        deadline=None if seconds is None else time.monotonic() + seconds,
        seconds=seconds,
        raise_=raise_on_stop,
    )
    try:
        yield
    finally:
        _LIMIT.update(before)


def limit_passed() -> bool:
    """Whether the limit of :func:`time_limit` has passed."""
    deadline = _LIMIT["deadline"]
    return deadline is not None and time.monotonic() >= deadline


def stop_all() -> int:
    """Tell every running batch to stop (their unfinished runs end ``timeout``); returns how
    many were running."""
    with _STATE_LOCK:
        for flag in _FLAGS.values():
            flag[0] = 1
        return len(_FLAGS)


def wait_stopped(seconds: float = GRACE_SECONDS) -> bool:
    """Wait up to ``seconds`` for the running batches to return; whether they all did."""
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        with _STATE_LOCK:
            if not _FLAGS:
                return True
        time.sleep(0.01)
    with _STATE_LOCK:
        return not _FLAGS


def run_stoppable(
    run: Callable[[Control], Any], prepare: Callable[[Control], object] | None = None
) -> Any:
    """``run(control)`` on a worker thread, watched from this one; returns its result.

    The loop reads ``control.stop`` at every control instant. It is set when the
    limit of :func:`time_limit` passes and when this thread is interrupted (Ctrl-C:
    the KeyboardInterrupt is raised again once the batch has returned). A batch that
    does not return within :data:`GRACE_SECONDS` of being told raises
    :class:`AbandonedError`; for the limit, counted from the end of ``prepare(control)``
    (compiling the loop, which cannot be stopped and may take minutes the first time).
    """
    import numba

    control = Control(np.zeros(1, dtype=np.int64))
    if limit_passed():
        control.stop[0] = 1
    threads = numba.get_num_threads()
    outcome: dict[str, object] = {}
    ready = threading.Event()

    def work():
        numba.set_num_threads(threads)
        try:
            if prepare is not None:
                prepare(control)
            ready.set()
            outcome["value"] = run(control)
        except BaseException as exc:  # raised again on the calling thread
            outcome["error"] = exc
        finally:
            with _STATE_LOCK:
                _FLAGS.pop(id(control), None)

    with _STATE_LOCK:
        _FLAGS[id(control)] = control.stop
    worker = threading.Thread(target=work, name="prescribed-batch", daemon=True)
    worker.start()
    interrupted = None
    stopped_at = None
    while worker.is_alive():
        try:
            worker.join(0.05)
            if stopped_at is None and (interrupted is not None or limit_passed()):
                control.stop[0] = 1
                stopped_at = time.monotonic()
            if stopped_at is not None and interrupted is None and not ready.is_set():
                stopped_at = time.monotonic()  # the limit: the grace starts once the loop runs
            if stopped_at is not None and time.monotonic() - stopped_at > GRACE_SECONDS:
                why = "was interrupted" if interrupted is not None else "passed its time limit"
                raise AbandonedError(
                    f"the law did not return within {GRACE_SECONDS:g} s after the batch {why}"
                )
        except KeyboardInterrupt as exc:  # wherever it lands in the loop: stop, wait, re-raise
            interrupted = exc
            control.stop[0] = 1
            stopped_at = stopped_at or time.monotonic()
    if interrupted is not None:
        raise interrupted
    if "error" in outcome:
        raise outcome["error"]
    if control.stop[0] != 0 and _LIMIT["raise_"] and limit_passed():
        raise TimeLimitError(f"stopped at the wall-clock limit of {_LIMIT['seconds']:g} s")
    return outcome.get("value")


def fault_messages(batch, outputs, memory: np.ndarray) -> dict[int, str]:
    """One line per run that ended ``law_error`` or ``timeout``: run index → message.

    ``outputs`` are the loop's (their ``fault`` rows, see :data:`.kernel.FAULT_FIELDS`),
    ``memory`` the runs' memories as the loop left them. A compiled law's exception
    is not carried out of compiled code: its message is that of calling the law again,
    from Python, on the inputs it failed on.
    """
    status = outputs.status
    messages: dict[int, str] = {}
    timed_out = np.flatnonzero(status == int(Status.TIMEOUT))
    seconds = _LIMIT["seconds"]
    limit = f"the wall-clock limit of {seconds:g} s" if seconds else "an interrupt"
    for i in timed_out:
        messages[int(i)] = f"stopped by {limit}"
    failed = np.flatnonzero(status == int(Status.LAW_ERROR))
    if failed.size == 0:
        return messages
    law = batch.law
    name = f"{law.cls.__name__}.torque"
    python_errors = list(law.errors) if law.python else []
    law.errors.clear()
    for k, i in enumerate(failed):
        fault = outputs.fault[i] if outputs.fault is not None else np.zeros(18)
        kind, t = int(fault[0]), float(fault[1])
        known = np.isfinite(fault[2])  # the lanes know no index
        if kind == FAULT_TAU:
            where = f"tau[{int(fault[2])}], " if known else ""
            text = f"{name} wrote {where}outside tau[0:3]"
        elif kind == FAULT_MEMORY:
            where = f"memory[{int(fault[2])}], " if known else ""
            text = (
                f"{name} wrote {where}outside its memory of {law.memory_size} floats: "
                "declare memory_size in @law"
            )
        elif kind == FAULT_RAISED and law.python and k < len(python_errors):
            text = f"{name} raised {_one_line(python_errors[k])}"
        elif kind == FAULT_RAISED:
            text = f"{name} raised {_raised_again(batch, i, fault, memory[i])}"
        else:  # a loop that reports no detail (the lanes)
            text = f"{name} failed"
        messages[int(i)] = f"{text} at t = {t:g} s"
    return messages


def _one_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {lines[0]}" if lines else type(exc).__name__


def _raised_again(batch, i: int, fault: np.ndarray, memory: np.ndarray) -> str:
    """The exception the law raises when called from Python on run ``i``'s failing inputs."""
    from ..control.law import law_exception

    law = batch.law
    x = fault[_STARTS["x"] : _STARTS["x"] + 6]
    ref = fault[_STARTS["ref"] : _STARTS["ref"] + 9]
    exc = law_exception(law, float(fault[1]), x, ref, batch.inputs.law[i], memory)
    if exc is None:
        return "an exception (not raised again from Python, with the memory as it was left)"
    if isinstance(exc, IndexError):  # a user's law is compiled with bounds checks
        return (
            f"{_one_line(exc)} (an index outside x[0:6], ref[0:9], tau[0:3] or its memory "
            f"of {law.memory_size} floats)"
        )
    return _one_line(exc)


__all__ = [
    "AbandonedError",
    "TimeLimitError",
    "fault_messages",
    "limit_passed",
    "run_stoppable",
    "stop_all",
    "time_limit",
    "wait_stopped",
]
