"""The tutorials in docs/tutorials/ run as a reader would run them, and say what they show.

Each page runs in a fresh folder (``tools/run_tutorials.py``: its python and bash blocks in
order, one namespace per page). The checks below are the statements the page's text makes
about its numbers; a page without checks fails.
"""

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.requirements import require_compiler, require_extra

ROOT = Path(__file__).resolve().parents[2]
TUTORIALS = ROOT / "docs" / "tutorials"

_spec = importlib.util.spec_from_file_location("run_tutorials", ROOT / "tools" / "run_tutorials.py")
assert _spec is not None and _spec.loader is not None
runner = importlib.util.module_from_spec(_spec)
sys.modules.setdefault("run_tutorials", runner)
_spec.loader.exec_module(runner)


def _reproduce(ns):
    results = ns["results"]
    assert results["paper-ts6"].statuses()[0].label == "gimbal_lock"
    accel = results["paper-ts6-accel"].metrics_of(0)
    assert accel["status"] == "ok" and accel["error_at_ts"] < 1e-7
    assert ns["at"][5.0] > 0.1 and ns["at"][6.0] < 1e-7  # six orders in the last second
    main = {rec["case"]: rec for rec in ns["summary"]["main"]}
    assert {k: r["status"] for k, r in main.items()} == {
        "paper-ts6": "gimbal_lock",
        "paper-ts12": "gimbal_lock",
        "paper-ts6-accel": "ok",
        "paper-ts12-accel": "ok",
    }
    assert ns["reached"] == ["paper-ts6-accel", "paper-ts12-accel"]
    assert ns["stayed"] == []
    assert all(0.016 < main[c]["steady_error"] < 0.017 for c in ns["reached"])
    assert all(main[c]["peak_torque"] < 1.0 for c in ns["reached"])
    assert 6.3 < main["paper-ts12"]["end_time"] < 6.4 < 12.0
    assert ns["kept"] is True


def _own_law(ns):
    assert ns["caught"] == "zero error at rest gives zero torque"
    assert ns["tau"][0] == pytest.approx(-0.039 * 49.0 * 0.1)
    t = ns["table"]

    def cell(reading, law, column):
        return t.loc[(reading, law), column]

    for reading in ("acceleration", "torque"):
        assert cell(reading, "EulerPD+eso", "within tol at ts") == 100  # 200 of 200
        assert cell(reading, "EulerPD+eso", "after ts, max") < 0.002
        assert cell(reading, "backstepping", "within tol at ts") == 0
    assert cell("acceleration", "paper-ppt", "within tol at ts") == 100
    assert cell("acceleration", "EulerPD", "within tol at ts") == 100
    assert cell("torque", "EulerPD", "within tol at ts") == 0
    assert cell("torque", "paper-ppt", "within tol at ts") < 50  # most miss the deadline
    assert cell("torque", "paper-ppt", "ok") < 100
    assert 0.016 < cell("acceleration", "paper-ppt", "after ts, max") < 0.017
    assert cell("acceleration", "EulerPD", "after ts, max") < 0.0165  # below backstepping's
    assert cell("torque", "EulerPD", "after ts, max") == pytest.approx(12.8 / 49.0, rel=0.1)
    assert cell("acceleration", "EulerPD", "peak |τ| p50") > 4 * cell(
        "acceleration", "paper-ppt", "peak |τ| p50"
    )
    assert cell("torque", "paper-ppt", "peak |τ| p50") > 1e3
    for reading in ("acceleration", "torque"):
        assert cell(reading, "px4", "within tol at ts") == 0 and cell(reading, "px4", "ok") == 100
    assert 0.075 * 0.9 < cell("acceleration", "px4", "after ts, max") < 0.075 * 1.25  # P-loop lag
    assert 0.25 < cell("torque", "px4", "after ts, max") < 0.4


def _certify(ns):
    paper, pt = (
        ns["records"][f"controller = {{'kind': '{k}', 'ts': 6.0}}"]
        for k in ("paper-ppt", "pt-observer")
    )
    assert paper["valid"] == pt["valid"] == 200
    assert paper["success"] < 0.3 * 200
    assert paper["statuses"].get("ok", 0) > paper["success"]  # most failures end ok, far off
    assert paper["statuses"].get("gimbal_lock", 0) > 0
    assert paper["reach_time"]["p50"] >= 5.9
    assert paper["peak_torque"]["p50"] > 1e4
    assert pt["success"] == 200 and pt["statuses"] == {"ok": 200}
    assert pt["failure_upper_bound_95"] == pytest.approx(0.0149, abs=1e-4)
    assert pt["reach_time"]["max"] < 5.0  # seconds before ts
    assert pt["peak_torque"]["max"] < 1.0
    assert ns["same_rows"] is True and ns["same_counts"] is True


