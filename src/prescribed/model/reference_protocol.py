"""The reference protocol: Θd(t) and its derivatives as a block the loop calls by pointer.

A reference is a frozen dataclass registered with :func:`reference`, with a
staticmethod::

    evaluate(t, p, out)

that writes Θd (rad), Θ̇d (rad/s) and Θ̈d (rad/s²) into ``out[0:3]``,
``out[3:6]`` and ``out[6:9]`` (and optionally ``value(t, p, out)``, which
writes ``out[0:3]`` only, the cheaper call when the signal is a disturbance);
``p`` is the record of the dataclass fields (see :mod:`prescribed.blocks.layout`).
Like laws, references are blocks (:mod:`prescribed.blocks`): compiled with
Numba on first use (``compiled=False`` runs them as Python), cached on disk,
and called by the loop through one C entry point. Built-in references:
:class:`~prescribed.model.signals.Sinusoid`, :class:`~prescribed.model.signals.Constant`,
:class:`~prescribed.model.waypoints.SmoothSteps`,
:class:`~prescribed.model.waypoints.Waypoints`.
"""

from __future__ import annotations

import ctypes
import inspect
from dataclasses import dataclass

import numpy as np

from ..blocks.compile import CompiledBlock
from ..blocks.entry import RECORD, block_function
from ..blocks.spec import BlockSpec, Protocol

#: The reference protocol: ``evaluate(t, p, out)`` (or ``value``, for a disturbance).
REFERENCE = Protocol("reference", "evaluate", (("p", RECORD), ("out", 9)), outputs=("out",))

#: The C signature of a reference's entry point: void(double t, void* p, double* out).
ENTRY_TYPE = REFERENCE.entry_type


@dataclass(frozen=True)
class ReferenceSpec(BlockSpec):
    """How a reference class was registered (``compiled``: Numba or plain Python)."""


def reference(cls=None, *, compiled: bool = True):
    """Register a frozen dataclass with an ``evaluate(t, p, out)`` staticmethod as a reference.

    Raises
    ------
    TypeError
        If the class is not a frozen dataclass or has no suitable ``evaluate``.
    """

    def register(target):
        REFERENCE.register(target, ReferenceSpec(compiled=bool(compiled)), methods=("value",))
        if "__call__" not in target.__dict__:
            target.__call__ = _values
        return target

    return register if cls is None else register(cls)


def _values(self, t):
    """Θd, Θ̇d, Θ̈d at times ``t`` (s); each of shape ``np.shape(t) + (3,)``."""
    t = np.asarray(t, dtype=float)
    out = np.array([evaluate(self, float(s)) for s in t.ravel()]).reshape(*t.shape, 9)
    return out[..., 0:3], out[..., 3:6], out[..., 6:9]


def require_reference(obj):
    """Return ``obj`` if it is a registered reference instance, else a TypeError naming the fix."""
    if REFERENCE.is_block(obj):
        return obj
    raise TypeError(
        "reference must be an instance of a class registered with "
        f"@prescribed.reference (Sinusoid, Constant, Waypoints, …), got "
        f"{type(obj).__name__}"
    )


def evaluate_function(cls, method="evaluate"):
    """The block's ``evaluate`` (or ``value``) compiled with the project's Numba options."""
    return block_function(cls, method)


#: A reference compiled for one layout (see :class:`prescribed.blocks.compile.CompiledBlock`).
CompiledReference = CompiledBlock


def compiled_reference(obj, values_only: bool = False) -> CompiledReference:
    """The compiled entry point of reference ``obj`` (compiled on first use, then reused).

    With ``values_only`` (for a disturbance, of which the loop uses d alone) the
    entry calls the class's optional ``value(t, p, out)`` staticmethod, which
    writes ``out[0:3]`` only, when it has one; else ``evaluate``.
    """
    cls = type(require_reference(obj))
    method = "evaluate"
    if values_only and isinstance(inspect.getattr_static(cls, "value", None), staticmethod):
        method = "value"
    return REFERENCE.compile(obj, method=method)


def evaluate(obj, t) -> np.ndarray:
    """Θd, Θ̇d, Θ̈d of reference ``obj`` at time ``t`` (s) through its entry point, shape (9,)."""
    compiled = compiled_reference(obj)
    row = compiled.layout.row(obj)
    out = np.zeros(9)
    ENTRY_TYPE(compiled.address)(
        float(t), ctypes.c_void_p(row.ctypes.data), ctypes.c_void_p(out.ctypes.data)
    )
    compiled.raise_errors()
    return out


#: Call the reference entry point at ``address`` from compiled code:
#: ``call_reference(address, t, p, out)``, ``p`` the run's record as uint8, ``out`` 9 floats.
call_reference = REFERENCE.call
