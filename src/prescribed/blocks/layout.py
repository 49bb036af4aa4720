"""Parameter layouts generated from a block's dataclass: one NumPy record per run.

Each field becomes a named field of a structured dtype (aligned), so compiled
code reads ``p.kp`` and array fields as arrays (``p.inertia[0, 0]``) on the
single-run, batch and sweep paths alike. Nobody writes offsets.

Field values map to record fields as follows: ``bool`` → ``bool``, ``int`` →
``int64``, ``float`` → ``float64``, an :class:`enum.Enum` member → ``int64``
(its position in the enum, see :func:`enum_code`), anything array-like of
numbers → ``float64`` with the value's shape. A field still holding a
:func:`~prescribed.from_plant` marker (a law not bound to a vehicle) stores the
default vehicle's value.
"""

from __future__ import annotations

import dataclasses
import enum
import functools
import numbers
import warnings
from dataclasses import dataclass

import numpy as np

from .._from_plant import is_from_plant, resolved

_PLACEHOLDER = "_unused"


def enum_code(member: enum.Enum) -> int:
    """The integer a record stores for an enum member: its position in the enum."""
    return list(type(member)).index(member)


@dataclass(frozen=True)
class Layout:
    """The record layout of a parameter dataclass.

    Attributes
    ----------
    fields : tuple of (name, format, shape)
        In declaration order; ``format`` is a NumPy type code.
    """

    fields: tuple

    @functools.cached_property
    def dtype(self) -> np.dtype:
        """The aligned structured dtype."""
        return np.dtype([(n, f, s) for n, f, s in self.fields], align=True)

    @property
    def key(self) -> str:
        """A string that identifies the layout (for compile caches)."""
        return repr(self.fields)

    def record(self, obj) -> np.ndarray:
        """``obj``'s values as one record, shape (1,) of :attr:`dtype`."""
        out = np.zeros(1, self.dtype)
        for name, _, shape in self.fields:
            if name == _PLACEHOLDER:
                continue
            value = resolved(getattr(obj, name))
            if isinstance(value, enum.Enum):
                value = enum_code(value)
            out[name][0] = np.asarray(value, dtype=float) if shape else value
        return out

    def row(self, obj) -> np.ndarray:
        """``obj``'s record as raw bytes, shape (itemsize,) of uint8."""
        return self.record(obj).view(np.uint8)


def _field_format(cls, name, value):
    value = resolved(value)
    if isinstance(value, bool | np.bool_):
        return "?", ()
    if isinstance(value, enum.Enum):
        return "i8", ()
    if isinstance(value, numbers.Integral):
        return "i8", ()
    if isinstance(value, numbers.Real):
        return "f8", ()
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = None
    if arr is None or arr.ndim == 0 or arr.size == 0:
        raise TypeError(
            f"{cls.__qualname__}.{name}: a law's fields must be numbers, booleans, enums or "
            f"arrays of numbers, got {type(value).__name__} {value!r}"
        )
    return "f8", arr.shape


def layout_of(obj) -> Layout:
    """The layout of a dataclass instance's fields (shapes taken from its values).

    A field declared with ``metadata={"record": False}`` is left out (for values
    that only the Python side reads, such as an optional deadline). Instances
    are frozen, so the layout is computed once and kept on the instance.
    """
    own = getattr(obj, "__dict__", None)
    if own is None:  # a dataclass with __slots__: nothing to keep the layout on
        return _layout_of(obj)
    cached = own.get(_CACHE)
    if cached is not None:
        return cached
    key = (
        type(obj),
        *(
            (type(v), np.shape(v) if isinstance(v, np.ndarray | tuple | list) else ())
            for v in own.values()
        ),
    )
    layout = _BY_SHAPE.get(key)
    if layout is None:
        layout = _BY_SHAPE.setdefault(key, _layout_of(obj))
    own[_CACHE] = layout
    return layout


_CACHE = "_prescribed_layout"
_BY_SHAPE: dict[tuple, Layout] = {}  # the layout of each class and field shapes, computed once


