"""The law protocol: what a control law is, for the package's laws and a user's alike.

A law is a frozen dataclass of named parameters with a staticmethod::

    torque(t, x, ref, p, memory, tau)

``t`` is the time (s); ``x`` the measured state (φ, θ, ψ, p, q, r), shape (6,);
``ref`` is Θd, Θ̇d, Θ̈d, shape (9,); ``p`` the parameters as a record whose
fields are the dataclass fields by name (see :mod:`prescribed.blocks.layout`);
``memory`` the law's internal state, shape (memory_size,), zero at t = 0 and
kept between calls; ``tau`` the output torque (N·m), shape (3,). The class is
registered with :func:`law`, which compiles ``torque`` with Numba on first use
(or runs it as plain Python with ``compiled=False``).

The simulator calls every law through one C function pointer, so its loop
compiles once for all laws. The law is one kind of block (:data:`LAW`, declared
on :class:`prescribed.blocks.spec.Protocol`), compiled and cached on disk as
every block is (:mod:`prescribed.blocks.compile`).
"""

from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import functools
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar, cast, overload

import numpy as np

from ..blocks.compile import BlockError, CompiledBlock, where
from ..blocks.entry import MEMORY, RECORD, block_function
from ..blocks.spec import BlockSpec, Protocol

#: The law protocol: ``torque(t, x, ref, p, memory, tau)``, returning 1 when it raised.
LAW = Protocol(
    "law",
    "torque",
    (("x", 6), ("ref", 9), ("p", RECORD), ("memory", MEMORY), ("tau", 3)),
    outputs=("tau",),
    status=True,
    boundscheck=True,
)

_Class = TypeVar("_Class", bound=type)
_Obj = TypeVar("_Obj")


@dataclass(frozen=True)
class LawSpec(BlockSpec):
    """How a law class was registered.

    Attributes
    ----------
    memory_size : int
        Length of the law's memory (floats).
    compiled : bool
        Whether ``torque`` is compiled with Numba (else it runs as Python).
    euler_singular : bool
        Whether the law is undefined at |θ| = π/2 (it computes with S(Θ), whose
        entries carry 1/cos θ).
    """

    euler_singular: bool = False


@overload
def law(
    cls: _Class, *, memory_size: int = 0, compiled: bool = True, euler_singular: bool = False
) -> _Class: ...


@overload
def law(
    cls: None = None, *, memory_size: int = 0, compiled: bool = True, euler_singular: bool = False
) -> Callable[[_Class], _Class]: ...


def law(
    cls: _Class | None = None,
    *,
    memory_size: int = 0,
    compiled: bool = True,
    euler_singular: bool = False,
) -> _Class | Callable[[_Class], _Class]:
    """Register a frozen dataclass with a ``torque`` staticmethod as a control law.

    Use as ``@law`` or ``@law(memory_size=k, compiled=False)`` above
    ``@dataclass(frozen=True)``.

    Parameters
    ----------
    memory_size : int
        Floats of internal state the law keeps between calls (integrators,
        observers, previous samples). Zero at the start of every run.
    compiled : bool
        False runs ``torque`` as plain Python, on every path, slowly.
    euler_singular : bool
        Declare that the law is undefined at |θ| = π/2, as every law that
        computes with S(Θ) of eq. (2) is. On the quaternion plant, which has no
        singularity of its own, a run then stops with status ``law_singular``
        when the measured |θ| passes π/2 − ``gimbal_margin``; on the Euler
        plant the plant's own ``gimbal_lock`` comes first.

    Raises
    ------
    TypeError
        If the class is not a frozen dataclass or has no suitable ``torque``.
    """
    if isinstance(memory_size, bool) or not isinstance(memory_size, int) or memory_size < 0:
        raise TypeError(f"memory_size must be an integer ≥ 0, got {memory_size!r}")

    def register(target: _Class) -> _Class:
        spec = LawSpec(
            memory_size=memory_size, compiled=bool(compiled), euler_singular=bool(euler_singular)
        )
        return cast("_Class", LAW.register(target, spec))

    return register if cls is None else register(cls)


