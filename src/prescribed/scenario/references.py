"""The ``[reference]`` table: a built-in reference kind or a user's ``module:Class``.

Kinds: ``sinusoid`` (amplitude, frequency, phase, offset), ``constant``
(value), ``steps`` (start, times, levels, rise), ``waypoints`` (``file``, a
CSV with header ``t,phi,theta,psi`` relative to the scenario file, or
``times`` and ``attitudes`` inline), or ``"module:Class"`` for a class
registered with :func:`prescribed.reference`, whose fields are the keys.
"""

from __future__ import annotations

from pathlib import Path

from ..control.registry import UnknownLawError, block_class
from ..errors import ScenarioError
from ..model.signals import Constant, Sinusoid
from ..model.waypoints import SmoothSteps, Waypoints
from .laws import build_block

REFERENCES = {"sinusoid": Sinusoid, "constant": Constant, "steps": SmoothSteps,
              "waypoints": Waypoints}  # fmt: skip


def build_reference(table, search=()):
    """The reference instance of a ``[reference]`` table; errors name ``reference.<key>``."""
    if not isinstance(table, dict):
        raise ScenarioError("reference", "must be a table")
    if "kind" not in table:
        raise ScenarioError("reference.kind", "required key is missing")
    kind = table["kind"]
    if kind == "waypoints" and "file" in table:
        extra = sorted(set(table) - {"kind", "file"})
        if extra:
            raise ScenarioError(f"reference.{extra[0]}", "is not used with file")
        if not isinstance(table["file"], str):
            raise ScenarioError("reference.file", f"must be a path, got {table['file']!r}")
        path = Path(table["file"])
        if not path.is_absolute() and search:
            path = Path(search[0]) / path
        try:
            return Waypoints.from_csv(path)
        except OSError as exc:
            raise ScenarioError("reference.file", f"cannot read {path}: "
                                f"{exc.strerror or exc}") from None  # fmt: skip
        except ValueError as exc:
            raise ScenarioError("reference.file", str(exc)) from None
    if isinstance(kind, str) and kind in REFERENCES:
        cls = REFERENCES[kind]
    else:
        try:
            cls = block_class(kind, search)
        except UnknownLawError as exc:
            known = ", ".join(REFERENCES)
            raise ScenarioError("reference.kind", f"{exc}; use one of {known} or "
                                "'module:Class'") from None  # fmt: skip
    return build_block(cls, table, "reference", {})
