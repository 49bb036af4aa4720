"""The studio's web app through Starlette's test client: answers, bounds, errors, downloads."""

import dataclasses
import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

import prescribed
from prescribed import cli
from prescribed.scenario import load_scenario, parse_scenario, shipped_scenarios
from prescribed.studio.runs import MAX_POINTS, initial_states
from tests.requirements import have, require

BASE = {"scenario": "paper-ts6-accel"}


@pytest.fixture(scope="module")
def client():
    require(
        have("starlette", "uvicorn", "httpx2"),
        'the studio extra is not installed: pip install -e ".[studio,test]"',
    )
    from starlette.testclient import TestClient

    from prescribed.studio.app import create_app
    from prescribed.studio.server import served_files

    served, initial = served_files()
    app = create_app(served, initial)
    with TestClient(
        app, base_url="http://127.0.0.1:8050", headers={"x-studio-token": app.token}
    ) as test_client:
        yield test_client
    app.close()


def test_the_page_and_its_scripts_are_served_from_here(client):
    answer = client.get("/", params={"token": client.headers["x-studio-token"]})
    assert answer.status_code == 200 and answer.history[0].status_code == 303
    page = answer.text
    assert re.findall(r"(?:src|href)=\"(https?:)?//", page) == []
    loaded = re.findall(r"(?:src|href)=\"(/static/[^\"]+)\"", page)
    assert set(loaded) == {
        "/static/vendor/uPlot.iife.min.js",
        "/static/vendor/uPlot.min.css",
        "/static/path3d.js",
        "/static/studio.js",
        "/static/studio.css",
    }
    for path in loaded:
        assert client.get(path).status_code == 200
    assert client.get("/static/vendor/uPlot.iife.min.js").text.startswith(
        "/*! https://github.com/leeoniya/uPlot (v1.6.32) */"
    )
    kinds = client.get("/api/options").json()["kinds"]
    assert {"paper-ppt", "px4", "pt-observer", "cascade-pid"} <= set(kinds)


def test_every_file_the_page_loads_is_package_data():
    """Every file of static/ (uPlot's in vendor/ too) matches a package-data glob of pyproject."""
    package = Path(prescribed.__file__).parent
    static = package / "studio" / "static"
    globs = tomllib.loads((Path(__file__).parents[2] / "pyproject.toml").read_text())["tool"][
        "setuptools"
    ]["package-data"]["prescribed"]
    packaged = {p for g in globs for p in package.glob(g) if p.is_file()}
    files = {p for p in static.rglob("*") if p.is_file() and "__pycache__" not in p.parts}
    vendored = ("uPlot.iife.min.js", "uPlot.min.css", "LICENSE")
    assert {static / "vendor" / name for name in vendored} <= files
    assert files - packaged == set()


def test_simulate_gives_the_metrics_and_points_of_the_same_run_from_python(client):
    out = client.post(
        "/api/simulate",
        json={"base": BASE, "controllers": [{"kind": "paper-ppt", "params": {"ts": 6.5}}]},
    ).json()
    sc = load_scenario(shipped_scenarios()["paper-ts6-accel"])
    import dataclasses

    sc = dataclasses.replace(sc, controller=dataclasses.replace(sc.controller, ts=6.5))
    full = sc.simulate()
    run = out["runs"][0]
    assert run["metrics"] == json.loads(json.dumps(full.metrics_of(0)))
    k = run["record_every"]
    assert k == math.ceil(30_000 / MAX_POINTS) and out["ts"] == 6.5  # 30 s at 1 kHz
    assert np.array_equal(np.array(run["traces"]["z1"]), full.error[0, ::k].T)
    assert np.array_equal(np.array(run["traces"]["t"]), full.time[::k])
    verdicts = {v["claim"]: v["holds"] for v in run["verdicts"]}
    assert verdicts == {
        "converged by ts": True,
        "stays after ts": False,
        "peak torque within authority": None,
    }


def test_several_controllers_and_rotors(client):
    out = client.post(
        "/api/simulate",
        json={
            "base": BASE,
            "settings": {"actuator.model": "rotors", "control_rate": 500.0},
            "controllers": [{"kind": "pt-observer"}, {"kind": "px4"}, {"kind": "cascade-pid"}],
        },
    ).json()
    assert [r["kind"] for r in out["runs"]] == ["pt-observer", "px4", "cascade-pid"]
    assert out["authority"] == pytest.approx([2.4525, 2.4525, 0.75056376])
    for run in out["runs"]:
        assert len(run["traces"]["motor_speed"]) == 4 and run["metrics"]["status"] == "ok"
        assert run["verdicts"][2]["holds"] in (True, False)
    assert out["runs"][0]["values"]["observer_lag"] == 0.02  # the motors' lag, left out


@pytest.mark.parametrize(
    ("body", "status", "field"),
    [
        (
            {"base": BASE, "controllers": [{"kind": "paper-ppt", "params": {"c1": "x"}}]},
            422,
            "controller.c1",
        ),
        ({"base": BASE, "settings": {"sensors.delay": -1}}, 422, "sensors.delay"),
        ({"base": {"upload": "[plant\n", "name": "b.toml"}}, 422, "upload"),
        ({"base": {"scenario": "../../etc/passwd"}}, 422, "scenario"),
    ],
)
def test_invalid_input_is_answered_and_serving_goes_on(client, body, status, field):
    answer = client.post("/api/simulate", json=body)
    assert answer.status_code == status and answer.json()["error"]["field"] == field
    assert client.post("/api/simulate", json={"base": BASE}).status_code == 200