def is_law(obj: object) -> bool:
    """Whether ``obj`` is an instance of a class registered with :func:`law` (itself, not a
    parent: a subclass must be registered again)."""
    return LAW.is_block(obj)


def require_law(obj: _Obj, what: str = "controller") -> _Obj:
    """Return ``obj`` if it is a law instance; otherwise a TypeError that names the fix."""
    if is_law(obj):
        return obj
    if isinstance(obj, str):
        raise TypeError(
            f"{what} must be a law, got str {obj!r}; use prescribed.controller({obj!r})"
        )
    if isinstance(obj, type) and "__prescribed_law__" in obj.__dict__:
        raise TypeError(
            f"{what} must be a law instance, got the class {obj.__qualname__}; "
            f"use {obj.__qualname__}()"
        )
    missing = "" if not hasattr(obj, "law_id") else " (an integer law_id is not a law)"
    raise TypeError(
        f"{what} must be an instance of a class registered with @prescribed.law, "
        f"got {type(obj).__name__}{missing}"
    )


def spec_of(obj: object) -> LawSpec:
    """The :class:`LawSpec` of a law instance."""
    return spec_of_class(type(require_law(obj)))


def spec_of_class(cls: type) -> LawSpec:
    """The :class:`LawSpec` of a class registered with :func:`law` (TypeError otherwise)."""
    if not (isinstance(cls, type) and "__prescribed_law__" in cls.__dict__):
        raise TypeError(f"expected a class registered with @prescribed.law, got {cls!r}")
    return cast(LawSpec, LAW.spec_of(cls))


def deadline_of(obj: Any) -> float | None:
    """A law's prescribed time (s): its ``deadline`` attribute, else its ``ts`` field, else None."""
    value = getattr(obj, "deadline", None)
    if value is None and "ts" in {f.name for f in dataclasses.fields(obj)}:
        value = obj.ts
    return None if value is None else float(value)


def torque_function(cls: type) -> Any:
    """The law's ``torque`` compiled with the project's Numba options (not yet specialised).

    A user's law is compiled with bounds checks: an index outside ``x``, ``ref``, ``tau``
    or its memory raises IndexError, which ends the run ``law_error``, instead of reading
    or writing memory that is not the law's. The package's own laws are compiled without.
    """
    return block_function(cls, "torque", not cls.__module__.startswith("prescribed."))


#: The C signature of a law's entry point: int64(double, double*, double*, void*, double*,
#: double*), returning 0, or 1 when the law raised an exception.
ENTRY_TYPE = LAW.entry_type

#: A law compiled for one parameter layout (see :class:`prescribed.blocks.compile.CompiledBlock`).
CompiledLaw = CompiledBlock


class LawError(BlockError):
    """A law raised an exception while it ran."""


def compiled_law(obj: object) -> CompiledLaw:
    """The compiled entry point of law ``obj`` (compiled on first use, then reused).

    A newly compiled law is called once with guard values around ``tau`` and
    its memory; writing outside them raises a TypeError before any run (compiled
    code has no bounds checks, so such a write would corrupt the simulator). A
    user's law is compiled and checked here; a built-in law when the numba loop
    first needs its entry point (see :func:`prescribed.blocks.compile.compiled_block`).
    """
    require_law(obj)
    return LAW.compile(obj, error_type=LawError, check=lambda made: _check_bounds(made, obj))


_GUARD, _SENTINEL = 64, -7.25e300


