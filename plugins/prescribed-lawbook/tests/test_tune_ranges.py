"""The tune ranges of the lawbook's laws hold their defaults, and their ends make valid laws."""

import pytest
from prescribed.bench.space import declared_ranges, default_of

from prescribed_lawbook.arctan import ArctanPredefined
from prescribed_lawbook.gamma import GammaPredefined
from prescribed_lawbook.time_scaled import TimeScaledFiniteTime


@pytest.mark.parametrize("cls", [GammaPredefined, ArctanPredefined, TimeScaledFiniteTime])
def test_every_range_holds_its_default_and_its_ends_are_valid(cls):
    ranges = declared_ranges(cls)
    assert ranges
    for name, r in ranges.items():
        assert r.low < r.high and r.low <= default_of(cls, name) <= r.high
    for end in ("low", "high"):
        law = cls(**{name: getattr(r, end) for name, r in ranges.items()})
        assert all(getattr(law, name) == getattr(r, end) for name, r in ranges.items())


def test_the_stage_times_tuned_together_fit_the_suites_deadline_only_inside_it():
    for cls in (GammaPredefined, ArctanPredefined):
        r = declared_ranges(cls)
        assert r["t1"].low + r["t2"].low < 6.0 <= r["t1"].high + r["t2"].high
