"""Flight scenarios in the studio's API: the flown path, its reference and error, the metrics,
the position controller's fields, bad input, the downloads, and the files a flight may name."""

import copy
import json
import math
import tomllib

import numpy as np
import pytest

from prescribed import cli
from prescribed.scenario import parse_scenario, read_document, shipped_scenarios
from prescribed.studio.documents import MAX_UPLOAD_BYTES, toml_text
from prescribed.studio.runs import MAX_POINTS
from tests.integration.test_studio_app import client  # noqa: F401  (the module's own test client)
from tests.requirements import have, require

CIRCLE, PX4 = {"scenario": "flight-circle-crazyflie"}, {"scenario": "flight-circle-px4"}


def flown(name: str, position: dict | None = None, controller: dict | None = None):
    """The shipped flight ``name`` with ``position`` / ``controller`` keys laid over, flown in
    Python at every instant."""
    doc = copy.deepcopy(read_document(shipped_scenarios()[name]))
    doc["position"].update(position or {})
    doc["controller"].update(controller or {})
    return parse_scenario(doc).simulate()


def test_a_flight_answers_with_the_path_reference_error_and_metrics_python_flies(client):  # noqa: F811
    out = client.post("/api/simulate", json={"base": CIRCLE}).json()
    full = flown("flight-circle-crazyflie")
    assert out["flight"] is True and out["ts"] is None
    run = out["runs"][0]
    k = run["record_every"]
    assert k == math.ceil(10_000 / MAX_POINTS)  # 10 s at 1 kHz
    assert run["metrics"] == json.loads(json.dumps(full.metrics))
    traces = run["traces"]
    rows = full.record[::k]
    assert np.array_equal(np.array(traces["t"]), rows[:, 0])
    assert np.array_equal(np.array(traces["position"]), full.position[::k].T)
    reference = np.array([full.column(c)[::k] for c in ("x_ref", "y_ref", "z_ref")])
    assert np.array_equal(np.array(traces["position_ref"]), reference)
    error = np.linalg.norm(full.position[::k] - reference.T, axis=1)
    np.testing.assert_allclose(traces["position_error"], error, rtol=1e-14, atol=0)
    # the reference is the circle: radius 1 m about the origin at z = 0
    np.testing.assert_allclose(np.hypot(reference[0], reference[1]), 1.0, rtol=1e-12)
    assert np.all(reference[2] == 0.0)
    # the last instant is recorded: its error is the loop's final error, and no recorded
    # error exceeds the loop's maximum over every instant
    assert traces["position_error"][-1] == pytest.approx(
        run["metrics"]["final_position_error"], rel=1e-14
    )
    assert max(traces["position_error"]) <= run["metrics"]["position_max_error"]
    assert len(traces["motor_speed"]) == 4 and len(traces["rate"]) == 3
    assert run["position_values"]["kp"] == [6.5, 6.5, 15.0]


def test_the_form_offers_the_flight_settings_and_the_position_controllers_fields(client):  # noqa: F811
    form = client.post("/api/form", json={"base": PX4}).json()
    assert form["flight"] is True
    assert [s["name"] for s in form["settings"]] == [
        "duration",
        "control_rate",
        "position.rate",
        "sensors.attitude_noise",
        "sensors.rate_noise",
        "sensors.delay",
    ]
    rate = {s["name"]: s["value"] for s in form["settings"]}["position.rate"]
    assert rate == 100.0  # the file's [position] rate
    position = form["position"]
    assert position["kind"] == "px4-position" and position["kinds"][:2] == ["se3", "px4-position"]
    fields = {f["name"]: f for f in position["fields"]}
    assert fields["MPC_XY_P"]["type"] == "number" and fields["MPC_XY_P"]["value"] == 0.95
    assert fields["derivatives"]["type"] == "enum"
    se3 = client.post("/api/form", json={"base": PX4, "position": {"kind": "se3"}}).json()
    assert se3["position"]["kind"] == "se3"
    assert {f["name"] for f in se3["position"]["fields"]} >= {"kp", "kd", "mass"}


