"""Output folders: which command wrote a folder, and claiming one before writing into it.

Every command that writes takes its output folder's lock first, before any
simulation (:func:`claim_folder`): a second writer into the same folder is refused
naming the holder's pid, an empty name and a path that is a file are refused, a
folder that holds another command's output is refused unless overwriting is asked
for, and the temporaries of an earlier killed write are removed.
"""

from __future__ import annotations

from pathlib import Path

from .files import FolderBusyError, FolderLock, remove_stale_temporaries

#: Files that mark a folder as the output of each command (at its top level).
OUTPUT_MARKERS = {
    "run": ("metrics.json", "result.npz", "trajectory.csv"),
    "compare": ("comparison.md", "rates.md"),
    "sweep": ("runs.parquet", "sweep.json", "certificate.md"),
    "bench": ("leaderboard.md", "leaderboard.json", "leaderboard.html"),
    "tune": ("tuning.parquet", "best.toml"),
    "reproduce": ("summary.md", "summary.json"),
    "large-angles": ("large_angles.md", "large_angles.json"),
    "export": ("main.c",),
}


class OutputFolderError(ValueError):
    """An output folder that cannot be written; the message names it and says why."""


def other_output(path: Path, command: str):
    """``(command, file)`` of another command's output found in ``path``, or None."""
    for other, markers in OUTPUT_MARKERS.items():
        if other == command:
            continue
        for name in markers:
            if (path / name).is_file() and name not in OUTPUT_MARKERS[command]:
                return other, name
    return None


def claim_folder(out, command: str | None = None, overwrite: bool = False) -> FolderLock:
    """Check ``out``, create it, take its lock and clear stale temporaries.

    Parameters
    ----------
    out : str or Path
        The output folder (``--out``).
    command : str, optional
        The command about to write (a key of :data:`OUTPUT_MARKERS`): a folder holding
        another command's output is refused unless ``overwrite``.
    overwrite : bool

    Returns
    -------
    FolderLock
        Held until released (use it as a context manager).

    Raises
    ------
    OutputFolderError
        With a one-line message that begins ``--out <out>:``.
    """
    if not str(out):
        raise OutputFolderError("--out: must name a folder, got an empty string")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise OutputFolderError(f"--out {out}: is a file, not a folder; choose another --out")
    found = other_output(path, command) if command and path.is_dir() else None
    if found and not overwrite:
        raise OutputFolderError(
            f"--out {out}: holds the output of `prescribed {found[0]}` "
            f"({found[1]}); choose another --out or pass --overwrite"
        )
    try:
        lock = FolderLock(path)
    except FolderBusyError as exc:
        raise OutputFolderError(f"--out {out}: {exc}") from None
    except OSError as exc:
        raise OutputFolderError(f"--out {out}: {exc.strerror or exc}") from None
    remove_stale_temporaries(path)
    return lock


__all__ = ["OUTPUT_MARKERS", "OutputFolderError", "claim_folder", "other_output"]
