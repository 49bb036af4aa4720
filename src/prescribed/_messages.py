"""Messages for people: one line of plain text out of a compiler's or library's report."""

from __future__ import annotations

import re
import traceback

#: ANSI escape sequences (colours, bold).
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]|\x1b[@-_]")
#: Control characters but the newline.
_CONTROL = re.compile(r"[\x00-\x09\x0b-\x1f\x7f]")

#: Lines of a Numba report that say where it was, not what went wrong.
_NOISE = (
    "Failed in ",
    "During:",
    "File ",
    "<source elided>",
    "^",
    "- Of which",
    "There are ",
    "Traceback",
    "Please",
    "For more information",
    "Enable logging",
    "Overload of function",
    "With argument",
    "No match",
    "*",
)

_WHERE = re.compile(r'File "([^"]+)", line (\d+)')


def plain(text: str) -> str:
    """``text`` without ANSI escape sequences or control characters (newlines kept)."""
    return _CONTROL.sub(" ", _ANSI.sub("", text))


def one_line(text: str, limit: int = 300) -> str:
    """``text`` as one line of plain text of at most ``limit`` characters."""
    flat = " ".join(plain(text).split())
    return flat if len(flat) <= limit else flat[: limit - 1] + "…"


def numba_reason(error: BaseException | str, limit: int = 300) -> str:
    """Numba's reason for refusing a function, as one line of plain text.

    The informative line of the report (not its pipeline banner), with the
    signature that failed when the line announces one, and the user's file and
    line where the report names one outside the package's generated entries.
    A ``KeyError`` raised while typing a record names the missing field.
    """
    if isinstance(error, KeyError):
        frames = traceback.extract_tb(error.__traceback__)
        if any(f.name == "typeof" and f.filename.endswith("npytypes.py") for f in frames):
            return one_line(f"the parameters have no field {error.args[0]!r}", limit)
        return one_line(f"KeyError: {error}", limit)
    text = plain(str(error))
    lines = [line.strip().lstrip(">").strip() for line in text.splitlines()]
    informative = [line for line in lines if line and not line.startswith(_NOISE)]
    if not informative:
        return one_line(text, limit) or "unknown reason"
    reason = informative[0]
    if reason.endswith(":") and len(informative) > 1:  # "... found for signature:" and its line
        reason = f"{reason} {informative[1]}"
    for path, line in _WHERE.findall(text):
        if "_prescribed_entry_" not in path:
            reason = f"{reason} ({path}:{line})"
            break
    return one_line(reason, limit)


__all__ = ["numba_reason", "one_line", "plain"]
