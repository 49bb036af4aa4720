"""Small text helpers shared by the reports: number cells and progress lines."""

from __future__ import annotations

import math
import sys


def format_value(v, spec: str | None = ".3g") -> str:
    """A table cell: ``str(v)`` without a spec, "—" for None or NaN, else ``format(v, spec)``."""
    if spec is None:
        return str(v)
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    return format(v, spec)


def progress(i: int, total: int, label: str) -> None:
    """One ``[ i/total] label`` line on standard error."""
    print(f"[{i:2d}/{total}] {label}", file=sys.stderr, flush=True)
