"""Atomic file output: a temporary file in the same folder, then a rename."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path


def _file_mode() -> int:
    """The mode an ordinary new file gets under the process umask (mkstemp uses 0600)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


_MODE = _file_mode()


def atomic_write_bytes(path, data: bytes) -> None:
    """Write ``data`` to ``path`` so that readers see the old file or the new one, never part."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, _MODE)
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
    """Save a Matplotlib figure atomically; the format follows the file suffix."""
    import io

    buffer = io.BytesIO()
    fig.savefig(buffer, format=Path(path).suffix.lstrip("."), dpi=150, bbox_inches="tight")
    atomic_write_bytes(path, buffer.getvalue())
