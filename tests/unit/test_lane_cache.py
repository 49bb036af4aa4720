"""The lane libraries' cache keeps the most recently used and drops the stale."""

import os

import pytest

from prescribed.sim.backends import lanes

DAY = 86400.0


@pytest.fixture
def library(tmp_path, monkeypatch):
    monkeypatch.setattr(lanes, "library_folder", lambda: tmp_path)

    def make(name: str, age_s: float, now: float) -> None:
        path = tmp_path / f"lanes-{name}.so"
        path.write_bytes(b"\0")
        os.utime(path, (now - age_s, now - age_s))

    return make


def test_libraries_beyond_the_cap_go_least_recently_used_first(library, monkeypatch, tmp_path):
    now = 1e9
    monkeypatch.setattr(lanes, "MAX_LIBRARIES", 2)
    for k, age in enumerate((5 * 3600, 2 * 3600, 3 * 3600, 10 * 3600)):
        library(str(k), age, now)
    dropped = lanes.evict_libraries(now)
    assert sorted(dropped) == ["lanes-0.so", "lanes-3.so"]  # the two used longest ago
    assert sorted(p.name for p in tmp_path.iterdir()) == ["lanes-1.so", "lanes-2.so"]


def test_a_library_unused_for_the_age_cap_goes_and_a_recent_one_stays(library, monkeypatch):
    now = 1e9
    monkeypatch.setattr(lanes, "MAX_LIBRARIES", 1)
    library("stale", (lanes.MAX_AGE_DAYS + 1) * DAY, now)
    library("fresh", 60.0, now)
    library("fresher", 30.0, now)  # beyond the count cap, but loaded a minute ago
    assert lanes.evict_libraries(now) == ["lanes-stale.so"]


def test_an_empty_or_missing_folder_drops_nothing(monkeypatch, tmp_path):
    monkeypatch.setattr(lanes, "library_folder", lambda: tmp_path / "none")
    assert lanes.evict_libraries() == []
