"""The installed package's kinds resolve by name, through the entry-point group, on the CLI too.

Needs ``pip install -e plugins/prescribed-lawbook``: the kinds exist only as
installed entry points, so these tests fail (they do not skip) without it.
"""

from __future__ import annotations

import importlib.metadata
import json
import os
import subprocess
import sys

import prescribed as ps
import pytest
from prescribed.control.registry import ENTRY_POINT_GROUP, kind_of, law_class

from prescribed_lawbook import ArctanPredefined, GammaPredefined, TimeScaledFiniteTime

KINDS = {
    "lawbook-gamma": GammaPredefined,
    "lawbook-arctan": ArctanPredefined,
    "lawbook-time-scaled": TimeScaledFiniteTime,
}

SCENARIO = """\
title = "Section IV without disturbance, {kind}"
duration = 8.0

[plant]
inertia = [0.039, 0.039, 0.071]

[initial]
attitude = [0.3, 0.2, -0.4]
rate = [0.0, 0.0, 0.0]

[reference]
kind = "sinusoid"
amplitude = [0.3, 0.3, 0.0]
frequency = [1.0, 1.0, 0.0]
phase = [0.0, 1.5707963267948966, 0.0]

[controller]
kind = "{kind}"
"""


def _installed():
    found = {ep.name: ep for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP)}
    missing = sorted(set(KINDS) - set(found))
    if missing:
        pytest.fail(
            f"entry points {missing} not installed: pip install -e plugins/prescribed-lawbook"
        )
    return found


def _cli(*args, cwd):
    """``python -m prescribed ...`` in a fresh process, from a folder that holds no law module."""
    return subprocess.run(
        [sys.executable, "-m", "prescribed", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONDONTWRITEBYTECODE": "1"},
    )


@pytest.mark.parametrize("kind", list(KINDS))
def test_kind_resolves_to_its_class_through_the_entry_point(kind):
    entry = _installed()[kind]
    assert entry.load() is KINDS[kind]
    assert law_class(kind) is KINDS[kind]
    assert kind_of(KINDS[kind]()) == kind
    assert isinstance(ps.controller(kind), KINDS[kind])


def test_prescribed_run_names_the_kind(tmp_path):
    _installed()
    (tmp_path / "gamma.toml").write_text(SCENARIO.format(kind="lawbook-gamma"))
    done = _cli("run", "gamma.toml", "--out", "out", "--strict", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    metrics = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert metrics["settling_time"] < GammaPredefined().settling_bound


def test_prescribed_compare_names_the_kinds(tmp_path):
    _installed()
    (tmp_path / "s.toml").write_text(SCENARIO.format(kind="lawbook-arctan"))
    done = _cli("compare", "s.toml", "--controllers", ",".join(KINDS), "--out", "cmp", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    rows = {
        row["controller"]: row
        for row in json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    }
    assert set(rows) == set(KINDS)
    assert all(row["status"] == "ok" for row in rows.values())
    for kind in ("lawbook-gamma", "lawbook-arctan"):  # the autonomous cascades: t1 + t2
        assert rows[kind]["settling_time"] < rows[kind]["settling_bound"]
    assert rows["lawbook-time-scaled"]["error_at_ts"] < 1e-5  # read at its own ts
