"""Validation helpers shared by the parameter objects; messages name the field and the fix."""

from __future__ import annotations

import weakref
from collections.abc import Sequence
from typing import TypeAlias

import numpy as np

from ._from_plant import FromPlant

#: The type of a vector or matrix field of a parameter dataclass: given as numbers (its
#: default is a tuple) or an array, and held as a read-only float array once
#: ``__post_init__`` has validated it.
ArrayField: TypeAlias = np.ndarray | Sequence[float] | Sequence[Sequence[float]]


def finite_vector(value, name: str, size: int = 3) -> np.ndarray:
    """Return ``value`` as a read-only float array of shape ``(size,)``, all finite."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a list of {size} numbers, got {value!r}") from exc
    if arr.shape != (size,):
        raise ValueError(f"{name} must have {size} entries, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def enum_member(enum_cls, value, name: str):
    """``value`` (a member or its string value) as a member of ``enum_cls``.

    Raises ValueError naming ``name`` and the choices, e.g.
    ``boundary must be "sat" or "tanh", got 'sign'``.
    """
    try:
        return enum_cls(value)
    except ValueError:
        choices = " or ".join(f'"{m.value}"' for m in enum_cls)
        raise ValueError(f"{name} must be {choices}, got {value!r}") from None


def positive_scalar(value, name: str, allow_zero: bool = False) -> float:
    """Return ``value`` as a finite float that is > 0 (or ≥ 0 with ``allow_zero``)."""
    x = float(value)
    if not np.isfinite(x) or x < 0.0 or (x == 0.0 and not allow_zero):
        rule = "≥ 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {rule}, got {value!r}")
    return x


#: The largest inertia entry accepted, kg·m² (far beyond any multirotor, far below overflow).
MAX_INERTIA = 1e6


def inertia_matrix(value, name: str = "inertia") -> np.ndarray:
    """Return a symmetric positive-definite 3×3 inertia (kg·m²) from a diagonal or a 3×3 list.

    An array this function returned before is returned as it is (it is read-only).
    """
    if _VALIDATED.get(id(value)) is value:
        return value
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be 3 numbers or a 3x3 nested list, got {value!r}") from exc
    if arr.shape == (3,):
        arr = np.diag(arr)
    if arr.shape != (3, 3):
        raise ValueError(f"{name} must be 3 numbers or a 3x3 nested list, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    if np.abs(arr - arr.T).max() > 1e-12 * np.abs(arr).max() + 1e-15:
        raise ValueError(f"{name} must be symmetric, got {arr.tolist()}")
    if np.abs(arr).max() > MAX_INERTIA:
        raise ValueError(
            f"{name} must have entries of at most {MAX_INERTIA:g} kg·m², got {np.abs(arr).max():g}"
        )
    eig = np.linalg.eigvalsh(arr)
    if eig.min() <= 0.0:
        raise ValueError(
            f"{name} must be positive definite, got eigenvalues {np.round(eig, 6).tolist()}"
        )
    arr = 0.5 * arr + 0.5 * arr.T  # no overflow near the largest floats
    arr.setflags(write=False)
    _VALIDATED[id(arr)] = arr
    return arr


_VALIDATED: weakref.WeakValueDictionary = weakref.WeakValueDictionary()


def freeze_fields(obj, positive=(), non_negative=(), inertia=True) -> None:
    """Validate and normalise fields of a frozen dataclass in place (for ``__post_init__``).

    ``positive`` and ``non_negative`` name scalar fields; ``inertia`` also
    checks and freezes ``obj.inertia``.
    """
    for name in positive:
        object.__setattr__(obj, name, positive_scalar(getattr(obj, name), name))
    for name in non_negative:
        object.__setattr__(obj, name, positive_scalar(getattr(obj, name), name, allow_zero=True))
    if inertia and not isinstance(obj.inertia, FromPlant):  # a marker is set when bound
        object.__setattr__(obj, "inertia", inertia_matrix(obj.inertia, "inertia"))