@pytest.mark.parametrize(
    ("base", "position", "changed"),
    [
        (CIRCLE, {"kp": [9.0, 9.0, 15.0]}, "kp"),
        (PX4, {"MPC_XY_P": 1.6}, "MPC_XY_P"),
    ],
)
def test_a_position_gain_changes_the_flight_as_python_flies_it(client, base, position, changed):  # noqa: F811
    before = client.post("/api/simulate", json={"base": base}).json()["runs"][0]
    after = client.post(
        "/api/simulate", json={"base": base, "position": {"params": position}}
    ).json()["runs"][0]
    assert after["position_values"][changed] == position[changed]
    assert after["metrics"]["position_rmse"] != before["metrics"]["position_rmse"]
    assert after["traces"]["position"] != before["traces"]["position"]
    full = flown(base["scenario"], position)
    assert after["metrics"] == json.loads(json.dumps(full.metrics))


def test_a_stiffer_horizontal_loop_tracks_the_px4_circle_closer(client):  # noqa: F811
    """PX4's position P gain: the steady lag round the circle shrinks as MPC_XY_P grows."""
    rmse = [
        client.post(
            "/api/simulate", json={"base": PX4, "position": {"params": {"MPC_XY_P": gain}}}
        ).json()["runs"][0]["metrics"]["position_rmse"]
        for gain in (0.95, 1.9)
    ]
    assert rmse[1] < rmse[0]


@pytest.mark.parametrize(
    ("body", "field", "words"),
    [
        ({"position": {"params": {"kp": "x"}}}, "position.kp", ""),
        ({"position": {"kind": "nonesuch"}}, "position.kind", "unknown kind"),
        ({"position": {"kind": "os:system"}}, "position.kind", "not a position class"),
        ({"position": "x"}, "position", "kind and params"),
        ({"settings": {"position.rate": 300.0}}, "position.rate", "divide"),
        ({"settings": {"duration": 500.0}}, "duration", "at most 120"),
        ({"settings": {"duration": 120.0, "control_rate": 2000.0}}, "control_rate", "240000"),
        ({"settings": {"plant.model": "euler"}}, "plant.model", "unknown setting"),
        ({"settings": {"actuator.model": "rotors"}}, "actuator.model", "unknown setting"),
        (
            {"controllers": [{"kind": "se3-attitude", "params": {"kp_att": -1.0}}]},
            "controller.kp_att",
            "",
        ),
    ],
)
def test_bad_flight_input_is_a_422_naming_the_field(client, body, field, words):  # noqa: F811
    answer = client.post("/api/simulate", json={"base": CIRCLE, **body})
    assert answer.status_code == 422, answer.text
    error = answer.json()["error"]
    assert error["field"] == field and words in error["message"]
    assert error["message"].startswith(f"{field}: ")


def test_the_monte_carlo_and_a_position_table_are_refused_where_they_do_not_apply(client):  # noqa: F811
    answer = client.post("/api/monte-carlo", json={"base": CIRCLE, "runs": 5})
    assert answer.status_code == 422 and answer.json()["error"]["field"] == "plant.model"
    answer = client.post(
        "/api/simulate", json={"base": {"scenario": "paper-ts6-accel"}, "position": {"params": {}}}
    )
    assert answer.status_code == 422 and answer.json()["error"]["field"] == "position"


def _flight_upload(trajectory: dict) -> dict:
    doc = copy.deepcopy(read_document(shipped_scenarios()["flight-circle-crazyflie"]))
    doc["trajectory"] = trajectory
    doc["duration"] = 1.0
    return {"base": {"upload": toml_text(doc), "name": "up.toml"}}