def _what_breaks(ns):
    t = ns["table"]

    def kept(condition, law):
        return int(t.loc[(condition, law), "kept"].split("/")[0])

    every = ns["REALISATIONS"]
    for condition in ns["conditions"]:
        assert kept(condition, "pt-observer") == every, condition
        if condition != "sensor noise":
            assert kept(condition, "paper-ppt") == every, condition
    assert kept("sensor noise", "paper-ppt") <= every // 2
    assert "gimbal_lock" in t.loc[("sensor noise", "paper-ppt"), "statuses"]
    assert t.loc[("sensor noise", "paper-ppt"), "peak |τ| max"] > 1e4
    assert t.loc[("sensor noise", "pt-observer"), "at ts max"] < 1e-3
    assert t.loc[("sensor noise", "pt-observer"), "peak |τ| max"] < 1.0
    rotors = t.loc[("rotors, 20 ms lag", "paper-ppt")]
    ideal = t.loc[("ideal loop, 1 kHz", "paper-ppt")]
    assert rotors["at ts max"] > 100 * ideal["at ts max"]
    assert rotors["peak |τ| max"] > 4.19 and rotors["saturated (s)"] > 0  # beyond the rotors
    for law in ("paper-ppt", "pt-observer"):
        assert 1e-4 < t.loc[("1 ms sensor delay", law), "at ts max"] < 1e-3
    everything = t.loc[("all of these at 1 kHz", "paper-ppt")]
    assert everything["peak |τ| max"] > 1e3 and everything["saturated (s)"] > 0.01
    assert ns["lag_runs"][0.02]["status"] == "ok"
    assert ns["lag_runs"][0.0]["status"] == "gimbal_lock"
    torque = ns["results"]
    assert (torque["torque", "ideal loop, 1 kHz", "paper-ppt"]["status"] != "ok").all()
    assert (torque["torque", "all of these at 1 kHz", "paper-ppt"]["status"] != "ok").all()
    worst = torque["torque", "all of these at 1 kHz", "pt-observer"]["error_at_ts"].max()
    assert (torque["torque", "all of these at 1 kHz", "pt-observer"]["status"] == "ok").all()
    assert math.isfinite(worst) and worst < 1e-3


def _to_c(ns):
    errors, t, ts = ns["errors"], ns["t"], ns["ts"]
    for carry in (True, False):
        assert errors["double", carry].max() <= 1e-13  # "within 1e-13" (the tests assert 1e-12)
    once, carried = errors["float", False], errors["float", True]
    assert 5e-8 < float(np.median(once)) < 3e-7  # about one float rounding
    assert 3e-6 < once.max() < 3e-5
    short = (t > ts - 0.2) & (t < ts - 0.05)  # the time to go short, not yet held
    assert 1e-6 < float(np.median(once[short])) < 1e-5
    assert float(np.median(once[(t >= ts - 0.05) & (t < ts + 1e-3)])) < 3e-7  # held
    assert 3e-4 < carried.max() < 3e-3 and 30 < carried.max() / once.max() < 300
    assert np.median(carried[t > 3.0]) == pytest.approx(1e-4, rel=0.8)
    momentum = ns["x"][:, 3:] * np.diag(ns["scenario"].plant.inertia)
    assert 0.2 < np.abs(np.diff(momentum, axis=0)).max() <= 0.3
    closed = ns["closed"]
    assert closed["periods"] == 30_000 and ns["python"]["status"] == "ok"
    assert closed["state"] < 1e-14 and closed["torque"] < 1e-14
    for when in ("at ts", "after ts"):
        assert closed[f"{when}, C"] == pytest.approx(closed[f"{when}, Python"], rel=1e-9)
    assert closed["at ts, C"] == pytest.approx(3.8e-6, rel=0.05)
    assert ns["scenario"].tol == 0.01


CHECKS = {
    "01-reproduce.md": _reproduce,
    "02-your-own-law.md": _own_law,
    "03-certify.md": _certify,
    "04-what-breaks.md": _what_breaks,
    "05-to-c.md": _to_c,
}
#: What a page needs besides Python, checked before it runs.
NEEDS = {
    "03-certify.md": lambda: require_extra("dask", "dask", "distributed"),
    "05-to-c.md": require_compiler,
}
PAGES = sorted(TUTORIALS.glob("*.md"))


def test_every_tutorial_has_checks():
    assert sorted(p.name for p in PAGES) == sorted(CHECKS)


@pytest.mark.tutorials
@pytest.mark.parametrize("page", PAGES, ids=[p.stem for p in PAGES])
def test_tutorial(page, tmp_path, monkeypatch):
    monkeypatch.setenv("MPLBACKEND", "Agg")
    if page.name in NEEDS:
        NEEDS[page.name]()
    namespace, _ = runner.run_page(page, tmp_path, echo=False)
    for figure in runner.figures(page):  # the page shows what its code drew
        assert (tmp_path / figure).stat().st_size > 1000, figure
    CHECKS[page.name](namespace)


def test_blocks_are_read_as_documented(tmp_path):
    page = tmp_path / "page.md"
    page.write_text(
        "text\n\n```python\nx = 1\n```\n\n<!-- output -->\n```text\nold\n```\n\n"
        "```toml\n# file: a.toml\nk = 1\n```\n\n<!-- not run -->\n```bash\nexit 1\n```\n"
        "\n```bash\necho $((1 + 1))\n```\n",
        encoding="utf-8",
    )
    roles = [(b.role, b.first) for b in runner.blocks(page)]
    assert roles == [("python", 4), ("output", 9), ("file", 13), ("shown", 19), ("bash", 23)]
    namespace, outputs = runner.run_page(page, tmp_path / "work", echo=False)
    assert namespace["x"] == 1
    assert (tmp_path / "work" / "a.toml").read_text() == "# file: a.toml\nk = 1\n"
    assert outputs == {9: ""}
    assert "old" not in runner._with_outputs(page, {9: "new"})
