"""The tune ranges the built-in laws declare: well formed, and each holding the law's default.

CMA-ES starts from the defaults (evaluation 1 of every tuning), so a default outside its own
range, an inverted range or a log range through zero would make the search start off its box.
"""

import dataclasses
import math
import warnings

import pytest

from prescribed.bench.space import declared_ranges, default_of
from prescribed.control.pt_scaling import UnboundedTorqueWarning
from prescribed.control.registry import BUILTIN, law_class

TUNED = sorted(kind for kind in BUILTIN if declared_ranges(law_class(kind)))


def test_the_main_laws_declare_ranges():
    for kind in (
        "paper-ppt",
        "backstepping",
        "pt-scaling",
        "pt-observer",
        "finite-time",
        "fixed-time",
        "predefined-time",
        "se3-attitude",
        "smc",
    ):
        assert kind in TUNED


@pytest.mark.parametrize("kind", TUNED)
def test_each_range_is_ordered_and_holds_the_default(kind):
    cls = law_class(kind)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name, r in declared_ranges(cls).items():
        assert name in fields and fields[name].init
        assert math.isfinite(r.low) and math.isfinite(r.high) and r.low < r.high
        assert r.scale in ("log", "linear") and (r.scale == "linear" or r.low > 0)
        assert r.low <= default_of(cls, name) <= r.high, (kind, name)


@pytest.mark.parametrize("kind", TUNED)
def test_the_ends_of_every_range_make_a_valid_law(kind):
    cls = law_class(kind)
    ranges = declared_ranges(cls)
    for end in ("low", "high"):
        with warnings.catch_warnings():  # a range may reach a documented, warned-of region
            warnings.simplefilter("ignore", UnboundedTorqueWarning)
            law = cls(**{name: getattr(r, end) for name, r in ranges.items()})
        for name, r in ranges.items():
            assert getattr(law, name) == pytest.approx(getattr(r, end))
