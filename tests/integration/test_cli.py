"""The command line: files written, exit codes, and errors that name the field."""

import json
import math
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from prescribed.cli import main
from prescribed.sim.result import TRAJECTORY_COLUMNS

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"


def _write(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


CONTROLLER_BLOCK = """kind = "paper-ppt"
ts = 6.0
eta1 = 1.76
eta2 = 2.32
c1 = 5.0
c2 = 5.0
after_ts = "as-printed"
"""


def _paper_text(**replace):
    text = (SCENARIOS / "paper-ts6-accel.toml").read_text(encoding="utf-8")
    if "controller" in replace:  # a whole new [controller] table
        replace[CONTROLLER_BLOCK] = replace.pop("controller")
    for old, new in replace.items():
        assert old in text, old
        text = text.replace(old, new)
    return text


def test_run_writes_trajectory_and_metrics(tmp_path):
    out = tmp_path / "out"
    assert main(["run", str(SCENARIOS / "paper-ts6-accel.toml"), "--out", str(out)]) == 0
    table = pd.read_csv(out / "trajectory.csv")
    assert tuple(table.columns) == TRAJECTORY_COLUMNS
    assert len(table) == 30001
    assert np.array_equal(table["t"].to_numpy(), np.arange(30001) * 0.001)
    metrics = json.loads((out / "metrics.json").read_text())
    for key in (
        "status",
        "settling_time",
        "error_at_ts",
        "steady_error",
        "peak_torque",
        "torque_energy",
        "iae",
    ):
        assert key in metrics
    assert metrics["status"] == "ok"
    assert metrics["peak_torque"] == pytest.approx(
        np.abs(table[["tau_1", "tau_2", "tau_3"]].to_numpy()).max(), rel=0, abs=0
    )


def test_csv_numbers_round_trip_at_full_precision(tmp_path):
    from prescribed.sim.result import SimResult

    out = tmp_path / "out"
    main(["run", str(SCENARIOS / "paper-ts6-accel.toml"), "--out", str(out)])
    table = pd.read_csv(out / "trajectory.csv")
    res = SimResult.load(out)
    assert np.array_equal(table[["phi", "theta", "psi", "p", "q", "r"]].to_numpy(), res.state[0])
    assert np.array_equal(table[["tau_1", "tau_2", "tau_3"]].to_numpy(), res.torque[0])


def test_strict_exits_1_on_a_failed_run(tmp_path, capsys):
    path = SCENARIOS / "paper-ts6.toml"  # d as a torque: the run ends in gimbal lock
    assert main(["run", str(path), "--out", str(tmp_path / "a")]) == 0
    assert main(["run", str(path), "--out", str(tmp_path / "b"), "--strict"]) == 1
    assert json.loads((tmp_path / "b" / "metrics.json").read_text())["status"] == "gimbal_lock"


def test_every_shipped_scenario_validates():
    for path in sorted(SCENARIOS.glob("*.toml")):
        assert main(["validate", str(path)]) == 0


BAD = [
    ({"ts = 6.0": "ts = -1.0"}, "controller.ts"),
    ({"ts = 6.0": "ts = 40.0"}, "controller.ts"),
    ({"ts = 6.0": "ts = nan"}, "controller.ts"),
    ({"dt = 0.001": "dt = 0.0007"}, "simulation.dt"),
    ({"dt = 0.001": "dt = 0.0"}, "simulation.dt"),
    ({"inertia = [0.039, 0.039, 0.071]": "inertia = [0.039, -0.039, 0.071]"}, "plant.inertia"),
    (
        {"inertia = [0.039, 0.039, 0.071]": "inertia = [[1, 2, 0], [0, 1, 0], [0, 0, 1]]"},
        "plant.inertia",
    ),
    ({"eta1 = 1.76": 'eta1 = "big"'}, "controller.eta1"),
    ({"eta1 = 1.76": "eta1 = 1.76\nkp = 3"}, "controller.kp"),
    ({'kind = "paper-ppt"': 'kind = "pid"'}, "controller.kind"),
    ({'enters = "acceleration"': 'enters = "force"'}, "disturbance.enters"),
    ({"attitude = [0.3, 0.2, -0.4]": "attitude = [0.3, 0.2]"}, "initial.attitude"),
    ({"duration = 30.0": "duration = inf"}, "duration"),
    ({"duration = 30.0\n": ""}, "duration"),
    ({'method = "rk4"': 'method = "rk4"\nrtol = 1e-6'}, "simulation.rtol"),
    ({"[plant]": "[plnt]"}, "plnt"),
    ({"controller": 'kind = "smc"\nboundary = "sign"\n'}, "controller.boundary"),
    ({"controller": 'kind = "cascade-pid"\nrate_p = [1, 2]\n'}, "controller.rate_p"),
    ({"controller": 'kind = "cascade-pid"\nkp = 1.0\n'}, "controller.kp"),
    ({"controller": 'kind = "fixed-time"\np = 1.5\n'}, "controller.p"),
    ({"controller": 'kind = "pt-scaling"\nts = 31.0\n'}, "controller.ts"),
    ({"controller": 'kind = "predefined-time"\nt1 = 0.0\n'}, "controller.t1"),
    ({"controller": 'kind = "finite-time"\na2 = 1.2\n'}, "controller.a2"),
    (
        {"[simulation]": '[actuator]\nmodel = "ideal"\ntime_constant = 0.02\n[simulation]'},
        "actuator.time_constant",
    ),
    (
        {"[simulation]": '[actuator]\nmodel = "rotors"\nspeed_min = 900.0\n[simulation]'},
        "actuator.speed_min",
    ),
    ({"[simulation]": "[sensors]\ndelay = -1\n[simulation]"}, "sensors.delay"),
    ({"[simulation]": "[sensors]\ndelay = 1.5\n[simulation]"}, "sensors.delay"),
    ({"dt = 0.001": "dt = 0.001\ncontrol_dt = 0.0015"}, "simulation.control_dt"),
    ({"dt = 0.001": "dt = 0.001\ncontrol_dt = 0.007"}, "simulation.control_dt"),
    ({"inertia = [0.039, 0.039, 0.071]": 'inertia = ["a", 0.039, 0.071]'}, "plant.inertia"),
    ({"inertia = [0.039, 0.039, 0.071]": "inertia = [0.039, 0.039, 0.071, 1.0]"}, "plant.inertia"),
]


@pytest.mark.parametrize(("edits", "field"), BAD, ids=[f for _, f in BAD])
def test_bad_scenarios_exit_2_naming_the_field(tmp_path, capsys, edits, field):
    path = _write(tmp_path, _paper_text(**edits))
    assert main(["validate", str(path)]) == 2
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    named = [f"{field}:" in line or f"{field}[" in line for line in err]
    assert len(err) == 2 and all(named), err
    assert not (tmp_path / "o").exists()


def test_unreadable_files_exit_2(tmp_path, capsys):
    cases = {
        "missing.toml": None,
        "syntax.toml": b"duration = = 3\n",
        "binary.toml": b"duration = 3\n\xff\xfe\n",
    }
    for name, data in cases.items():
        path = tmp_path / name
        if data is not None:
            path.write_bytes(data)
        assert main(["validate", str(path)]) == 2
    err = capsys.readouterr().err
    assert "no such file" in err and "TOML syntax error" in err and "UTF-8" in err


def test_console_script_never_prints_a_traceback(tmp_path):
    path = _write(tmp_path, _paper_text(**{"ts = 6.0": "ts = -1.0"}))
    proc = subprocess.run(
        [sys.executable, "-m", "prescribed.cli", "run", str(path), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and "controller.ts" in proc.stderr


def test_reproduce_writes_figures_and_a_consistent_summary(tmp_path):
    out = tmp_path / "paper"
    assert main(["reproduce", "--out", str(out), "--no-adaptive"]) == 0  # with the trade-off
    summary = json.loads((out / "summary.json").read_text())
    assert [rec["case"] for rec in summary["main"]] == [
        "paper-ts6",
        "paper-ts12",
        "paper-ts6-accel",
        "paper-ts12-accel",
    ]
    for reading in ("torque", "acceleration"):
        for n, stem in zip(range(2, 8), ["attitude", "errors", "torque"] * 2, strict=True):
            ts = 6 if n < 5 else 12
            for suffix in ("png", "pdf"):
                figure = out / f"{reading}-reading" / f"fig{n}_{stem}_ts{ts}.{suffix}"
                assert figure.stat().st_size > 1000
    # The summary's numbers are those of `prescribed run` on the same file.
    for rec in summary["main"]:
        run_metrics = json.loads((out / "runs" / rec["case"] / "metrics.json").read_text())
        for key, value in run_metrics.items():
            if isinstance(value, float) and math.isfinite(value):
                assert rec[key] == value
        text = (out / "runs" / rec["case"] / "scenario.toml").read_text()
        assert tomllib.loads(text)["controller"]["ts"] == rec["ts"]
    md = (out / "summary.md").read_text()
    assert "What holds and what does not" in md and len(summary["sentences"]) == 4
    # the section on pt-observer: its targets as measured, Figs. 2-7, the noise trade-off
    section = summary["keeps_claim"]
    assert "## A law that keeps the claim" in md
    for target in section["targets"]:  # a target met is a target whose numbers are within it
        if target["met"]:
            assert target["status"] == "ok" and target["saturation_time"] == 0.0
            assert max(target["error_at_ts"], target["error_after_ts"]) <= target["target_error"]
            assert target["target_torque"] is None or (
                target["peak_torque"] <= target["target_torque"]
            )
    missed = [t["case"] for t in section["targets"] if not t["met"]]
    assert missed == ["the same, observer told the actuator is ideal (observer_lag = 0)"]
    assert (out / "pt-observer" / "torque-reading" / "fig2_attitude_ts6.png").stat().st_size > 1000
    rows = pd.read_csv(out / "tradeoff" / "tradeoff.csv")
    assert len(rows) == 13 * 2 * 6 and (out / "tradeoff" / "pareto.png").is_file()
    pt = rows[(rows["law"] == "pt-observer") & (rows["reading"] == "torque")]
    assert (pt["error_at_ts"][pt["attitude_noise"] <= 1e-3] <= 1e-3).all()


def _short(tmp_path, name="short.toml", **edits):
    return _write(tmp_path, _paper_text(**{"duration = 30.0": "duration = 7.0", **edits}), name)


def test_compare_writes_runs_tables_and_figures(tmp_path):
    out = tmp_path / "cmp"
    path = _short(tmp_path)
    assert (
        main(["compare", str(path), "--controllers", "paper-ppt,smc,fixed-time", "--out", str(out)])
        == 0
    )
    table = pd.read_csv(out / "comparison.csv")
    assert list(table["controller"]) == ["paper-ppt", "smc", "fixed-time"]
    for name in table["controller"]:
        run = json.loads((out / name / "metrics.json").read_text())
        row = table[table["controller"] == name].iloc[0]
        assert row["iae"] == run["iae"] and row["status"] == run["status"]
    assert np.isfinite(table.loc[2, "settling_bound"]) and np.isnan(table.loc[0, "settling_bound"])
    for stem in ("errors", "torques", "error_norms"):
        assert (out / f"{stem}.png").stat().st_size > 1000
    assert "| fixed-time |" in (out / "comparison.md").read_text()


def test_compare_with_rotors_adds_columns_and_saturation(tmp_path):
    out = tmp_path / "cmp"
    path = _short(tmp_path, **{"[simulation]": '[actuator]\nmodel = "rotors"\n[simulation]'})
    assert main(["compare", str(path), "--controllers", "paper-ppt", "--out", str(out)]) == 0
    traj = pd.read_csv(out / "paper-ppt" / "trajectory.csv")
    assert list(traj.columns[13:]) == [
        "tau_applied_1",
        "tau_applied_2",
        "tau_applied_3",
        "w_1",
        "w_2",
        "w_3",
        "w_4",
    ]
    assert pd.read_csv(out / "comparison.csv")["saturation_time"].iloc[0] >= 0


def test_compare_rates(tmp_path):
    out = tmp_path / "rates"
    path = _short(tmp_path)
    assert (
        main(
            [
                "compare",
                str(path),
                "--controllers",
                "paper-ppt",
                "--rates",
                "100,500",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    table = pd.read_csv(out / "rates.csv")
    assert list(table["rate_hz"]) == [100.0, 500.0]
    assert len(pd.read_csv(out / "paper-ppt-100Hz" / "trajectory.csv")) == 701


def test_compare_rates_of_several_controllers_keeps_each_table(tmp_path):
    out = tmp_path / "rates"
    path = _short(tmp_path)
    assert (
        main(
            [
                "compare",
                str(path),
                "--controllers",
                "paper-ppt,backstepping",
                "--rates",
                "100,500",
                "--out",
                str(out),
            ]
        )
        == 0
    )
    for name in ("paper-ppt", "backstepping"):
        table = pd.read_csv(out / name / "rates.csv")
        assert list(table["rate_hz"]) == [100.0, 500.0]
    first = pd.read_csv(out / "paper-ppt" / "rates.csv")["peak_torque"]
    second = pd.read_csv(out / "backstepping" / "rates.csv")["peak_torque"]
    assert not first.equals(second)


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--controllers", "paper-ppt,lqr"], "--controllers: 'lqr': unknown kind 'lqr'"),
        (["--controllers", "paper-ppt", "--rates", "100,fast"], "--rates"),
        (["--controllers", "paper-ppt", "--rates", "-5"], "--rates"),
        (["--controllers", "paper-ppt", "--rates", "0.3"], "divide"),
        (
            ["--controllers", "paper-ppt", "--rates", "100,999999"],
            "compare --rates 100,999999 of 1 controller(s) would write about ",
        ),
        (["--controllers", "paper-ppt", "--rates", "100", "--max-output", "-1"], "--max-output"),
    ],
)
def test_compare_bad_options_exit_2(tmp_path, capsys, args, needle):
    path = _short(tmp_path)
    assert main(["compare", str(path), *args, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0], err


def test_validate_refuses_what_run_could_not_record_and_names_record_every(tmp_path, capsys):
    huge = _write(tmp_path, _paper_text(**{"duration = 30.0": "duration = 1000000.0"}), "h.toml")
    assert main(["validate", str(huge)]) == 2
    err = capsys.readouterr().err
    from prescribed.sim.kernel import RECORD_WIDTH
    from prescribed.sim.simulate import TRAJECTORY_LIMIT_BYTES, trajectory_bytes

    rows = 10**9 + 1  # 1e6 s at 1 ms, both ends
    need = rows * RECORD_WIDTH * 8
    assert f"simulation.record_every: the recorded trajectory would take {need / 1e9:.2f} GB" in err
    every = int(re.search(r"set record_every ≥ (\d+)", err).group(1))
    assert trajectory_bytes(1, rows - 1, every) <= TRAJECTORY_LIMIT_BYTES  # the advice fits
    text = _paper_text(**{"duration = 30.0": "duration = 7.0"})
    assert text.rstrip().endswith("dt = 0.001")  # [simulation] is the last table
    thin = _write(tmp_path, text + "record_every = 100\n", "t.toml")
    assert main(["run", str(thin), "--out", str(tmp_path / "thin")]) == 0
    table = pd.read_csv(tmp_path / "thin" / "trajectory.csv")
    assert len(table) == 71 and table["t"].iloc[1] == pytest.approx(0.1)


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (
            ["large-angles", "--runs", "abc"],
            "large-angles: argument --runs: invalid int value: 'abc'",
        ),
        (["run", "x.toml", "--out", "o", "--bogus"], "unrecognized arguments: --bogus"),
        (["export", "rust", "x.toml", "--out", "o"], "export: argument language: invalid choice"),
        (["large-angles", "--controllers", "px4,px4"], "--controllers: 'px4' is named twice"),
        (["large-angles", "--controllers", "pt-observer,"], "--controllers: an empty name"),
        (
            ["export", "c", "--controller", "px4", "MC_ROLL_P=5", "MC_ROLL_P=6", "--out", "o"],
            "export c: MC_ROLL_P is given twice",
        ),
    ],
)
def test_usage_mistakes_are_one_line_and_exit_2(tmp_path, capsys, argv, needle):
    argv = [str(tmp_path / a) if a in ("o", "x.toml") else a for a in argv]
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own checks end the process
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and needle in err[0], err


def test_a_choice_given_on_the_command_line_stays_text(tmp_path):
    """``px4_version=1.15`` is the version "1.15", not the number 1.15."""
    out = tmp_path / "px4"
    assert main(["export", "c", "--controller", "px4", "px4_version=1.15", "--out", str(out)]) == 0
    assert ".MC_ROLL_P = PR_C(6.5)" in (out / "px4.c").read_text()  # v1.15's default
