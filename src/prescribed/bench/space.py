"""What a tuning may change: numeric fields of a law, each within a declared range.

A range is ``(low, high, scale)`` with ``low < high`` finite and ``scale`` ``"log"``
(``low > 0``) or ``"linear"``. A law declares it on a field::

    gain: float = field(default=2.0, metadata={"tune": (0.2, 20.0, "log")})

or a ranges file gives it, replacing every declared range (only the file's fields are
tuned)::

    [tune]
    gain = [0.2, 20.0, "log"]

The search runs in the unit cube: field value x ↦ u = (ln x − ln low)/(ln high − ln low)
on a log scale, u = (x − low)/(high − low) on a linear one, u ∈ [0, 1].
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from ..scenario.document import read_document

#: The key of a field's metadata (and of a ranges file's table) that holds its range.
TUNE_KEY = "tune"
SCALES = ("log", "linear")
#: Fields a tuning never changes: the suite sets them (``ts = deadline``).
FIXED_FIELDS = ("ts",)


class RangeError(ValueError):
    """A range, a ranges file or a field that cannot be tuned; the message is one line."""


@dataclass(frozen=True)
class Range:
    """The interval a field is searched in, and the scale of the search."""

    name: str
    low: float
    high: float
    scale: str

    def to_unit(self, value: float) -> float:
        """``value`` clipped into [low, high], as its position u ∈ [0, 1]."""
        x = min(max(float(value), self.low), self.high)
        if self.scale == "log":
            return math.log(x / self.low) / math.log(self.high / self.low)
        return (x - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        """The field value at position ``u`` (clipped into [0, 1])."""
        u = min(max(float(u), 0.0), 1.0)
        if self.scale == "log":
            return self.low * (self.high / self.low) ** u
        return self.low + u * (self.high - self.low)

    def as_list(self) -> list:
        """``[low, high, scale]``, as a ranges file writes it."""
        return [self.low, self.high, self.scale]


def check_range(name: str, given, where: str) -> Range:
    """A :class:`Range` from ``given`` = (low, high, scale); ``where`` prefixes the message."""
    if not isinstance(given, list | tuple) or len(given) != 3:
        raise RangeError(f'{where}: must be [low, high, "log" or "linear"], got {given!r}')
    low, high, scale = given
    if scale not in SCALES:
        raise RangeError(f'{where}: the scale must be "log" or "linear", got {scale!r}')
    numbers = all(isinstance(v, int | float) and not isinstance(v, bool) for v in (low, high))
    if not numbers or not (math.isfinite(low) and math.isfinite(high)):
        raise RangeError(f"{where}: low and high must be finite numbers, got {low!r}, {high!r}")
    if low == high:
        raise RangeError(f"{where}: the range [{low:g}, {high:g}] is empty (low = high)")
    if low > high:
        raise RangeError(f"{where}: the range [{low:g}, {high:g}] is inverted (low > high)")
    if scale == "log" and low <= 0:
        raise RangeError(f"{where}: a log range needs low > 0, got {low:g}")
    return Range(name, float(low), float(high), scale)


def default_of(cls, name: str) -> float:
    """The numeric default of field ``name`` of the law class ``cls``."""
    for f in dataclasses.fields(cls):
        if f.name == name:
            value = f.default
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise RangeError(
                    f"{name}: only a field with a number as its default can be "
                    f"tuned; its default is {value!r}"
                )
            return float(value)
    raise RangeError(
        f"{name}: {cls.__qualname__} has no such field; its fields are "
        f"{', '.join(f.name for f in dataclasses.fields(cls))}"
    )


def _checked(cls, ranges: dict[str, Range], where: str) -> dict[str, Range]:
    for name in ranges:
        if name in FIXED_FIELDS:
            raise RangeError(f"{where}.{name}: is set by the suite (ts = deadline) and not tuned")
        try:
            default_of(cls, name)
        except RangeError as exc:
            raise RangeError(f"{where}.{exc}") from None
    return dict(sorted(ranges.items()))


def declared_ranges(cls) -> dict[str, Range]:
    """{field: range} of every field of ``cls`` whose metadata declares one, by name."""
    found = {
        f.name: check_range(f.name, f.metadata[TUNE_KEY], f"{cls.__qualname__}.{f.name}")
        for f in dataclasses.fields(cls)
        if TUNE_KEY in f.metadata
    }
    return _checked(cls, found, cls.__qualname__)


def file_ranges(path, cls, max_bytes: int | None = None) -> dict[str, Range]:
    """{field: range} of a ranges file's ``[tune]`` table (see the module docstring)."""
    document = read_document(path) if max_bytes is None else read_document(path, max_bytes)
    unknown = [k for k in document if k != TUNE_KEY]
    if unknown:
        raise RangeError(f"{unknown[0]}: unknown key; a ranges file holds one [tune] table")
    table = document.get(TUNE_KEY)
    if not isinstance(table, dict) or not table:
        raise RangeError('tune: give at least one field = [low, high, "log" or "linear"]')
    given = {name: check_range(name, value, f"tune.{name}") for name, value in table.items()}
    return _checked(cls, given, "tune")


def tune_space(cls, path=None, max_bytes: int | None = None) -> dict[str, Range]:
    """The ranges a tuning of ``cls`` searches: the file's if ``path`` is given, else the
    declared ones. Raises :class:`RangeError` when there are none."""
    ranges = declared_ranges(cls) if path is None else file_ranges(path, cls, max_bytes)
    if not ranges:
        raise RangeError(
            f"{cls.__qualname__} has no tunable fields: declare "
            'field(metadata={"tune": (low, high, "log")}) or give --ranges FILE '
            "with a [tune] table"
        )
    return ranges