def _check_bounds(made: CompiledLaw, obj: object) -> None:
    m = made.memory_size
    memory_buf = np.full(m + 2 * _GUARD, _SENTINEL)
    memory_buf[_GUARD : _GUARD + m] = 0.0
    tau_buf = np.full(3 + 2 * _GUARD, _SENTINEL)
    x = np.array([0.1, -0.1, 0.05, 0.2, -0.1, 0.1])
    ref = np.zeros(9)
    row = made.layout.row(obj)
    pointer = ctypes.c_void_p
    raised = ENTRY_TYPE(made.address)(
        0.0,
        pointer(x.ctypes.data),
        pointer(ref.ctypes.data),
        pointer(row.ctypes.data),
        pointer(memory_buf.ctypes.data + 8 * _GUARD),
        pointer(tau_buf.ctypes.data + 8 * _GUARD),
    )
    if raised and isinstance(law_exception(made, 0.0, x, ref, row, np.zeros(m)), IndexError):
        # a user's law stopped by its bounds checks: where it indexes, without them
        record = np.frombuffer(row.tobytes(), dtype=made.layout.dtype)[0]
        with contextlib.suppress(IndexError):  # a user's law inside a built-in one: checked
            _unchecked_torque(made.cls)(
                0.0, x, ref, record, memory_buf[_GUARD : _GUARD + m], tau_buf[_GUARD : _GUARD + 3]
            )
    outside_tau = np.concatenate([tau_buf[:_GUARD], tau_buf[_GUARD + 3 :]])
    outside_memory = np.concatenate([memory_buf[:_GUARD], memory_buf[_GUARD + m :]])
    if np.any(outside_tau != _SENTINEL):
        raise TypeError(f"{made.cls.__qualname__}.torque writes outside tau[0:3]")
    if np.any(outside_memory != _SENTINEL):
        raise TypeError(
            f"{made.cls.__qualname__}.torque writes outside its memory of {m} "
            "floats: declare memory_size in @law"
        )
    if raised and isinstance(law_exception(made, 0.0, x, ref, row, np.zeros(m)), IndexError):
        raise TypeError(
            f"{made.cls.__qualname__}.torque writes outside tau[0:3] or its memory "
            f"of {m} floats, or reads outside x[0:6] or ref[0:9] (IndexError)"
        )


def _unchecked_torque(cls: type) -> Any:
    """The law's ``torque`` compiled without bounds checks (for :func:`_check_bounds`)."""
    return block_function(cls, "torque")


def law_exception(made: CompiledLaw, t: float, x, ref, row, memory) -> Exception | None:
    """The exception law ``made`` raises on these inputs, called from Python (its compiled
    entry point only says that it raised); None if it raises none this time.

    ``row`` is the law's parameter record as bytes, ``memory`` its memory (copied).
    """
    record = np.frombuffer(np.ascontiguousarray(row).tobytes(), dtype=made.layout.dtype)[0]
    arrays = [np.array(a, dtype=float) for a in (x, ref, memory)]
    try:
        _python_torque(made.cls)(float(t), arrays[0], arrays[1], record, arrays[2], np.zeros(3))
    except Exception as exc:  # any exception is the law's answer
        return exc
    return None


#: :func:`torque_function` once per class, for :func:`law_exception`.
_python_torque = functools.cache(torque_function)


#: Call the law entry point at ``address`` from compiled code:
#: ``call_law(address, t, x, ref, p, memory, tau)``, arrays by data pointer (``p`` the run's
#: record as uint8). Returns the entry's code: 0, or 1 when the law raised an exception.
call_law = LAW.call


def describe(obj: Any) -> str:
    """``Name(field=value, …)`` of a law instance, short."""
    parts = []
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        text = np.array2string(np.asarray(value), precision=4) if np.ndim(value) else repr(value)
        parts.append(f"{f.name}={text}")
    return f"{type(obj).__name__}({', '.join(parts)})"


__all__ = [
    "LAW",
    "CompiledLaw",
    "LawError",
    "LawSpec",
    "call_law",
    "compiled_law",
    "deadline_of",
    "describe",
    "is_law",
    "law",
    "require_law",
    "spec_of",
    "spec_of_class",
    "where",
]
