"""What a kind of block is: one declaration gives its registration, entry point and caller.

A *block* is a frozen dataclass of named parameters with a staticmethod that
the loop calls as ``method(t, a_1, …, a_n)``: ``t`` the time (s), each ``a_i``
an array of floats, the block's memory, or its parameter record (the
dataclass fields by name, :mod:`prescribed.blocks.layout`). A kind of block is
a :class:`Protocol`; laws and references are declared as::

    LAW = Protocol("law", "torque", (("x", 6), ("ref", 9), ("p", RECORD),
                                     ("memory", MEMORY), ("tau", 3)),
                   outputs=("tau",), status=True, boundscheck=True)
    REFERENCE = Protocol("reference", "evaluate", (("p", RECORD), ("out", 9)),
                         outputs=("out",))

and a new kind (a position controller, a wind field) is one more such line
with its decorator (:meth:`Protocol.register`). The protocol gives the class
checks, the C signature (:attr:`Protocol.entry_type`), the compiled entry point
(:meth:`Protocol.compile`, cached on disk, see :mod:`prescribed.blocks.compile`)
and :attr:`Protocol.call`, which calls an entry point by address from the
loop (or through ctypes under ``NUMBA_DISABLE_JIT=1``).
"""

from __future__ import annotations

import ctypes
import functools
import inspect
from dataclasses import dataclass, field

import numpy as np

from .compile import BlockError, CompiledBlock, compiled_block
from .entry import MEMORY, RECORD, entry_type, make_caller
from .layout import check_defaults


@dataclass(frozen=True)
class BlockSpec:
    """How a block class was registered.

    Attributes
    ----------
    memory_size : int
        Length of the block's memory (floats), zero at the start of every run.
    compiled : bool
        Whether its function is compiled with Numba (else it runs as Python).
    """

    memory_size: int = 0
    compiled: bool = True


@dataclass(frozen=True)
class Protocol:
    """A kind of block.

    Attributes
    ----------
    name : str
        The decorator's name (``"law"``), in messages.
    method : str
        The staticmethod the loop calls.
    arguments : tuple of (name, length)
        Its arguments after ``t``: a length in floats, :data:`~prescribed.blocks.entry.RECORD`
        (the parameter record) or :data:`~prescribed.blocks.entry.MEMORY` (its memory).
    outputs : tuple of str
        The arguments it writes (set to NaN when a Python block raises).
    status : bool
        Whether the entry point returns 0, or 1 when the block raised (else nothing).
    boundscheck : bool
        Whether a user's block is compiled with bounds checks (an index outside an
        array raises IndexError, which needs ``status``).
    """

    name: str
    method: str
    arguments: tuple
    outputs: tuple = ()
    status: bool = False
    boundscheck: bool = False
    call: object = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        doc = (
            f"Call the {self.name} entry point at ``address``: ``(address, t, "
            f"{', '.join(n for n, _ in self.arguments)})``, arrays by data pointer (the "
            "record as uint8). Returns the entry's status."
        )
        caller = make_caller(f"call_{self.name}", len(self.arguments), self.status, doc)
        object.__setattr__(self, "call", caller)

    @property
    def marker(self) -> str:
        """The class attribute holding a registered class's spec."""
        return f"__prescribed_{self.name}__"

    @property
    def signature(self) -> str:
        """``method(t, a_1, …)`` as a user writes it."""
        return f"{self.method}(t, {', '.join(n for n, _ in self.arguments)})"

    @functools.cached_property
    def entry_type(self):
        """The ctypes signature of the entry point."""
        return entry_type(len(self.arguments), self.status)

    def check_class(self, cls: object, methods: tuple = ()) -> None:
        """Raise TypeError unless ``cls`` is a frozen dataclass with the protocol's staticmethod
        (and ``methods``, optional ones, as staticmethods if present) and valid defaults."""
        if not isinstance(cls, type):
            raise TypeError(f"@{self.name} decorates a class, got {cls!r}")
        params = getattr(cls, "__dataclass_params__", None)
        if params is None or not params.frozen:
            raise TypeError(
                f"@{self.name} needs a frozen dataclass: put @dataclass(frozen=True) "
                f"below @{self.name} on {cls.__qualname__}"
            )
        raw = inspect.getattr_static(cls, self.method, None)
        if not isinstance(raw, staticmethod):
            raise TypeError(f"{cls.__qualname__} must define {self.signature} as a @staticmethod")
        count = len(self.arguments) + 1
        for name in (self.method, *methods):
            raw = inspect.getattr_static(cls, name, None)
            if raw is None:
                continue
            try:
                given = len(inspect.signature(raw.__func__).parameters)
            except (TypeError, ValueError, AttributeError):
                given = count
            if given != count:
                parameters = ", ".join(["t", *(n for n, _ in self.arguments)])
                raise TypeError(
                    f"{cls.__qualname__}.{name} must take ({parameters}), got {given} parameters"
                )
        check_defaults(cls)

    def register(self, cls: type, spec: BlockSpec, methods: tuple = ()) -> type:
        """Check ``cls`` (:meth:`check_class`) and mark it as a block of this kind."""
        self.check_class(cls, methods)
        setattr(cls, self.marker, spec)
        return cls

    def is_block(self, obj: object) -> bool:
        """Whether ``obj`` is an instance of a class registered on this protocol (itself, not
        a parent: a subclass must be registered again)."""
        return not isinstance(obj, type) and self.marker in type(obj).__dict__

    def spec_of(self, cls: type) -> BlockSpec:
        """The spec of a class registered on this protocol (KeyError otherwise)."""
        return cls.__dict__[self.marker]

    def sample(self, compiled: CompiledBlock, obj, t) -> np.ndarray:
        """Block ``obj``'s output at times ``t`` (s) through its entry point ``compiled``,
        shape ``np.shape(t) + (n,)``, for a kind called ``method(t, p, out)`` with ``out``
        of n floats (a trajectory, a wind). Raises what a Python block raised."""
        (_, record_kind), (_, n) = self.arguments
        if record_kind is not RECORD or not isinstance(n, int):
            raise TypeError(f"{self.name} blocks are not sampled as method(t, p, out)")
        t = np.asarray(t, dtype=float)
        entry, row = self.entry_type(compiled.address), compiled.layout.row(obj)
        record, out = ctypes.c_void_p(row.ctypes.data), np.zeros((t.size, n))
        for k, s in enumerate(t.ravel()):
            entry(float(s), record, ctypes.c_void_p(out[k].ctypes.data))
        compiled.raise_errors()
        return out.reshape(*t.shape, n)

    def compile(
        self, obj, *, method: str | None = None, check=None, error_type: type = BlockError
    ) -> CompiledBlock:
        """The compiled entry point of block ``obj`` (see
        :func:`prescribed.blocks.compile.compiled_block`)."""
        return compiled_block(obj, self, method=method, check=check, error_type=error_type)


__all__ = ["MEMORY", "RECORD", "BlockSpec", "Protocol"]
