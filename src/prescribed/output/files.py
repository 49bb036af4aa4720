"""Output files and folders, and the capped read of an input file.

Atomic files: a temporary file in the same folder, then a rename. Folders: an
exclusive lock held by the one process writing into a folder
(:class:`FolderLock`), and removal of the temporaries a killed write left
behind (:func:`remove_stale_temporaries`). Inputs (a scenario, a trajectory's
CSV file) are read with :func:`read_capped`: a regular file only, of bounded size.
"""

from __future__ import annotations

import contextlib
import os
import re
import stat
import tempfile
from pathlib import Path

from ..errors import ScenarioError


def _file_mode() -> int:
    """The mode an ordinary new file gets under the process umask (mkstemp uses 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_MODE = _file_mode()


@contextlib.contextmanager
def atomic_open(path):
    """A binary file handle whose contents replace ``path`` when the block ends without error.

    The data go to a temporary file beside ``path`` (``.NAME.xxxxxxxx.tmp``),
    which is flushed to disk and renamed over ``path``; on an exception it is
    removed. So a writer can stream a large file without holding it in memory,
    and readers still see the old file or the new one, never part.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, _MODE)
        with os.fdopen(fd, "wb") as handle:
            yield handle
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


@contextlib.contextmanager
def atomic_files(folder, names):
    """Handles for several files of ``folder`` that appear together: ``{name: handle}``.

    Every file is written in full to its temporary first; only when the block
    ends without error are they renamed into place, one right after the other.
    A kill while writing leaves the old files and temporaries (which
    :func:`remove_stale_temporaries` clears), never new files beside old ones.
    """
    folder = Path(folder)
    opened = {}
    try:
        for name in names:
            fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{name}.", suffix=".tmp")
            os.fchmod(fd, _MODE)
            opened[name] = (tmp, os.fdopen(fd, "wb"))
        yield {name: handle for name, (_, handle) in opened.items()}
        for _, handle in opened.values():
            handle.flush()
            os.fsync(handle.fileno())
            handle.close()
        for name, (tmp, _) in opened.items():
            os.replace(tmp, folder / name)
    except BaseException:
        for tmp, handle in opened.values():
            handle.close()
            Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the new one, never part."""
    with atomic_open(path) as handle:
        handle.write(data)


def atomic_write_text(path, text: str) -> None:
    """Text version of :func:`atomic_write_bytes` (UTF-8)."""
    atomic_write_bytes(path, text.encode("utf-8"))


def save_figure(fig, base) -> None:
    """Save ``fig`` as ``base``.png and ``base``.pdf (atomically), then close it."""
    import matplotlib.pyplot as plt

    base = Path(base)
    for suffix in (".png", ".pdf"):
        atomic_savefig(fig, base.with_name(base.name + suffix))
    plt.close(fig)


def atomic_savefig(fig, path) -> None:
    """Save a Matplotlib figure atomically; the format follows the file suffix.

    Every figure of the package is laid out by Matplotlib's constrained layout or by
    fixed margins, so no tight bounding box is computed (it would draw it once more).
    """
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format=Path(path).suffix.lstrip("."), dpi=150)
    atomic_write_bytes(path, buffer.getvalue())


LOCK_NAME = ".prescribed.lock"


class FolderBusyError(OSError):
    """The output folder is locked by another process (``pid`` is None when unknown)."""

    def __init__(self, folder: Path, pid: int | None):
        holder = f"pid {pid}" if pid is not None else "pid unknown"
        super().__init__(
            f"{folder} is in use by another prescribed process ({holder}); "
            "wait for it to finish or choose another --out"
        )
        self.folder = folder
        self.pid = pid


def _read_pid(fd: int) -> int | None:
    try:
        text = os.pread(fd, 64, 0).decode("ascii", "replace").strip()
    except OSError:
        return None
    return int(text) if text.isdigit() else None


class FolderLock:
    """An exclusive OS-level lock on an output folder, held until :meth:`release`.

    ``fcntl.flock`` on ``DIR/.prescribed.lock`` (created if needed), taken
    without blocking: a second process asking for the same folder gets
    :class:`FolderBusyError` with the holder's pid, which the holder writes into the
    lock file. The operating system drops the lock when the holder exits or is
    killed, so a stale lock file never blocks a later run. The file itself is
    left in place (removing it would let two processes lock different files).
    """

    def __init__(self, folder):
        import fcntl

        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        path = self.folder / LOCK_NAME
        self._fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, _MODE)
        try:
            fcntl.flock(self._fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            pid = None
            for _ in range(20):  # the holder writes its pid right after locking
                pid = _read_pid(self._fd)
                if pid is not None:
                    break
                import time

                time.sleep(0.01)
            os.close(self._fd)
            self._fd = None
            raise FolderBusyError(self.folder, pid) from None
        except BaseException:
            os.close(self._fd)
            self._fd = None
            raise
        os.ftruncate(self._fd, 0)
        os.pwrite(self._fd, f"{os.getpid()}\n".encode("ascii"), 0)

    def release(self) -> None:
        """Drop the lock (closing the descriptor releases it)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.release()


