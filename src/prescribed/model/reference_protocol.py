"""The reference protocol: Θd(t) and its derivatives as a block the loop calls by pointer.

A reference is a frozen dataclass registered with :func:`reference`, with a
staticmethod::

    evaluate(t, p, out)

that writes Θd (rad), Θ̇d (rad/s) and Θ̈d (rad/s²) into ``out[0:3]``,
``out[3:6]`` and ``out[6:9]`` (and optionally ``value(t, p, out)``, which
writes ``out[0:3]`` only, the cheaper call when the signal is a disturbance);
``p`` is the record of the dataclass fields (see :mod:`prescribed.control.layout`).
Like laws, references are compiled with Numba on first use (``compiled=False``
runs them as Python), and the loop calls every reference through one C entry
point. Built-in references:
:class:`~prescribed.model.signals.Sinusoid`, :class:`~prescribed.model.signals.Constant`,
:class:`~prescribed.model.waypoints.SmoothSteps`,
:class:`~prescribed.model.waypoints.Waypoints`.
"""

from __future__ import annotations

import ctypes
import inspect
from dataclasses import dataclass

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from .._compile import CompiledBlock, compiled_block, jit_options
from ..control.layout import check_defaults

#: The C signature of a reference's entry point: void(double t, void* p, double* out).
ENTRY_TYPE = ctypes.CFUNCTYPE(None, ctypes.c_double, ctypes.c_void_p, ctypes.c_void_p)


@dataclass(frozen=True)
class ReferenceSpec:
    """How a reference class was registered (``compiled``: Numba or plain Python)."""

    compiled: bool = True


def reference(cls=None, *, compiled: bool = True):
    """Register a frozen dataclass with an ``evaluate(t, p, out)`` staticmethod as a reference.

    Raises
    ------
    TypeError
        If the class is not a frozen dataclass or has no suitable ``evaluate``.
    """

    def register(target):
        params = getattr(target, "__dataclass_params__", None)
        if params is None or not params.frozen:
            raise TypeError(f"@reference needs a frozen dataclass: put @dataclass(frozen=True) "
                            f"below @reference on {getattr(target, '__qualname__', target)}")
        raw = inspect.getattr_static(target, "evaluate", None)
        if not isinstance(raw, staticmethod):
            raise TypeError(f"{target.__qualname__} must define evaluate(t, p, out) as a "
                            "@staticmethod")  # fmt: skip
        check_defaults(target)
        target.__prescribed_reference__ = ReferenceSpec(compiled=bool(compiled))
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
    if not isinstance(obj, type) and "__prescribed_reference__" in type(obj).__dict__:
        return obj
    raise TypeError("reference must be an instance of a class registered with "
                    f"@prescribed.reference (Sinusoid, Constant, Waypoints, …), got "
                    f"{type(obj).__name__}")  # fmt: skip


_TEMPLATE = '''
import numpy as np
from numba import carray, cfunc, from_dtype, types

from prescribed.model.reference_protocol import evaluate_function

_evaluate = evaluate_function(_block, "{method}")
_record = from_dtype(np.dtype({fields}, align=True))
_signature = types.void(types.float64, types.CPointer(_record), types.CPointer(types.float64))


@cfunc(_signature, cache={cache}, error_model="numpy", fastmath={"contract"})
def entry(t, p, out):
    _evaluate(t, carray(p, 1)[0], carray(out, 9))
'''


def evaluate_function(cls, method="evaluate"):
    """The block's ``evaluate`` (or ``value``) compiled with the project's Numba options."""
    from numba import njit

    return njit(**jit_options())(inspect.getattr_static(cls, method).__func__)


#: A reference compiled for one layout (see :class:`prescribed._compile.CompiledBlock`).
CompiledReference = CompiledBlock


def compiled_reference(obj, values_only: bool = False) -> CompiledReference:
    """The compiled entry point of reference ``obj`` (compiled on first use, then reused).

    With ``values_only`` (for a disturbance, of which the loop uses d alone) the
    entry calls the class's optional ``value(t, p, out)`` staticmethod, which
    writes ``out[0:3]`` only, when it has one; else ``evaluate``.
    """
    cls = type(require_reference(obj))
    spec = cls.__prescribed_reference__
    method = "evaluate"
    if values_only and isinstance(inspect.getattr_static(cls, "value", None), staticmethod):
        method = "value"
    return compiled_block(obj, method=method, compiled=spec.compiled,
                          template=_TEMPLATE.replace("{method}", method), entry_type=ENTRY_TYPE,
                          arrays=(("p", 0), ("out", 9)))  # fmt: skip


def evaluate(obj, t) -> np.ndarray:
    """Θd, Θ̇d, Θ̈d of reference ``obj`` at time ``t`` (s) through its entry point, shape (9,)."""
    compiled = compiled_reference(obj)
    row = compiled.layout.row(obj)
    out = np.zeros(9)
    ENTRY_TYPE(compiled.address)(float(t), ctypes.c_void_p(row.ctypes.data),
                                 ctypes.c_void_p(out.ctypes.data))  # fmt: skip
    compiled.raise_errors()
    return out


def _call_reference_interpreted(address, t, p, out):
    ENTRY_TYPE(address)(float(t), ctypes.c_void_p(p.ctypes.data), ctypes.c_void_p(out.ctypes.data))


@intrinsic
def call_reference(typingctx, address, t, p, out):
    """Call the reference entry point at ``address`` from compiled code.

    ``p`` is the run's parameter record as a uint8 array, ``out`` a float64
    array of 9.
    """
    signature = types.void(address, t, p, out)

    def codegen(context, builder, sig, args):
        void_p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [ir.DoubleType(), void_p, void_p])
        function = builder.inttoptr(args[0], fnty.as_pointer())
        pointers = [builder.bitcast(context.make_array(ty)(context, builder, value).data, void_p)
                    for value, ty in zip(args[2:], sig.args[2:], strict=True)]  # fmt: skip
        builder.call(function, [args[1], *pointers])
        return context.get_dummy_value()

    return signature, codegen


if numba.config.DISABLE_JIT:  # the interpreter runs the loop: references run as Python too
    call_reference = _call_reference_interpreted
