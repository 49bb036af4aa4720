"""The parameter layout of a law: :mod:`prescribed.blocks.layout`, under its former name."""

from ..blocks.layout import (
    Layout,
    check_defaults,
    default_of,
    default_shapes,
    enum_code,
    layout_of,
    plant_default,
    records,
    stack_rows,
)

__all__ = [
    "Layout",
    "check_defaults",
    "default_of",
    "default_shapes",
    "enum_code",
    "layout_of",
    "plant_default",
    "records",
    "stack_rows",
]
