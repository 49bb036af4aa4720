"""Compile exported C with the system compiler (for checks and benchmarks).

``cc`` (or ``$CC``) builds shared libraries that ``ctypes`` loads; the flags are
the strict ones every exported file must pass in both precisions.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

#: The warnings every exported file is clean under.
STRICT = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic")


class CompileError(RuntimeError):
    """The C compiler refused a file; the message holds its diagnostics (the last 4,000
    characters), ``diagnostics`` all of them."""

    def __init__(self, message: str, diagnostics: str = ""):
        super().__init__(message)
        self.diagnostics = diagnostics


def compiler() -> str | None:
    """The C compiler's path (``$CC``, else ``cc``), or None when there is none."""
    return shutil.which(os.environ.get("CC") or "cc")


def build(
    sources,
    output,
    *,
    real: str = "double",
    shared: bool = True,
    flags=("-O2",),
    strict: bool = True,
) -> Path:
    """Compile ``sources`` into ``output`` (a shared library, or a program); returns its path."""
    cc = compiler()
    if cc is None:
        raise CompileError("no C compiler: install one (cc, e.g. gcc) or set CC")
    command = [
        cc,
        *(STRICT if strict else ()),
        *flags,
        f"-DPRESCRIBED_REAL={real}",
        *(("-shared", "-fPIC") if shared else ()),
        *map(str, sources),
        "-o",
        str(output),
        "-lm",
    ]
    done = subprocess.run(command, capture_output=True, text=True)
    if done.returncode != 0:
        raise CompileError(f"{' '.join(command)} failed:\n{done.stderr[-4000:]}", done.stderr)
    return Path(output)
