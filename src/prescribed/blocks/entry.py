"""One entry point for every kind of block: its C signature, its source, its caller.

A kind of block declares the pointer arguments its function takes after the time
``t`` (see :class:`prescribed.blocks.spec.Protocol`). From that declaration this
module makes, once for every kind:

- :func:`entry_type`, the ctypes signature
  ``int64 | void (double t, void* a_1, …, void* a_n)``;
- :func:`entry_source`, the ``numba.cfunc`` wrapper that turns the pointers into
  arrays and the parameter record and calls the block's function;
- :func:`make_caller`, the intrinsic that calls an entry point by address from
  compiled code (the loop), or, under ``NUMBA_DISABLE_JIT=1``, the same call
  through ctypes;
- :func:`python_entry`, the entry point of a block run as plain Python.

An entry with a status returns 0, or 1 when the block raised an exception (the
caller ends the run and recovers the message from Python).
"""

from __future__ import annotations

import ctypes
import inspect

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from .._jit import JIT_OPTIONS

#: The length of an argument that is the block's parameter record.
RECORD = "record"
#: The length of an argument that is the block's memory (``memory_size`` floats).
MEMORY = "memory"


def jit_options() -> dict:
    """The project's Numba options for a block's own function (no on-disk cache: the entry
    point that calls it is the cached unit)."""
    return {**JIT_OPTIONS, "cache": False}


def block_function(cls: type, method: str, boundscheck: bool = False):
    """Staticmethod ``method`` of block ``cls`` compiled with the project's Numba options
    (not yet specialised); ``boundscheck`` makes an index outside an array raise IndexError."""
    from numba import njit

    function = inspect.getattr_static(cls, method).__func__
    return njit(**jit_options(), boundscheck=boundscheck)(function)


def entry_type(count: int, status: bool):
    """The ctypes signature of an entry point with ``count`` pointer arguments after ``t``."""
    return ctypes.CFUNCTYPE(
        ctypes.c_int64 if status else None, ctypes.c_double, *(ctypes.c_void_p,) * count
    )


def entry_source(
    arguments: tuple,
    status: bool,
    method: str,
    fields: tuple,
    memory_size: int,
    boundscheck: bool,
    cache: bool,
) -> str:
    """Python source of the module defining ``entry``, the block's ``numba.cfunc``.

    The module reads the global ``_block`` (the class), set before it runs.

    Parameters
    ----------
    arguments : tuple of (name, length)
        The pointer arguments after ``t``; a length is a number of floats,
        :data:`RECORD` or :data:`MEMORY`.
    status : bool
        Whether the entry returns 0, or 1 when the block raised.
    method : str
        The staticmethod it calls.
    fields : tuple
        The parameter layout's fields (:attr:`prescribed.blocks.layout.Layout.fields`).
    memory_size : int
        Floats of the block's memory.
    boundscheck, cache : bool
        Compile the block's function with bounds checks; cache the entry on disk.
    """
    names = ", ".join(name for name, _ in arguments)
    pointers, views = [], []
    for name, length in arguments:
        if length == RECORD:
            pointers.append("types.CPointer(_record)")
            views.append(f"carray({name}, 1)[0]")
        else:
            pointers.append("_double_p")
            views.append(f"carray({name}, {memory_size if length == MEMORY else int(length)})")
    call = f"_function(t, {', '.join(views)})"
    if status:
        body = (
            f"    try:\n        {call}\n    except Exception:  # the caller ends the run; "
            "its message is recovered from Python\n        return 1\n    return 0\n"
        )
    else:
        body = f"    {call}\n"
    return (
        "import numpy as np\nfrom numba import carray, cfunc, from_dtype, types\n\n"
        "from prescribed.blocks.entry import block_function\n\n"
        f"_function = block_function(_block, {method!r}, {bool(boundscheck)})\n"
        f"_record = from_dtype(np.dtype({list(fields)!r}, align=True))\n"
        "_double_p = types.CPointer(types.float64)\n"
        f"_signature = types.{'int64' if status else 'void'}(types.float64, "
        f"{', '.join(pointers)})\n\n\n"
        f"@cfunc(_signature, cache={bool(cache)}, error_model='numpy', fastmath={{'contract'}})\n"
        f"def entry(t, {names}):\n{body}"
    )