def test_requests_are_bounded(client):
    big = {"base": {"upload": "#" * (3 << 20), "name": "big.toml"}}
    assert client.post("/api/simulate", json=big).status_code == 413
    assert (
        client.post(
            "/api/simulate", content=b"{not json", headers={"content-type": "application/json"}
        ).status_code
        == 400
    )
    answer = client.post("/api/monte-carlo", json={"base": BASE, "runs": 501})
    assert (
        answer.status_code == 422
        and answer.json()["error"]["message"] == "runs: must be an integer in [1, 500], got 501"
    )


def test_monte_carlo_runs_on_the_batch_path(client):
    out = client.post("/api/monte-carlo", json={"base": BASE, "runs": 20}).json()
    sc = load_scenario(shipped_scenarios()["paper-ts6-accel"])
    metrics_only = dataclasses.replace(sc.method, record_every=0)  # the lanes, where they apply
    batch = sc.simulate(initial=initial_states(20), method=metrics_only)
    errors = batch.metrics_frame()["error_at_ts"].to_numpy()
    assert out["errors"] == errors.tolist()
    assert out["success"] == int(np.sum(errors <= sc.tol)) and out["runs"] == 20
    recorded = sc.simulate(initial=initial_states(20)).metrics_frame()["error_at_ts"]
    np.testing.assert_allclose(out["errors"], recorded, rtol=1e-9, atol=1e-12)  # the kernel


def test_downloads_round_trip_through_prescribed_run(client, tmp_path, monkeypatch):
    state = {
        "base": BASE,
        "settings": {"disturbance.enters": "torque", "sensors.delay": 1},
        "controllers": [{"kind": "pt-observer", "params": {"ts": 5.0, "k1": 1.5}}],
    }
    page = client.post("/api/simulate", json=state).json()["runs"][0]["metrics"]
    text = client.post("/api/scenario.toml", json=state).text
    csv = client.post("/api/trajectory.csv", json=state).content
    (tmp_path / "scenario.toml").write_text(text)
    monkeypatch.chdir(tmp_path)
    assert cli.main(["run", "scenario.toml", "--out", "out"]) == 0
    assert json.loads((tmp_path / "out" / "metrics.json").read_text()) == page
    assert (tmp_path / "out" / "trajectory.csv").read_bytes() == csv
    assert parse_scenario(tomllib.loads(text)).controller.k1 == 1.5


def test_the_zip_download_holds_every_controller_as_the_page_ran_it(client, tmp_path, monkeypatch):
    import zipfile

    state = {
        "base": BASE,
        "controllers": [
            {"kind": "paper-ppt", "params": {"ts": 5.5, "c2": 2.5}},
            {"kind": "pt-observer", "params": {"k1": 1.5}},
            {"kind": "px4", "params": {}},
        ],
    }
    shown = [run["metrics"] for run in client.post("/api/simulate", json=state).json()["runs"]]
    answer = client.post("/api/scenarios.zip", json=state)
    assert answer.headers["content-type"] == "application/zip"
    archive = zipfile.ZipFile(__import__("io").BytesIO(answer.content))
    names = archive.namelist()
    assert names == ["1-paper-ppt.toml", "2-pt-observer.toml", "3-px4.toml"]
    monkeypatch.chdir(tmp_path)
    for name, page in zip(names, shown, strict=True):
        (tmp_path / name).write_bytes(archive.read(name))
        assert cli.main(["run", name, "--out", name + ".out"]) == 0
        ran = json.loads((tmp_path / (name + ".out") / "metrics.json").read_text())
        if name.startswith("3-"):  # px4 has no ts: the page read its errors at the first one's
            assert "has no ts of its own" in archive.read(name).decode()
            at_ts = ("error_at_ts", "error_after_ts")
            page, ran = ({k: v for k, v in m.items() if k not in at_ts} for m in (page, ran))
        assert ran == page
    laws = [parse_scenario(tomllib.loads(archive.read(n).decode())).controller for n in names]
    assert (laws[0].ts, laws[0].c2, laws[1].k1, laws[1].ts) == (5.5, 2.5, 1.5, 5.5)


def test_studio_without_its_extra_exits_2_naming_the_install(monkeypatch, capsys):
    monkeypatch.setattr("prescribed.studio.missing_requirements", lambda: ["starlette"])
    assert cli.main(["studio"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [
        "prescribed: error: studio: needs the optional extra (starlette missing): "
        'pip install -e ".[studio]"'
    ]


def test_studio_refuses_a_bad_port_or_file(tmp_path, capsys):
    require(have("starlette", "uvicorn"), "the studio extra is not installed")
    assert cli.main(["studio", "--port", "70000"]) == 2
    (tmp_path / "bad.toml").write_text("duration = 500.0\n")
    assert cli.main(["studio", str(tmp_path / "bad.toml")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0] == "prescribed: error: --port: must be in [0, 65535], got 70000"
    assert err[1].startswith(f"prescribed: error: {tmp_path / 'bad.toml'}: ")
