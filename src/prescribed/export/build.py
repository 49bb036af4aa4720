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
    """The C compiler refused a file; the message holds its diagnostics."""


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
        raise CompileError(f"{' '.join(command)} failed:\n{done.stderr[-4000:]}")
    return Path(output)


def sample_driver(prefix: str, memory_size: int) -> str:
    """C source of ``pr_samples``: the law stepped over n samples, memory carried along.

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
