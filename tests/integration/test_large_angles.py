"""The large-angle study: both plants, the same states, outcomes that add up."""

import json

import numpy as np
import pytest

from prescribed.cli import main
from prescribed.model.quaternion import quaternion_to_euler
from prescribed.reproduction.large_angles import OUTCOMES, SETS, initial_states, run_study


def test_initial_sets_are_what_they_say(rng):
    so3 = initial_states("so3", 500)
    assert so3.shape == (500, 7) and np.allclose(np.linalg.norm(so3[:, :4], axis=1), 1.0)
    assert np.all(np.abs(so3[:, 4:]) <= 2.0)
    angles = quaternion_to_euler(initial_states("pitch80", 500)[:, :4])
    assert np.abs(angles[:, 1]).max() <= np.deg2rad(80) + 1e-12
    assert np.abs(angles[:, 1]).max() > np.deg2rad(75)  # the set reaches far
    assert np.abs(angles[:, [0, 2]]).max() <= 1.0 + 1e-12
    assert np.array_equal(initial_states("so3", 50), initial_states("so3", 50))  # seeded


@pytest.fixture(scope="module")
def records():
    return run_study(runs=12, laws=["paper-ppt", "cascade-pid"], duration=7.0)


def test_every_combination_is_reported_and_outcomes_add_up(records):
    assert len(records) == 2 * 2 * 2 * len(SETS)
    for rec in records:
        total = rec["ok"] + rec["law_singular"] + rec["gimbal_lock"] + rec["diverged"]
        assert total == pytest.approx(1.0) and rec["converged"] <= rec["ok"]
        assert rec["runs"] == 12 and len(OUTCOMES) == 5


def test_the_quaternion_plant_never_stops_in_gimbal_lock(records):
    quat = [r for r in records if r["plant"] == "quaternion"]
    assert all(r["gimbal_lock"] == 0.0 for r in quat)
    cascade = [r for r in quat if r["controller"] == "cascade-pid"]  # computes with S⁻¹ only
    assert all(r["law_singular"] == 0.0 for r in cascade)


def test_the_cli_writes_the_study_and_refuses_bad_runs(tmp_path, capsys):
    out = tmp_path / "la"
    assert (
        main(["large-angles", "--runs", "2", "--controllers", "pt-observer", "--out", str(out)])
        == 0
    )
    records = json.loads((out / "large_angles.json").read_text())
    assert {r["controller"] for r in records} == {"pt-observer"}
    assert (out / "outcomes_quaternion_torque.png").is_file()
    assert "every run converged by ts for" in (out / "large_angles.md").read_text()
    capsys.readouterr()
    assert main(["large-angles", "--runs", "0", "--out", str(tmp_path / "b")]) == 2
    assert capsys.readouterr().err.strip() == (
        "prescribed: error: --runs: must be an integer in [1, 100000], got 0"
    )
    assert main(["large-angles", "--controllers", "lqr", "--out", str(tmp_path / "c")]) == 2
