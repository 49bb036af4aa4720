"""Types and values of the Python-to-C translation.

Every Python value a law handles has a static type here: a scalar (real,
integer, boolean), a tuple of reals (kept in C as a flat array), an array
(a pointer, with its shape when known), the parameter record, or a Python
object known at translation time (a module, a function, a constant).
"""

from __future__ import annotations

from dataclasses import dataclass, field

#: The C type of every real number in the generated code (``double`` or ``float``).
REAL = "prescribed_real"


@dataclass(frozen=True)
class Scalar:
    """A number: ``"real"``, ``"int"`` or ``"bool"``."""

    kind: str

    @property
    def c_type(self) -> str:
        """Its C type."""
        return {"real": REAL, "int": "long", "bool": "int"}[self.kind]


REAL_T, INT_T, BOOL_T = Scalar("real"), Scalar("int"), Scalar("bool")


@dataclass(frozen=True)
class Tup:
    """A tuple whose leaves are reals; ``items`` are the element types (Scalar or Tup)."""

    items: tuple

    @property
    def size(self) -> int:
        """Number of real leaves."""
        return sum(i.size if isinstance(i, Tup) else 1 for i in self.items)

    def offset(self, k: int) -> int:
        """Leaf offset of element ``k``."""
        return sum(i.size if isinstance(i, Tup) else 1 for i in self.items[:k])

    @property
    def flat(self) -> bool:
        """Whether every element is a scalar (so a runtime index is allowed)."""
        return all(isinstance(i, Scalar) for i in self.items)


@dataclass(frozen=True)
class Arr:
    """An array of reals.

    ``shape`` holds the extents known at translation time (None where only
    the running code knows one); ``local`` marks an array created by the
    function (a C variable-length array, row-major, its extents in C
    variables).
    """

    ndim: int
    shape: tuple = ()
    writable: bool = False
    local: bool = False


@dataclass(frozen=True)
class Record:
    """The law's parameter record (``p``), a pointer to the ``<law>_params`` struct."""

    fields: tuple  # (name, format, shape) as in prescribed.blocks.layout.Layout


@dataclass(frozen=True, eq=False)
class Py:
    """A Python object known while translating: a module, function or constant."""

    obj: object

    def __eq__(self, other):
        return isinstance(other, Py) and other.obj is self.obj

    def __hash__(self):
        return id(self.obj)


_NOTHING = object()


@dataclass
class Val:
    """A translated value: its type and how C reads it.

    ``c`` is a C expression (scalars), a pointer expression (arrays and tuple
    views); ``items`` are the elements of a tuple written out in the source;
    ``const`` the Python value when it is known at translation time; ``dims``
    the C expressions of a local array's extents; ``bounds`` the least and the largest
    value an integer can take, where the translation knows them (None otherwise).
    """

    type: object
    c: str = ""
    items: list | None = None
    const: object = _NOTHING
    offset: int = 0
    dims: tuple = field(default_factory=tuple)
    bounds: tuple | None = None

    @property
    def known(self) -> bool:
        """Whether the Python value is known at translation time."""
        return self.const is not _NOTHING


def unify(a, b):
    """The type of a value that may be ``a`` or ``b`` (None if they cannot be one)."""
    if a == b:
        return a
    if isinstance(a, Scalar) and isinstance(b, Scalar):
        if "real" in (a.kind, b.kind):
            return REAL_T
        return INT_T
    if isinstance(a, Tup) and isinstance(b, Tup) and len(a.items) == len(b.items):
        items = tuple(unify(x, y) for x, y in zip(a.items, b.items, strict=True))
        return None if None in items else Tup(items)
    return None


def tuple_of(t) -> Tup:
    """A tuple type with every scalar leaf made real (tuples hold reals in C)."""
    return Tup(tuple(tuple_of(i) if isinstance(i, Tup) else REAL_T for i in t.items))
