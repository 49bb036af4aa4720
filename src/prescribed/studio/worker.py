"""The studio's simulations in a separate process, stopped at a wall-clock limit.

The server never imports a user's law: the worker process does, runs one
job at a time and answers through a pipe. A job that outlives its limit (a
law that never returns, a Monte-Carlo too large for the machine) or grows
past :data:`HARD_WORKER_BYTES` is ended by killing the process; the next job
starts a fresh one (always from the same thread: the worker dies with the
studio's process, not with a thread that started it). So does a change of the
laws' source files (the page then runs the edited law), and a worker grown
beyond :data:`MAX_WORKER_BYTES` (compiled loops of many array shapes) is
replaced after its job.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
import traceback
from concurrent.futures import ThreadPoolExecutor
from multiprocessing.connection import Connection

from ..errors import ScenarioError
from .documents import PageError

#: Resident memory past which the worker is replaced after its job, bytes.
MAX_WORKER_BYTES = 1536 << 20
#: Resident memory past which a job is stopped at once, bytes.
HARD_WORKER_BYTES = 3072 << 20
#: How often a waiting request looks whether the studio is stopping, s.
POLL = 0.1


class TimedOutError(Exception):
    """The job ran past its wall-clock limit; the worker was stopped."""


class OverMemoryError(Exception):
    """The job's process grew past the hard memory limit; the worker was stopped."""


class StoppedError(Exception):
    """The studio is stopping (or the worker died) before the job answered."""


class JobFailedError(Exception):
    """The job raised something other than a scenario error (a law's bug, say)."""


def _die_with_parent() -> None:
    try:  # Linux: SIGKILL when the studio's process ends, whatever it is doing
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def main(fd: int) -> None:
    """The worker process: read the served files from the connection ``fd``, then serve jobs."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C reaches the studio, which ends this
    _die_with_parent()
    conn = Connection(fd)
    path, served, folder = conn.recv()
    sys.path[:] = path
    _serve(conn, served, folder)


def _serve(conn, served, folder) -> None:
    """The worker's loop: run each ``(job, state)`` received, send back its outcome."""
    from . import jobs

    while True:
        try:
            name, state = conn.recv()
        except (EOFError, OSError):
            return
        try:
            reply = ("ok", getattr(jobs, name)(state, served, folder))
        except PageError as exc:
            reply = ("page", exc.field, exc.message, exc.controller, exc.line)
        except ScenarioError as exc:
            reply = ("page", exc.field, exc.message, None, None)
        except Exception as exc:  # reported, and the worker goes on
            reply = ("failed", f"{type(exc).__name__}: {exc}", traceback.format_exc())
        try:
            conn.send(reply)
        except (OSError, ValueError):
            return


def _resident_bytes(pid: int) -> int:
    try:
        with open(f"/proc/{pid}/statm") as handle:
            return int(handle.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


class Worker:
    """One worker process at a time, started on demand; :meth:`call` runs a job in it.

    Calls must not overlap (the app holds a lock around them).
    """

    def __init__(
        self,
        served: dict,
        folder,
        max_bytes: int = MAX_WORKER_BYTES,
        hard_bytes: int = HARD_WORKER_BYTES,
    ):
        self.served, self.folder = served, folder
        self.max_bytes, self.hard_bytes = max_bytes, hard_bytes
        self.process = self.conn = None
        self.generation = None
        self.stopping = threading.Event()
        # Linux sends the parent-death signal when the *thread* that started the process
        # ends: start every worker from this one thread, which lives as long as the Worker.
        self._starter = ThreadPoolExecutor(max_workers=1, thread_name_prefix="studio-worker")

    def _start(self, generation) -> None:
        ours, theirs = socket.socketpair()
        code = f"from prescribed.studio.worker import main; main({theirs.fileno()})"
        try:
            process = self._starter.submit(
                subprocess.Popen,
                [sys.executable, "-c", code],
                pass_fds=[theirs.fileno()],
                stdin=subprocess.DEVNULL,
            ).result()
        finally:
            theirs.close()
        conn = Connection(ours.detach())
        conn.send((sys.path, self.served, self.folder))
        self.process, self.conn, self.generation = process, conn, generation

    def end(self) -> None:
        """Kill the worker process now, if there is one."""
        process, conn = self.process, self.conn
        self.process = self.conn = None
        if process is not None:
            process.kill()
            process.wait(2)
        if conn is not None:
            conn.close()

    def close(self) -> None:
        """Stop for good: kill the worker; waiting and later calls raise :class:`StoppedError`."""
        self.stopping.set()
        self._starter.shutdown(wait=False)
        process = self.process
        if process is not None:
            process.kill()
            try:
                process.wait(2)  # reaped, so no process outlives the studio
            except subprocess.TimeoutExpired:
                pass

    def call(self, name: str, state: dict, limit: float, generation=None):
        """The outcome of job ``name`` (a function of :mod:`.jobs`) on ``state``.

        ``generation`` (the laws' sources) differing from the running worker's
        starts a fresh worker first.

        Raises
        ------
        PageError
            What the job raised for invalid input.
        TimedOutError, OverMemoryError, StoppedError, JobFailedError
        """
        if self.stopping.is_set():
            raise StoppedError("the studio is stopping")
        if self.process is not None and (
            generation != self.generation or self.process.poll() is not None
        ):
            self.end()
        if self.process is None:
            self._start(generation)
        conn = self.conn
        try:
            conn.send((name, state))
            deadline = time.monotonic() + limit
            while not conn.poll(POLL):
                if self.stopping.is_set():
                    raise StoppedError("the studio is stopping")
                if time.monotonic() > deadline:
                    self.end()
                    raise TimedOutError(f"stopped after {limit:g} s")
                if _resident_bytes(self.process.pid) > self.hard_bytes:
                    self.end()
                    raise OverMemoryError(f"stopped past {self.hard_bytes >> 20} MiB of memory")
            reply = conn.recv()
        except (EOFError, OSError) as exc:
            self.end()
            raise StoppedError(
                "the simulation process ended"
                if not self.stopping.is_set()
                else "the studio is stopping"
            ) from exc
        if _resident_bytes(self.process.pid) > self.max_bytes:
            self.end()
        if reply[0] == "ok":
            return reply[1]
        if reply[0] == "page":
            _, field, message, controller, line = reply
            raise PageError(field, message, controller, line)
        raise JobFailedError(reply[1])