@pytest.mark.parametrize(
    ("trajectory", "field"),
    [
        ({"kind": "csv", "path": "/etc/passwd"}, "trajectory.path"),
        ({"kind": "csv", "path": "../points.csv"}, "trajectory.path"),
        (
            {"kind": "csv", "path": "points.csv", "max_bytes": MAX_UPLOAD_BYTES + 1},
            "trajectory.max_bytes",
        ),
        ({"kind": "evil:X"}, "trajectory.kind"),
    ],
)
def test_a_flight_names_only_small_files_and_found_classes(client, trajectory, field):  # noqa: F811
    """The test client serves no folder: no file at all may be named, and no class imported."""
    for path in ("/api/form", "/api/simulate", "/api/scenario.toml", "/api/trajectory.csv"):
        answer = client.post(path, json=_flight_upload(trajectory))
        assert answer.status_code == 422 and answer.json()["error"]["field"] == field, answer.text


def test_a_csv_trajectory_in_the_served_folder_flies_and_a_large_one_is_refused(tmp_path):
    require(
        have("starlette", "uvicorn", "httpx2"),
        'the studio extra is not installed: pip install -e ".[studio,test]"',
    )
    from starlette.testclient import TestClient

    from prescribed.studio.app import create_app
    from prescribed.studio.server import served_files

    rows = "".join(f"{t / 10:g},0,0,{0.02 * t:g}\n" for t in range(11))  # a 0.2 m/s climb
    (tmp_path / "climb.csv").write_text("t,x,y,z\n" + rows)
    (tmp_path / "large.csv").write_text("t,x,y,z\n" + "#" * MAX_UPLOAD_BYTES + "\n")
    served, initial = served_files()
    app = create_app(served, initial, folder=tmp_path)
    with TestClient(
        app, base_url="http://127.0.0.1:8050", headers={"x-studio-token": app.token}
    ) as test_client:
        good = _flight_upload({"kind": "csv", "path": "climb.csv"})
        answer = test_client.post("/api/simulate", json=good)
        assert answer.status_code == 200, answer.text
        traces = answer.json()["runs"][0]["traces"]
        # the spline through samples of z = 0.2 t is that line (and held at rest after 1 s)
        t = np.array(traces["t"])
        np.testing.assert_allclose(traces["position_ref"][2], 0.2 * np.minimum(t, 1.0), atol=1e-9)
        answer = test_client.post(
            "/api/simulate", json=_flight_upload({"kind": "csv", "path": "large.csv"})
        )
        error = answer.json()["error"]
        assert answer.status_code == 422 and error["field"] == "trajectory.path"
        assert f"larger than the {MAX_UPLOAD_BYTES} byte limit" in error["message"]
    app.close()


def test_the_downloaded_flight_gives_the_pages_metrics_with_prescribed_run(
    client,  # noqa: F811
    tmp_path,
    monkeypatch,
):
    state = {
        "base": PX4,
        "settings": {"position.rate": 200.0, "sensors.delay": 1},
        "position": {"params": {"MPC_XY_P": 1.4, "derivatives": "zero"}},
        "controllers": [{"kind": "se3-attitude", "params": {"kp_att": 280.0}}],
    }
    answer = client.post("/api/simulate", json=state)
    assert answer.status_code == 200, answer.text
    page = answer.json()["runs"][0]["metrics"]
    text = client.post("/api/scenario.toml", json=state).text
    csv = client.post("/api/trajectory.csv", json=state).content
    (tmp_path / "scenario.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "scenario.toml", "--out", "out"]) == 0
    assert json.loads((tmp_path / "out" / "metrics.json").read_text()) == page
    assert (tmp_path / "out" / "trajectory.csv").read_bytes() == csv
    written = tomllib.loads(text)
    assert written["position"]["MPC_XY_P"] == 1.4 and written["position"]["rate"] == 200.0
    assert written["position"]["MPC_XY_VEL_P_ACC"] == 1.8  # every parameter, defaults too
    assert written["controller"]["kp_att"] == 280.0
