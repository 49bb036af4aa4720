"""The quaternion plant from scenario and sweep files: keys, errors, sampled rotations."""

from pathlib import Path

import numpy as np
import pytest

from prescribed.cli import main
from prescribed.model.plant import PlantModel
from prescribed.model.quaternion import euler_to_quaternion
from prescribed.scenario import parse_scenario
from prescribed.scenario.document import read_document
from prescribed.study.sweep import load_sweep
from prescribed.study.sweep_exec import run_sweep

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"


def _document(**changes):
    doc = read_document(SCENARIOS / "paper-ts6-accel.toml")
    doc["duration"] = 7.0
    for table, values in changes.items():
        doc.setdefault(table, {}).update(values)
    return doc


def test_plant_model_and_a_quaternion_initial_state_are_read():
    q = euler_to_quaternion([0.3, 0.2, -0.4])
    doc = _document(plant={"model": "quaternion"})
    del doc["initial"]["attitude"]
    doc["initial"]["quaternion"] = list(2.0 * q)  # normalised on the way in
    sc = parse_scenario(doc)
    assert sc.plant.model is PlantModel.QUATERNION and sc.initial.shape == (7,)
    res = sc.simulate()
    euler = parse_scenario(_document()).simulate()
    assert np.abs(res.state - euler.state).max() < 1e-9


ATTITUDE = "attitude = [0.3, 0.2, -0.4]"


@pytest.mark.parametrize(
    ("replacement", "message"),
    [
        (
            ATTITUDE + "\nquaternion = [1.0, 0.0, 0.0, 0.0]",
            "initial.attitude: give exactly one of attitude (ZYX Euler angles, rad) or quaternion",
        ),
        ("quaternion = [1.0, 0.0, 0.0]", "initial.quaternion: must be a list of 4 numbers"),
        ("quaternion = [0.0, 0.0, 0.0, 0.0]", "initial.quaternion: must be nonzero"),
        ("", "initial.attitude: give exactly one of"),
    ],
)
def test_bad_initial_attitudes_exit_2_naming_the_field(tmp_path, capsys, replacement, message):
    text = (SCENARIOS / "paper-ts6-accel.toml").read_text()
    assert ATTITUDE in text
    path = tmp_path / "s.toml"
    path.write_text(text.replace(ATTITUDE, replacement))
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err


def test_a_bad_plant_model_names_the_field():
    from prescribed.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"plant\.model"):
        parse_scenario(_document(plant={"model": "matrix"}))


def test_a_sweep_samples_rotations_uniformly_and_grids_the_plant(tmp_path):
    (tmp_path / "base.toml").write_text(
        (SCENARIOS / "paper-ts6-accel.toml")
        .read_text()
        .replace("duration = 30.0", "duration = 7.0")
    )
    (tmp_path / "s.toml").write_text("""
runs = 8
seed = 3
scenario = "base.toml"
[vary]
"initial.quaternion" = { uniform_rotation = true }
[grid]
"plant.model" = ["euler", "quaternion"]
""")
    sweep = load_sweep(tmp_path / "s.toml")
    doc, values = sweep.document(0)
    assert "attitude" not in doc["initial"] and len(values["initial.quaternion"]) == 4
    table = run_sweep(sweep, tmp_path / "o", progress=False)
    assert len(table) == 16 and set(table["plant.model"]) == {"euler", "quaternion"}
    q = table[[f"initial.quaternion[{i}]" for i in range(4)]].to_numpy()
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0) and np.all(q[:, 0] >= 0)
    quat = table[table["plant.model"] == "quaternion"]
    assert "gimbal_lock" not in set(quat["status"])


def test_reference_attitudes_can_be_quaternions():
    q = euler_to_quaternion([0.2, -0.1, 3.0])
    sc = parse_scenario(_document() | {"reference": {"kind": "constant", "quaternion": list(q)}})
    assert np.allclose(sc.reference(1.0)[0], [0.2, -0.1, 3.0], atol=1e-12)
    # waypoints through yaw ±π: unwrapped, so the spline turns the short way
    path = euler_to_quaternion([[0.0, 0.0, 3.0], [0.0, 0.0, -3.0]])  # 0.28 rad apart through π
    table = {"kind": "waypoints", "times": [0.0, 2.0], "quaternions": path.tolist()}
    sc = parse_scenario(_document() | {"reference": table})
    assert np.allclose(sc.reference(2.0)[0], [0.0, 0.0, 2 * np.pi - 3.0], atol=1e-12)
    from prescribed.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"reference\.quaternion: must be 4 numbers"):
        parse_scenario(
            _document() | {"reference": {"kind": "constant", "quaternion": [0.0, 0.0, 0.0, 0.0]}}
        )
    with pytest.raises(ScenarioError, match="give quaternion or value, not both"):
        parse_scenario(
            _document()
            | {"reference": {"kind": "constant", "value": [0, 0, 0], "quaternion": list(q)}}
        )