def default_of(f: dataclasses.Field):
    """A dataclass field's default value (``dataclasses.MISSING`` without one).

    A :func:`~prescribed.from_plant` default gives the default vehicle's value
    (see :func:`plant_default` for the marker itself).
    """
    if f.default is not dataclasses.MISSING:
        return resolved(f.default)
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def default_shapes(cls) -> dict:
    """The shape of each array field's default, as the class holds it once built.

    A class that normalises a field in ``__post_init__`` (a diagonal inertia
    held as 3×3, say) gives the normalised shape; a class that cannot be built
    from its defaults gives its declared defaults' shapes.
    """
    shapes = _SHAPES.get(cls)
    if shapes is not None:
        return shapes
    try:
        with warnings.catch_warnings():  # the class warns where its user builds it, not here
            warnings.simplefilter("ignore")
            built = cls()
    except Exception:  # required fields, or defaults the class itself refuses
        built = None
    shapes = {}
    for f in dataclasses.fields(cls):
        default = default_of(f) if built is None else resolved(getattr(built, f.name, None))
        if (
            default is not dataclasses.MISSING
            and not np.isscalar(default)
            and not isinstance(default, enum.Enum)
        ):
            try:
                shapes[f.name] = np.shape(np.asarray(default, dtype=float))
            except (TypeError, ValueError):
                continue
    return _SHAPES.setdefault(cls, shapes)


_SHAPES: dict[type, dict] = {}  # each class's default shapes, computed once


def plant_default(f: dataclasses.Field):
    """The field's :func:`~prescribed.from_plant` marker, or None if its default is none."""
    return f.default if is_from_plant(f.default) else None


def check_defaults(cls) -> None:
    """Raise TypeError if a field's default cannot be a record field (at registration)."""
    for f in dataclasses.fields(cls):
        if is_from_plant(f.default):  # a number or the 3×3 inertia, by construction
            continue
        default = default_of(f)
        if f.metadata.get("record", True) and default is not dataclasses.MISSING:
            _field_format(cls, f.name, default)


def _layout_of(obj) -> Layout:
    cls = type(obj)
    fields = []
    for f in dataclasses.fields(obj):
        if not f.metadata.get("record", True):
            continue
        fmt, shape = _field_format(cls, f.name, getattr(obj, f.name))
        expected = default_shapes(cls).get(f.name, ()) if f.init else ()
        if shape and expected and expected != shape:  # compiled code reads the default's shape
            raise ValueError(f"{f.name} must have shape {expected} like its default, got {shape}")
        fields.append((f.name, fmt, shape))
    if not fields:  # a record needs one field; a law without parameters gets a placeholder
        fields.append((_PLACEHOLDER, "f8", ()))
    return Layout(tuple(fields))


def stack_rows(objs, layout: Layout) -> np.ndarray:
    """Records of several instances of one layout, shape (N, itemsize) of uint8."""
    if objs:
        records = np.concatenate([layout.record(o) for o in objs])
    else:
        records = np.zeros(0, layout.dtype)
    return np.ascontiguousarray(records.view(np.uint8).reshape(len(objs), layout.dtype.itemsize))


def records(objs) -> np.ndarray:
    """The records of instances that share one layout, shape (N,) of the layout's dtype.

    With ``NUMBA_DISABLE_JIT=1`` (the interpreter runs the loop) they are a
    ``numpy.recarray``, so that plain Python reads the fields by name too.
    """
    import numba

    layout = layout_of(objs[0])
    if len(objs) == 1 and hasattr(objs[0], "__dict__"):  # kept on the (frozen) instance
        out = objs[0].__dict__.get(_RECORD)
        if out is None:
            out = objs[0].__dict__.setdefault(_RECORD, layout.record(objs[0]))
    else:
        out = np.concatenate([layout.record(o) for o in objs])
    return out.view(np.recarray) if numba.config.DISABLE_JIT else out  # type: ignore[attr-defined]


_RECORD = "_prescribed_record"
