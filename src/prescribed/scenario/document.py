"""Reading a scenario or sweep file into a TOML document, with one-line errors."""

from __future__ import annotations

import tomllib
from pathlib import Path

from ..errors import ScenarioError


def read_document(path) -> dict:
    """Read a TOML file; raises :class:`ScenarioError` for unreadable or malformed files."""
    path = Path(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ScenarioError("", f"no such file: {path}") from None
    except OSError as exc:
        raise ScenarioError("", f"cannot read {path}: {exc.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ScenarioError("", f"not valid UTF-8 at byte {exc.start}") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError("", f"TOML syntax error: {exc}") from None
