"""The certificate counts runs whose sampled scenario is invalid apart from claim failures."""

import json
from pathlib import Path

import pandas as pd

from prescribed.cli import main
from prescribed.study.certificate import failure_upper_bound

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"


def _base(tmp_path):
    text = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    (tmp_path / "base.toml").write_text(
        text.replace("duration = 30.0", "duration = 2.0").replace("ts = 6.0", "ts = 1.5")
    )


def _records(out):
    return json.loads((out / "certificate.json").read_text()), pd.read_parquet(out / "runs.parquet")


def test_invalid_runs_are_not_claim_failures(tmp_path):
    _base(tmp_path)
    path = tmp_path / "sweep.toml"
    # with seed 2, samples 1, 3 and 6 draw ts = 5 s > duration: invalid in both cells
    path.write_text(
        'runs = 8\nseed = 2\nchunk = 5\nscenario = "base.toml"\n[vary]\n'
        '"controller.ts" = { choice = [1.5, 5.0] }\n[grid]\n'
        '"disturbance.enters" = ["torque", "acceleration"]\n'
    )
    out = tmp_path / "o"
    assert main(["sweep", str(path), "--out", str(out)]) == 0
    records, table = _records(out)
    assert len(table) == 16 and (table["status"] == "invalid").sum() == 6
    for rec in records:
        cell = table[table["cell"] == rec["cell"]]
        success = int(((cell["status"] == "ok") & (cell["error_at_ts"] <= 0.01)).sum())
        assert (rec["runs"], rec["invalid"], rec["valid"]) == (8, 3, 5)
        assert rec["success"] == success and rec["failures"] == 5 - success
        assert rec["success_fraction"] == success / 5
        assert rec["failure_upper_bound_95"] == failure_upper_bound(5 - success, 5)
    accel = next(r for r in records if "acceleration" in r["label"])
    assert accel["failures"] == 0 and accel["success"] == 5  # the 3 invalid runs do not count
    text = (out / "certificate.md").read_text()
    assert "| runs | invalid | statuses |" in text
    assert (
        "| disturbance.enters = acceleration | 1.5 | 8 | 3 | invalid 3, ok 5 | 5 (100.0 %) |"
        in text
    )
    assert (
        "- disturbance.enters = acceleration: the claim holds in every valid run (5 of 5 succeed)"
    ) in text
    assert "3 runs had an invalid sampled scenario and are not counted." in text


def test_a_cell_with_no_valid_run_is_reported_as_untested(tmp_path):
    _base(tmp_path)
    path = tmp_path / "sweep.toml"
    path.write_text(
        'runs = 3\nscenario = "base.toml"\n[grid]\n"controller.ts" = [1.5, 5.0, 1.0]\n'
    )  # the middle cell: ts > duration
    out = tmp_path / "o"
    assert main(["sweep", str(path), "--out", str(out)]) == 0
    records, _ = _records(out)
    untested = records[1]
    assert (untested["invalid"], untested["valid"], untested["failures"]) == (3, 0, 0)
    assert untested["success_fraction"] is None and untested["failure_upper_bound_95"] is None
    assert "NaN" not in (out / "certificate.json").read_text()
    assert all(r["invalid"] == 0 and r["valid"] == 3 for r in (records[0], records[2]))
    text = (out / "certificate.md").read_text()
    assert "- controller.ts = 5.0: no valid run, so the claim was not tested." in text
    assert "| controller.ts = 5.0 | 5 | 3 | 3 | invalid 3 | 0 (—) |" in text