# what tempfile.mkstemp(prefix=".NAME.", suffix=".tmp") creates in atomic_write_bytes
_TEMPORARY = re.compile(r"\..+\.[a-z0-9_]{8}\.tmp")


def is_temporary_name(name: str) -> bool:
    """Whether ``name`` is that of an :func:`atomic_write_bytes` temporary."""
    return _TEMPORARY.fullmatch(name) is not None


def remove_stale_temporaries(folder, depth: int = 2) -> list[Path]:
    """Remove the temporaries of atomic writes that were killed before their rename.

    Looks in ``folder`` and its subfolders down to ``depth`` levels (symbolic
    links are not followed) for files named like the temporaries of
    :func:`atomic_write_bytes` (``.NAME.xxxxxxxx.tmp``) and removes them; other
    files are left alone. Call it only while holding the folder's
    :class:`FolderLock`, so that no live writer's temporary is taken. Returns
    the paths removed.
    """
    removed = []
    pending = [(Path(folder), 0)]
    while pending:
        here, level = pending.pop()
        try:
            entries = list(os.scandir(here))
        except OSError:
            continue
        for entry in entries:
            try:
                if entry.is_dir(follow_symlinks=False):
                    if level < depth:
                        pending.append((Path(entry.path), level + 1))
                elif entry.is_file(follow_symlinks=False) and is_temporary_name(entry.name):
                    os.unlink(entry.path)
                    removed.append(Path(entry.path))
            except OSError:
                continue
    return removed


_KINDS = {
    stat.S_IFDIR: "a directory",
    stat.S_IFIFO: "a FIFO (named pipe)",
    stat.S_IFCHR: "a character device",
    stat.S_IFBLK: "a block device",
    stat.S_IFSOCK: "a socket",
}


def _not_regular(path: Path, mode: int) -> ScenarioError:
    kind = _KINDS.get(stat.S_IFMT(mode), "not a regular file")
    return ScenarioError("", f"cannot read {path}: {kind}, not a regular file")


def read_capped(path, limit: int, hint: str = "--max-input MiB raises it") -> bytes:
    """The bytes of the regular file ``path``, refusing one larger than ``limit`` bytes.

    A directory, FIFO, socket or device is refused after an ``os.stat``, and the
    file is opened non-blocking and checked again, so nothing can block or
    stream for ever; one byte over ``limit`` is enough to refuse a file.

    Raises
    ------
    ScenarioError
        With an empty field and a one-line message (``hint`` says how to raise the
        limit).
    """
    path = Path(path)
    try:
        before = os.stat(path)
    except FileNotFoundError:
        raise ScenarioError("", f"no such file: {path}") from None
    except OSError as exc:
        raise ScenarioError("", f"cannot read {path}: {exc.strerror}") from None
    if not stat.S_ISREG(before.st_mode):
        raise _not_regular(path, before.st_mode)
    if before.st_size > limit:
        raise _too_large(path, limit, hint)
    try:  # non-blocking: a FIFO swapped in after the stat cannot hang the open
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | os.O_CLOEXEC)
    except OSError as exc:
        raise ScenarioError("", f"cannot read {path}: {exc.strerror}") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            raise _not_regular(path, mode)
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, limit + 1 - size)
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
    except OSError as exc:
        raise ScenarioError("", f"cannot read {path}: {exc.strerror}") from None
    finally:
        os.close(fd)
    if size > limit:
        raise _too_large(path, limit, hint)
    return b"".join(chunks)


def _too_large(path: Path, limit: int, hint: str) -> ScenarioError:
    return ScenarioError(
        "", f"{path} is larger than the {limit} byte limit on input files ({hint})"
    )