def make_caller(name: str, count: int, status: bool, doc: str = ""):
    """The function that calls an entry point at an address: ``caller(address, t, a_1, …)``.

    In compiled code it is an intrinsic that passes the arrays' data pointers;
    under ``NUMBA_DISABLE_JIT=1`` (the interpreter runs the loop) the same call
    goes through ctypes. It returns the entry's status (int) or None.
    """
    if numba.config.DISABLE_JIT:  # type: ignore[attr-defined]
        caller = _interpreted_caller(entry_type(count, status))
    else:
        caller = intrinsic(_intrinsic_definition(name, count, status))
    caller.__doc__ = doc
    return caller


def _intrinsic_definition(name: str, count: int, status: bool):
    """``name(typingctx, address, t, a0, …)``: an intrinsic's definition of fixed arity (Numba
    types an intrinsic by its parameters, so they are written out)."""

    def typing(address, t, *arrays):
        signature = (types.int64 if status else types.void)(address, t, *arrays)

        def codegen(context, builder, sig, args):
            void_p = ir.IntType(8).as_pointer()
            returns = ir.IntType(64) if status else ir.VoidType()
            fnty = ir.FunctionType(returns, [ir.DoubleType(), *(void_p,) * count])
            function = builder.inttoptr(args[0], fnty.as_pointer())
            pointers = [
                builder.bitcast(context.make_array(ty)(context, builder, value).data, void_p)
                for value, ty in zip(args[2:], sig.args[2:], strict=True)
            ]
            result = builder.call(function, [args[1], *pointers])
            return result if status else context.get_dummy_value()

        return signature, codegen

    parameters = ", ".join(f"a{i}" for i in range(count))
    namespace = {"_typing": typing}
    exec(
        f"def {name}(typingctx, address, t, {parameters}):\n"  # a fixed template
        f"    return _typing(address, t, {parameters})\n",
        namespace,
    )
    return namespace[name]


def _interpreted_caller(signature):
    functions: dict[int, object] = {}

    def caller(address, t, *arrays):
        function = functions.get(address)
        if function is None:
            function = functions.setdefault(address, signature(address))
        return function(float(t), *(ctypes.c_void_p(a.ctypes.data) for a in arrays))

    return caller


def python_entry(made, function, arguments: tuple, outputs: tuple, status: bool):
    """The entry point of a block run as Python (``compiled=False``, or ``NUMBA_DISABLE_JIT``).

    An exception is kept in ``made.errors`` (re-raised after the run), the outputs are
    set to NaN (the run stops as diverged) and, with a status, the entry returns 1.
    Returns the ctypes callback (keep it alive) and its address.
    """
    layout = made.layout
    dtype, size = layout.dtype, layout.dtype.itemsize
    double_p = ctypes.POINTER(ctypes.c_double)
    lengths = [made.memory_size if n == MEMORY else n for _, n in arguments]
    written = [i for i, (name, _) in enumerate(arguments) if name in outputs]

    def view(address, n):
        if n == 0:
            return np.zeros(0)
        return np.ctypeslib.as_array(ctypes.cast(address, double_p), (n,))

    def callback(t, *pointers):
        args = []
        try:
            for n, address in zip(lengths, pointers, strict=True):
                if n == RECORD:
                    raw = (ctypes.c_uint8 * size).from_address(address)
                    args.append(np.frombuffer(raw, dtype=dtype).view(np.recarray)[0])
                else:
                    args.append(view(address, n))
            function(t, *args)
        except BaseException as exc:  # reported after the run; NaN stops it as diverged
            made.errors.append(exc)
            for i in written:
                view(pointers[i], lengths[i])[:] = np.nan
            return 1 if status else None
        return 0 if status else None

    keep = entry_type(len(arguments), status)(callback)
    return keep, ctypes.cast(keep, ctypes.c_void_p).value
