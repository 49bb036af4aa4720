"""Reading a scenario or sweep file into a TOML document, with one-line errors.

Hostile input is refused before it can cost much:

- only a regular file is read: a directory, a FIFO, a socket or a device such
  as ``/dev/zero`` is refused after an ``os.stat``, and the file is opened
  non-blocking and checked again, so nothing can block or stream for ever;
- at most :data:`MAX_DOCUMENT_BYTES` (1 MiB) are read: one byte more is
  enough to refuse a larger file;
- arrays and inline tables may nest at most :data:`MAX_NESTING` (64) deep.
  The text is scanned for ``[`` and ``{`` outside strings and comments before
  :mod:`tomllib` parses it (its parser recurses once per level), and the parsed
  document is checked again without recursion, which also covers long dotted
  keys and table headers such as ``[scenario.a.a.a…]``.

A scenario needs a few hundred bytes and three levels, so both limits are far
above any real file.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

from ..errors import ScenarioError
from ..output.files import read_capped

MAX_DOCUMENT_BYTES = 1 << 20
"""Largest scenario or sweep file read, in bytes (1 MiB)."""

MAX_NESTING = 64
"""Deepest nesting of arrays, inline tables and tables in a document."""

# strings and comments are skipped whole; the single brackets are what counts
_TOKENS = re.compile(
    r'"""(?:[^\\]|\\.)*?"""{1,3}'  # multi-line basic string
    r"|'''.*?'''{1,3}"  # multi-line literal string
    r'|"(?:[^"\\\n]|\\.)*"'  # basic string
    r"|'[^'\n]*'"  # literal string
    r"|#[^\n]*"  # comment
    r"|[\[\]{}]",
    re.DOTALL,
)


def _check_text_nesting(text: str, limit: int) -> None:
    """Refuse arrays or inline tables nested deeper than ``limit`` (before parsing)."""
    if text.count("[") + text.count("{") <= limit:
        return
    depth = 0
    for match in _TOKENS.finditer(text):
        token = match.group()
        if token in "[{":
            depth += 1
            if depth > limit:
                line = text.count("\n", 0, match.start()) + 1
                raise ScenarioError(
                    "", f"line {line}: arrays and tables nest deeper than {limit} levels"
                )
        elif token in "]}":
            depth = max(0, depth - 1)


def _check_document_nesting(document: dict, limit: int) -> None:
    """Refuse a parsed document nested deeper than ``limit`` (iterative, no recursion)."""
    stack = [(document, 0, "")]
    while stack:
        node, depth, where = stack.pop()
        if depth > limit:
            raise ScenarioError(where.split(".", 1)[0], f"nests deeper than {limit} levels")
        depth += 1
        if isinstance(node, dict):
            for key, value in node.items():
                if isinstance(value, dict | list):
                    stack.append((value, depth, f"{where}.{key}" if where else str(key)))
        else:
            for value in node:
                if isinstance(value, dict | list):
                    stack.append((value, depth, where))


def read_document(path, max_bytes: int = MAX_DOCUMENT_BYTES, max_nesting: int = MAX_NESTING):
    """Read a TOML file; raises :class:`ScenarioError` for unreadable or malformed files.

    Parameters
    ----------
    path : path
        A regular file of at most ``max_bytes`` bytes, UTF-8 TOML.
    max_bytes : int
        Size limit (default :data:`MAX_DOCUMENT_BYTES`).
    max_nesting : int
        Nesting limit (default :data:`MAX_NESTING`).
    """
    return parse_document(read_capped(Path(path), max_bytes), max_nesting)


def parse_document(raw: bytes, max_nesting: int = MAX_NESTING) -> dict:
    """Parse the bytes of a TOML document with the checks of :func:`read_document`.

    The caller bounds the size (an upload, for instance); errors are
    :class:`ScenarioError` with an empty field, as for a file.
    """
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError("", f"not valid UTF-8 at byte {exc.start}") from None
    _check_text_nesting(text, max_nesting)
    try:
        document = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("", f"TOML syntax error: {exc}") from None
    except RecursionError:  # a limit raised past what the parser's recursion can take
        raise ScenarioError("", f"nests too deeply to parse (limit {max_nesting})") from None
    _check_document_nesting(document, max_nesting)
    return document
