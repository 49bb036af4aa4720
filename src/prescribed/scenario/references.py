"""The ``[reference]`` and ``[disturbance]`` tables: built-in signal kinds or ``module:Class``.

Kinds: ``sinusoid`` (amplitude, frequency, phase, offset), ``constant``
(value, or ``quaternion`` = [w, x, y, z]), ``steps`` (start, times, levels,
rise), ``waypoints`` (``file``, a CSV with header ``t,phi,theta,psi``
relative to the scenario file, or ``times`` and ``attitudes``, or
``quaternions``, inline), or ``"module:Class"`` for a class
registered with :func:`prescribed.reference`, whose fields are the keys.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..control.registry import UnknownLawError, block_class
from ..errors import ScenarioError
from ..model.disturbances import (
    NO_DISTURBANCE,
    BandLimitedNoise,
    Disturbance,
    DisturbanceInput,
)
from ..model.quaternion import quaternion_to_euler
from ..model.signals import ZERO_SIGNAL, Constant, Sinusoid
from ..model.waypoints import SmoothSteps, Waypoints
from .laws import build_block

REFERENCES = {
    "sinusoid": Sinusoid,
    "constant": Constant,
    "steps": SmoothSteps,
    "waypoints": Waypoints,
}
DISTURBANCES = {
    "sinusoid": Sinusoid,
    "constant": Constant,
    "steps": SmoothSteps,
    "noise": BandLimitedNoise,
}


def _signal_class(kind, section, known, search):
    if isinstance(kind, str) and kind in known:
        return known[kind]
    try:
        return block_class(kind, search)
    except UnknownLawError as exc:
        names = ", ".join(known)
        raise ScenarioError(
            f"{section}.kind", f"{exc}; use one of {names} or 'module:Class'"
        ) from None


def build_disturbance(table, search=()):
    """The :class:`~prescribed.model.disturbances.Disturbance` of a ``[disturbance]`` table.

    Kinds: ``none`` (the default), ``sinusoid``, ``constant``, ``steps``,
    ``noise`` (seeded band-limited noise) or ``"module:Class"``; ``enters`` is
    ``"torque"`` (default) or ``"acceleration"``.
    """
    if table is None:
        return NO_DISTURBANCE
    if not isinstance(table, dict):
        raise ScenarioError("disturbance", "must be a table")
    table = dict(table)
    enters = table.pop("enters", "torque")
    if enters not in ("torque", "acceleration"):
        raise ScenarioError(
            "disturbance.enters", f'must be "torque" or "acceleration", got {enters!r}'
        )
    kind = table.get("kind", "none")
    if kind == "none":
        extra = sorted(set(table) - {"kind"})
        if extra:
            raise ScenarioError(f"disturbance.{extra[0]}", 'is not used with kind = "none"')
        return Disturbance(ZERO_SIGNAL, DisturbanceInput(enters))
    cls = _signal_class(kind, "disturbance", DISTURBANCES, search)
    return Disturbance(build_block(cls, table, "disturbance", {}), DisturbanceInput(enters))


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
            raise ScenarioError(
                "reference.file", f"cannot read {path}: {exc.strerror or exc}"
            ) from None
        except ValueError as exc:
            raise ScenarioError("reference.file", str(exc)) from None
    if kind in _QUATERNION_KEYS and _QUATERNION_KEYS[kind][0] in table:
        table = _from_quaternions(table, *_QUATERNION_KEYS[kind])
    cls = _signal_class(kind, "reference", REFERENCES, search)
    return build_block(cls, table, "reference", {})


#: Reference kinds that take attitudes as quaternions: kind → (quaternion key, Euler key).
_QUATERNION_KEYS = {"constant": ("quaternion", "value"), "waypoints": ("quaternions", "attitudes")}


def _from_quaternions(table: dict, key: str, euler_key: str) -> dict:
    """``table`` with its quaternion(s) [w, x, y, z] replaced by ZYX Euler angles.

    A sequence of waypoints is unwrapped along the sequence, so that the spline
    through them does not swing through 2π where φ or ψ passes ±π.
    """
    if euler_key in table:
        raise ScenarioError(f"reference.{key}", f"give {key} or {euler_key}, not both")
    try:
        q = np.array(table[key], dtype=float)
        ok = q.shape == (4,) if key == "quaternion" else (q.ndim == 2 and q.shape[1] == 4)
        angles = quaternion_to_euler(q) if ok and np.all(np.isfinite(q)) else None
    except (TypeError, ValueError):
        angles = None
    if angles is None:
        shape = "4 numbers [w, x, y, z]" if key == "quaternion" else "rows of 4 numbers"
        raise ScenarioError(f"reference.{key}", f"must be {shape}, finite and nonzero")
    if angles.ndim == 2:
        angles = np.unwrap(angles, axis=0)
    out = {k: v for k, v in table.items() if k != key}
    out[euler_key] = angles.tolist()
    return out
