"""A studio server in a process of its own: started, its first line read, always stopped.

:func:`running_studio` starts ``python -m prescribed studio --port 0`` (the system picks
a free port) or another command that serves the studio, reads the line that gives its
address and token, and, whatever the test did, ends the process and its process group
(the studio's worker) on the way out: SIGTERM, a bounded wait, then SIGKILL.
"""

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO

import pytest

from tests.requirements import have, require

STUDIO = (sys.executable, "-m", "prescribed", "studio", "--port", "0")
START_TIMEOUT = 120.0  # s, for the first line (a fresh clone imports and binds first)
STOP_TIMEOUT = 30.0  # s, for the process to end after a signal


@dataclass
class RunningStudio:
    """A started studio process and what it has printed."""

    process: subprocess.Popen
    folder: Path | None
    lines: list[str] = field(default_factory=list)  # stdout (with stderr, when merged)
    error_lines: list[str] = field(default_factory=list)  # stderr, when kept apart
    readers: list[threading.Thread] = field(default_factory=list)

    @property
    def address(self) -> str:
        """``http://127.0.0.1:PORT/?token=…``, as the first line gives it."""
        return self.lines[0].split("serving ")[1].split()[0]

    @property
    def url(self) -> str:
        """The address without its token: ``http://127.0.0.1:PORT/``."""
        return self.address.partition("?token=")[0]

    @property
    def token(self) -> str:
        return self.address.partition("?token=")[2]

    @property
    def port(self) -> int:
        return int(self.url.rsplit(":", 1)[1].strip("/"))

    def terminate(self, timeout: float = STOP_TIMEOUT) -> tuple[int, float]:
        """Send SIGTERM to the studio alone and wait for it.

        Returns
        -------
        tuple[int, float]
            Its exit status and the seconds from the signal to its end; what it printed is
            then all in :attr:`lines` and :attr:`error_lines`.

        Raises
        ------
        subprocess.TimeoutExpired
            If it has not ended ``timeout`` seconds after the signal.
        """
        started = time.monotonic()
        self.process.send_signal(signal.SIGTERM)
        code = self.process.wait(timeout=timeout)
        stopped = time.monotonic() - started
        self.join_readers(timeout)
        return code, stopped

    def join_readers(self, timeout: float = STOP_TIMEOUT) -> None:
        """Wait (at most ``timeout`` seconds each) until the output has been read to its end."""
        for reader in self.readers:
            reader.join(timeout)


def _read_into(stream: IO[str], lines: list[str], first: threading.Event) -> threading.Thread:
    def read() -> None:
        for line in stream:
            lines.append(line)
            first.set()
        first.set()  # closed before any line: the process has ended

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    return reader


def _signal_group(process: subprocess.Popen, signum: int) -> None:
    try:
        os.killpg(process.pid, signum)  # the process leads its own group (start_new_session)
    except ProcessLookupError:
        pass  # no process of the group is left


def _end(studio: RunningStudio, timeout: float) -> None:
    """End the studio and every process of its group, waiting at most ``timeout`` s a step."""
    process = studio.process
    if process.poll() is None:
        _signal_group(process, signal.SIGTERM)
        try:
            process.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            pass
    _signal_group(process, signal.SIGKILL)  # what is left of the group, the leader first
    try:
        process.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        pass
    studio.join_readers(timeout)
    for stream, reader in zip((process.stdout, process.stderr), studio.readers, strict=False):
        if stream is not None and not reader.is_alive():
            stream.close()


@contextmanager
def running_studio(
    *options: str,
    folder: Path | None = None,
    command: Sequence[str] = STUDIO,
    merge_stderr: bool = True,
    start_timeout: float = START_TIMEOUT,
    stop_timeout: float = STOP_TIMEOUT,
) -> Iterator[RunningStudio]:
    """Start a studio, wait for its ``serving http://…`` line and yield it; end it on exit.

    Parameters
    ----------
    *options
        Arguments after ``command`` (a scenario, ``--host …``).
    folder
        The working directory of the process, the folder ``prescribed studio`` serves;
        ``None`` keeps this one.
    command
        What starts the studio; by default ``python -m prescribed studio --port 0``.
    merge_stderr
        Read stderr with stdout into :attr:`RunningStudio.lines`; else into
        :attr:`RunningStudio.error_lines`.
    start_timeout, stop_timeout
        Seconds to wait for the first line, and for the process to end at each step on exit.

    The test fails, with what the process printed, if the first line does not come or does
    not give the address; it is skipped (or fails under ``CI``) without the studio extra.
    """
    require(
        have("starlette", "uvicorn"),
        'the studio extra is not installed: pip install -e ".[studio]"',
    )
    process = subprocess.Popen(
        [*command, *options],
        cwd=folder,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT if merge_stderr else subprocess.PIPE,
        text=True,
        start_new_session=True,  # its own process group, which the exit ends as a whole
    )
    studio = RunningStudio(process, folder)
    try:
        first = threading.Event()
        assert process.stdout is not None  # a pipe, as asked
        studio.readers.append(_read_into(process.stdout, studio.lines, first))
        if process.stderr is not None:
            studio.readers.append(_read_into(process.stderr, studio.error_lines, threading.Event()))
        if (
            not first.wait(start_timeout)
            or not studio.lines
            or ("serving http://" not in studio.lines[0])
        ):
            pytest.fail(f"the studio did not start: {''.join(studio.lines + studio.error_lines)}")
        yield studio
    finally:
        _end(studio, stop_timeout)
