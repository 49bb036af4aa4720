"""Flight scenarios end to end: prescribed run writes the trajectory, bad input is one line."""

import csv
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from prescribed.cli import main
from prescribed.model.vehicle import Vehicle
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.scenario.schema import ScenarioError, parse_scenario

SHIPPED = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"


def _document(**changes):
    doc = {
        "duration": 2.0,
        "plant": {"model": "rigid-body"},
        "vehicle": {"preset": "crazyflie"},
        "initial": {"position": [1.0, 0.0, 0.0]},
        "trajectory": {
            "kind": "circle",
            "center": [0.0, 0.0, 0.0],
            "radius": 1.0,
            "frequency": 0.2,
        },
        "position": {"kind": "se3"},
        "controller": {"kind": "se3-attitude"},
        "simulation": {"dt": 0.001},
    }
    for key, value in changes.items():
        section, _, name = key.partition("__")
        if name:
            doc[section] = {**doc[section], name: value}
        else:
            doc[section] = value
    return doc


def test_run_writes_the_flown_path_and_its_metrics(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", str(SHIPPED / "flight-circle-crazyflie.toml"), "--out", str(out)]) == 0
    assert "status ok" in capsys.readouterr().out
    with open(out / "trajectory.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert {"t", "x", "y", "z", "x_ref", "y_ref", "z_ref", "eta_4"} <= set(rows[0])
    assert len(rows) == 10001 and float(rows[-1]["t"]) == pytest.approx(10.0)
    last = rows[-1]
    error = np.hypot(
        float(last["x"]) - float(last["x_ref"]), float(last["y"]) - float(last["y_ref"])
    )
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert metrics["final_position_error"] == pytest.approx(
        np.hypot(error, float(last["z"]) - float(last["z_ref"])), rel=1e-6
    )
    # the circle is flown: the final error is a fraction of the start-up transient's
    assert metrics["final_position_error"] < 0.3 * metrics["position_max_error"]
    assert metrics["thrust_peak"] > Vehicle.preset("crazyflie").weight


@pytest.mark.parametrize("preset", ["crazyflie", "hummingbird", "paper"])
def test_hovering_on_target_stays_there(preset):
    doc = _document(
        vehicle={"preset": preset},
        initial={"position": [0.0, 0.0, 1.0]},
        trajectory={"kind": "hover", "position": [0.0, 0.0, 1.0]},
    )
    result = parse_scenario(doc).simulate()
    assert result.status == "ok"
    assert result.metrics["position_max_error"] < 1e-9
    v = Vehicle.preset(preset)
    assert result.metrics["energy"] == pytest.approx(
        2.0 * np.sum(v.moment_coefficient * v.hover_speeds() ** 3), rel=1e-9
    )


def test_a_slower_position_loop_still_flies_the_circle():
    fast = parse_scenario(_document()).simulate()
    slow = parse_scenario(_document(position__rate=100.0)).simulate()
    assert slow.status == "ok"
    assert (
        abs(slow.metrics["position_rmse"] - fast.metrics["position_rmse"])
        < 0.2 * (fast.metrics["position_rmse"])
    )
    thrust = slow.column("thrust")
    assert np.all(thrust[1:10] == thrust[0]) and thrust[10] != thrust[0]  # held for 10 periods


@pytest.mark.parametrize("law", ["paper-ppt", "backstepping", "px4", "se3-attitude"])
def test_other_attitude_laws_fly_inside_the_position_loop(law):
    table = {"kind": law}
    if law == "paper-ppt":
        table["ts"] = 0.5
    doc = _document(
        vehicle={"preset": "paper"},
        controller=table,
        duration=4.0,
        initial={"position": [0.0, 0.0, 0.0]},
        trajectory={"kind": "hover", "position": [0.5, 0.0, 0.2]},
    )
    result = parse_scenario(doc).simulate()
    assert result.status == "ok", result.metrics
    start = np.hypot(0.5, 0.2)  # the hover point's distance from the start
    assert result.metrics["position_max_error"] == pytest.approx(start, rel=1e-9)
    assert result.metrics["final_position_error"] < 0.5 * start


def test_ground_and_flyaway_end_the_flight():
    fall = _document(
        initial={"position": [0.0, 0.0, 1.0]},
        plant={"model": "rigid-body", "ground": 0.0},
        trajectory={"kind": "hover", "position": [0, 0, -5.0]},
    )
    result = parse_scenario(fall).simulate()
    assert result.status == "crashed" and result.record[-1, 3] < 0.0
    away = _document(plant={"model": "rigid-body", "flyaway": 0.01})
    result = parse_scenario(away).simulate()
    assert result.status == "flyaway" and result.metrics["final_position_error"] > 0.01


def test_a_vehicle_holding_station_in_wind_leans_into_its_drag():
    """Steady hover in a 3 m/s wind with drag: the SE(3) loop has no integrator, so the
    vehicle sits downwind where m k_p e_x balances the drag, D_x = c_Dx ‖v_B‖ 3 m/s."""
    hover = {"kind": "hover", "position": [0.0, 0.0, 1.0]}
    doc = _document(
        vehicle={"preset": "hummingbird"},
        duration=8.0,
        trajectory=hover,
        initial={"position": [0.0, 0.0, 1.0]},
        wind={"kind": "constant", "mean": [3.0, 0.0, 0.0]},
        plant={"model": "rigid-body", "drag": True},
    )
    result = parse_scenario(doc).simulate()
    v = Vehicle.preset("hummingbird")
    assert result.status == "ok"
    last = dict(zip(result.columns, result.record[-1], strict=True))
    drag = v.drag[0] * 3.0**2  # the body is level to first order: v_B ≈ (−3, 0, 0)
    assert last["x"] == pytest.approx(drag / (v.mass * 6.5), rel=0.01)
    assert last["theta"] < 0  # body z leans upwind, towards −x
    # the wind acts only through the drag: without it a wind is refused, not silently inert
    with pytest.raises(ScenarioError) as info:
        parse_scenario(dict(doc, plant={"model": "rigid-body"}))
    assert info.value.field == "wind" and "[plant] drag = true" in str(info.value)


def test_the_shipped_flight_loads_with_rotorpys_gains():
    scenario = load_scenario(packaged_scenario("flight-circle-crazyflie"))
    np.testing.assert_array_equal(scenario.position.kp, [6.5, 6.5, 15])
    np.testing.assert_array_equal(scenario.position.kd, [4, 4, 9])
    assert scenario.position.mass == 0.03
    assert (scenario.controller.kp_att, scenario.controller.kd_att) == (310.0, 57.0)
    np.testing.assert_array_equal(scenario.controller.inertia, scenario.vehicle.inertia)


@pytest.mark.parametrize(
    ("changes", "field", "words"),
    [
        ({"vehicle__speed_max": 100.0}, "vehicle.speed_max", "cannot hover"),
        (
            {"vehicle__rotor_positions": [[0.1, 0, 0], [-0.1, 0, 0], [0.2, 0, 0], [-0.2, 0, 0]]},
            "vehicle.rotor_positions",
            "no torque about body x",
        ),
        ({"vehicle__rotor_directions": [1, 1, 1, 1]}, "vehicle.rotor_directions", "body z"),
        ({"vehicle__preset": "x500"}, "vehicle.preset", "crazyflie"),
        ({"vehicle__wings": 2}, "vehicle.wings", "unknown key"),
        ({"position__rate": 2000.0}, "position.rate", "at most the attitude rate"),
        ({"position__rate": 300.0}, "position.rate", "whole number"),
        ({"position__kind": "pid"}, "position.kind", "se3"),
        ({"position__kp": [1.0, 2.0]}, "position.kp", "shape"),
        ({"trajectory__kind": "spiral"}, "trajectory.kind", "circle"),
        ({"trajectory__radius": -1.0}, "trajectory.radius", "≥ 0"),
        ({"initial__rotor_speeds": [1.0, 2.0, 3.0, 4.0, 5.0]}, "initial.rotor_speeds", "4 entries"),
        ({"initial": {"velocity": [0.0, 0.0, 0.0]}}, "initial.position", "missing"),
        ({"controller__kind": "nonesuch"}, "controller.kind", "unknown kind"),
        ({"controller__rate_feedforward": "half"}, "controller.rate_feedforward", "yaw-only"),
        ({"simulation__control_dt": 0.0015}, "simulation.control_dt", "whole multiple"),
        ({"duration": 1.0005}, "duration", "whole number"),
        ({"position": {"kind": "px4-position", "MPC_XY_P": -0.5}}, "position.MPC_XY_P", "≥ 0"),
        (
            {"position": {"kind": "px4-position", "MPC_TILTMAX_AIR": 45.0}},
            "position.MPC_TILTMAX_AIR",
            "(0, π/2] rad",
        ),
        (
            {"position": {"kind": "px4-position", "MPC_TILTMAX_AIR": 0.0}},
            "position.MPC_TILTMAX_AIR",
            "> 0",
        ),
        (
            {"position": {"kind": "px4-position", "MPC_THR_MIN": 0.5, "MPC_THR_MAX": 0.5}},
            "position.MPC_THR_MIN",
            "below MPC_THR_MAX",
        ),
        (
            {"position": {"kind": "px4-position", "MPC_THR_MAX": 0.4}},
            "position.MPC_THR_HOVER",
            "between",
        ),  # the crazyflie needs 51 % of its thrust to hover
        (
            {"vehicle__preset": "hummingbird", "position": {"kind": "px4-position"}},
            "position.MPC_THR_HOVER",
            "between MPC_THR_MIN (0.12)",
        ),  # it hovers on 9.8 %
        (
            {"position": {"kind": "px4-position", "derivatives": "flatness"}},
            "position.derivatives",
            "'filter', 'zero'",
        ),
        (
            {"position": {"kind": "px4-position", "MPC_ACC_DECOUPLE": 1}},
            "position.MPC_ACC_DECOUPLE",
            "true or false",
        ),
        (
            {"position": {"kind": "px4-position", "kp": [1.0, 1.0, 1.0]}},
            "position.kp",
            "unknown key",
        ),
        ({"wind": {"kind": "dryden", "sigma": [1.0, -0.5, 0.2]}}, "wind.sigma", "≥ 0"),
        (
            {
                "trajectory": {
                    "kind": "minimum-snap",
                    "waypoints": [[0, 0, 0], [1, 0, 0], [1, 0, 0]],
                }
            },
            "trajectory.waypoints",
            "must not repeat",
        ),
    ],
)
def test_bad_flight_input_names_the_field(changes, field, words):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_document(**changes))
    assert info.value.field == field, str(info.value)
    assert words in info.value.message, str(info.value)


def test_bad_flight_input_is_one_line_and_exit_2(tmp_path, capsys):
    path = tmp_path / "heavy.toml"
    text = (SHIPPED / "flight-circle-crazyflie.toml").read_text()
    path.write_text(text.replace('preset = "crazyflie"', 'preset = "crazyflie"\nmass = 5.0'))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("prescribed: error: ")
    assert "vehicle.speed_max" in err[0] and "cannot hover" in err[0]
    assert not (tmp_path / "out").exists()


def test_commands_for_attitude_scenarios_refuse_a_flight_in_one_line(tmp_path, capsys):
    path = SHIPPED / "flight-circle-crazyflie.toml"
    assert main(["compare", str(path), "--controllers", "px4", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "plant.model" in err[0] and "prescribed run" in err[0]
    assert main(["validate", str(path)]) == 0
    assert "valid (flight" in capsys.readouterr().out


def _toml(doc: dict) -> str:
    """A flight document as TOML (numbers, strings, booleans and lists, one level of tables)."""
    top = [f"{k} = {json.dumps(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    tables = [
        f"[{k}]\n" + "\n".join(f"{name} = {json.dumps(value)}" for name, value in v.items())
        for k, v in doc.items()
        if isinstance(v, dict)
    ]
    return "\n".join(top) + "\n\n" + "\n\n".join(tables) + "\n"


@pytest.mark.parametrize(
    ("changes", "field", "words"),
    [
        ({"vehicle__speed_max": 1000.0}, "vehicle.speed_max", "cannot hover"),
        (
            {"vehicle__rotor_positions": [[0.1, 0, 0], [-0.1, 0, 0], [0.2, 0, 0], [-0.2, 0, 0]]},
            "vehicle.rotor_positions",
            "no torque about body x",
        ),
        (
            {
                "trajectory": {
                    "kind": "minimum-snap",
                    "waypoints": [[0, 0, 0], [0, 0, 0], [1, 0, 0]],
                }
            },
            "trajectory.waypoints",
            "must not repeat",
        ),
        (
            {"trajectory": {"kind": "csv", "path": "times.csv"}},
            "trajectory.path",
            "strictly increasing",
        ),
        ({"position__rate": 2000.0}, "position.rate", "at most the attitude rate"),
        ({"wind": {"kind": "dryden", "sigma": [-1.0, 0.0, 0.0]}}, "wind.sigma", "≥ 0"),
        (
            {"wind": {"kind": "constant", "mean": [3.0, 0.0, 0.0]}},
            "wind",
            "only through its parasitic drag, which is off",
        ),
        (
            {
                "wind": {"kind": "constant", "mean": [3.0, 0.0, 0.0]},
                "plant": {"model": "rigid-body", "drag": True},
            },
            "wind",
            "crazyflie preset's is (0.0",
        ),
        (
            {"position": {"kind": "px4-position", "MPC_THR_MIN": 0.9, "MPC_THR_MAX": 0.8}},
            "position.MPC_THR_MIN",
            "below MPC_THR_MAX",
        ),
    ],
)
def test_a_flight_that_cannot_fly_exits_2_in_one_line(tmp_path, capsys, changes, field, words):
    (tmp_path / "times.csv").write_text("t,x,y,z\n0,0,0,0\n1,1,0,0\n1,2,0,0\n")
    path = tmp_path / "flight.toml"
    path.write_text(_toml(_document(**changes)))
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("prescribed: error: "), err
    assert field in err[0] and words in err[0], err[0]
    assert not (tmp_path / "out").exists()


def test_the_px4_position_loop_flies_the_shipped_circle(tmp_path, capsys):
    """PX4's default gains are soft and its D term acts on the measured acceleration (a fifth
    of the feed-forward r̈ = 1.58 m/s² taken off): the circle is flown with a steady lag, not
    drifting, well inside the radius."""
    out = tmp_path / "out"
    assert main(["run", str(SHIPPED / "flight-circle-px4.toml"), "--out", str(out)]) == 0
    assert "status ok" in capsys.readouterr().out
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok"
    assert metrics["position_rmse"] < 0.2  # a fifth of the radius
    assert metrics["saturation_time"] == 0.0
    scenario = load_scenario(packaged_scenario("flight-circle-px4"))
    assert scenario.position.MPC_THR_HOVER == pytest.approx(
        scenario.vehicle.weight / scenario.vehicle.max_thrust
    )
    assert scenario.position.max_thrust == scenario.vehicle.max_thrust
    assert scenario.position_every == 10  # 100 Hz under a 1 kHz attitude loop
    result = scenario.simulate()
    error = np.linalg.norm(result.position - result.record[:, 17:20], axis=1)
    half = len(error) // 2
    assert error[half:].max() < 1.2 * error[:half].max()  # steady, not growing
    # without the D term on the measured acceleration the whole feed-forward acts
    sharper = dataclasses.replace(
        scenario, position=dataclasses.replace(scenario.position, MPC_XY_VEL_D_ACC=0.0)
    )
    assert sharper.simulate().metrics["position_rmse"] < metrics["position_rmse"]


def test_the_px4_position_loop_holds_a_hover_with_any_attitude_law():
    for law in ("px4", "se3-attitude", "backstepping"):
        doc = _document(
            vehicle={"preset": "paper"},
            controller={"kind": law},
            duration=6.0,
            initial={"position": [0.0, 0.0, 0.0]},
            position={"kind": "px4-position", "rate": 100.0},
            trajectory={"kind": "hover", "position": [0.5, 0.0, 0.2]},
        )
        result = parse_scenario(doc).simulate()
        assert result.status == "ok", (law, result.metrics)
        assert result.metrics["final_position_error"] < 0.1 * np.hypot(0.5, 0.2), law
