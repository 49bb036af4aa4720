"""Bring your own law: the PD example outside the package, on every path, and check_law."""

import json
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import prescribed as ps
from prescribed._compile import BlockCompileError
from prescribed.scenario import ScenarioError, load_scenario
from prescribed.testing import LawCheckError, check_law, evaluate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))
from my_laws import PD, PID  # noqa: E402

J = np.diag([0.039, 0.039, 0.071])


def _rhs(x, tau, ref_accel=None):
    """Eq. (1) in plain NumPy: Θ̇ = S(Θ)ω, Jω̇ = −ω×Jω + τ (no disturbance)."""
    phi, theta = x[0], x[1]
    s = np.array(
        [
            [1, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)],
            [0, np.cos(phi), -np.sin(phi)],
            [0, np.sin(phi) / np.cos(theta), np.cos(phi) / np.cos(theta)],
        ]
    )
    w = x[3:]
    return np.concatenate([s @ w, np.linalg.solve(J, -np.cross(w, J @ w) + tau)])


def _independent_rk4(law, x0, theta_d, duration, dt):
    """Classical RK4 with the PD torque held over each period, written without the package."""
    x = np.array(x0, dtype=float)
    out = [x.copy()]
    for _ in range(round(duration / dt)):
        tau = -law.kp * (x[:3] - theta_d) - law.kd * x[3:]
        k1 = _rhs(x, tau)
        k2 = _rhs(x + 0.5 * dt * k1, tau)
        k3 = _rhs(x + 0.5 * dt * k2, tau)
        k4 = _rhs(x + dt * k3, tau)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        out.append(x.copy())
    return np.array(out)


def test_pd_example_equals_an_independent_rk4_to_round_off():
    law = PD(kp=3.0, kd=0.4)
    theta_d = np.array([0.2, -0.1, 0.3])
    x0 = [0.3, 0.2, -0.4, 0.5, -0.2, 0.1]
    res = ps.simulate(
        plant=ps.Plant(), controller=law, reference=ps.Constant(theta_d), initial=x0, duration=3.0
    )
    expected = _independent_rk4(law, x0, theta_d, 3.0, 1e-3)
    assert res.statuses() == [ps.Status.OK]
    assert np.abs(res.state[0] - expected).max() < 1e-12


def test_batch_of_a_user_law_equals_its_single_runs(rng):
    x0 = np.column_stack([rng.uniform(-0.5, 0.5, (6, 3)), rng.uniform(-1, 1, (6, 3))])
    kwargs = {
        "plant": ps.Plant(),
        "controller": PID(),
        "reference": ps.PAPER_REFERENCE,
        "duration": 2.0,
    }
    batch = ps.simulate(initial=x0, **kwargs)
    for i in range(6):
        assert np.array_equal(ps.simulate(initial=x0[i], **kwargs).state[0], batch.state[i])


def test_python_law_matches_the_compiled_law():
    @ps.law(compiled=False)
    @dataclass(frozen=True)
    class SlowPD:
        kp: float = 3.0
        kd: float = 0.4

        @staticmethod
        def torque(t, x, ref, p, memory, tau):
            tau[:] = -p.kp * (x[:3] - ref[:3]) - p.kd * x[3:]

    kwargs = {
        "plant": ps.Plant(),
        "reference": ps.PAPER_REFERENCE,
        "duration": 0.5,
        "initial": [0.3, 0.2, -0.4, 0, 0, 0],
    }
    fast = ps.simulate(controller=PD(kp=3.0, kd=0.4), **kwargs)
    slow = ps.simulate(controller=SlowPD(), **kwargs)
    assert np.allclose(fast.state, slow.state, rtol=0, atol=1e-13)
    method = ps.Adaptive(rtol=1e-10, atol=1e-12)
    slow_ct = ps.simulate(controller=SlowPD(), method=method, **kwargs)
    fast_ct = ps.simulate(controller=PD(kp=3.0, kd=0.4), method=method, **kwargs)
    assert np.abs(slow_ct.state[0] - fast_ct.state[0]).max() < 1e-12


def test_adaptive_path_runs_a_compiled_user_law():
    """The sampled loop converges to the continuous-time law at first order in dt (the hold)."""
    kwargs = {
        "plant": ps.Plant(),
        "reference": ps.PAPER_REFERENCE,
        "duration": 1.0,
        "initial": [0.3, 0.2, -0.4, 0, 0, 0],
        "controller": PD(),
    }
    adaptive = ps.simulate(method=ps.Adaptive(dt=1e-3), **kwargs).state[0, -1]
    errors = [
        np.abs(ps.simulate(method=ps.FixedStep(dt=dt), **kwargs).state[0, -1] - adaptive).max()
        for dt in (1e-3, 1e-4)
    ]
    assert 7.0 < errors[0] / errors[1] < 13.0


def test_a_python_law_that_raises_is_reported():
    @ps.law(compiled=False)
    @dataclass(frozen=True)
    class Broken:
        @staticmethod
        def torque(t, x, ref, p, memory, tau):
            raise ZeroDivisionError("on purpose")

    result = ps.simulate(
        plant=ps.Plant(),
        controller=Broken(),
        reference=ps.PAPER_REFERENCE,
        initial=np.zeros(6),
        duration=0.1,
    )
    assert result.metrics_of(0)["status"] == "law_error"
    assert result.messages[0] == "Broken.torque raised ZeroDivisionError: on purpose at t = 0 s"


def test_a_law_numba_cannot_compile_names_the_function_and_the_switch():
    @ps.law
    @dataclass(frozen=True)
    class Dicty:
        @staticmethod
        def torque(t, x, ref, p, memory, tau):
            table = {"a": object()}
            tau[0] = len(table)

    with pytest.raises(BlockCompileError) as info:
        ps.simulate(
            plant=ps.Plant(),
            controller=Dicty(),
            reference=ps.PAPER_REFERENCE,
            initial=np.zeros(6),
            duration=0.1,
        )
    message = str(info.value)
    assert "Dicty.torque" in message and "test_user_laws.py" in message
    assert "compiled=False" in message


@pytest.mark.parametrize(
    ("obj", "fix"),
    [
        ("paper-ppt", "use prescribed.controller('paper-ppt')"),
        (PD, "use PD()"),
        (None, "got NoneType"),
    ],
)
def test_what_is_not_a_law_is_refused_with_the_fix(obj, fix):
    with pytest.raises(TypeError, match="controller must be") as info:
        ps.simulate(
            plant=ps.Plant(),
            controller=obj,
            reference=ps.PAPER_REFERENCE,
            initial=np.zeros(6),
            duration=0.1,
        )
    assert fix in str(info.value)


def test_an_old_style_object_with_a_law_id_is_not_a_law():
    @dataclass(frozen=True)
    class OldStyle:
        law_id: int = 1

        def packed(self):
            return np.zeros(15)

    with pytest.raises(TypeError, match="an integer law_id is not a law"):
        ps.simulate(
            plant=ps.Plant(),
            controller=OldStyle(),
            reference=ps.PAPER_REFERENCE,
            initial=np.zeros(6),
            duration=0.1,
        )


def test_law_decorator_refuses_what_is_not_a_law_class():
    with pytest.raises(TypeError, match="frozen dataclass"):

        @ps.law
        class NotADataclass:
            @staticmethod
            def torque(t, x, ref, p, memory, tau):
                pass

    with pytest.raises(TypeError, match="as a @staticmethod"):

        @ps.law
        @dataclass(frozen=True)
        class NoTorque:
            kp: float = 1.0


# --------------------------------------------------------------------------- check_law


def test_check_law_passes_for_the_examples():
    check_law(PD())
    check_law(PID())


def test_check_law_catches_a_nan():
    @ps.law
    @dataclass(frozen=True)
    class NaNLaw:
        @staticmethod
        def torque(t, x, ref, p, memory, tau):
            for i in range(3):
                tau[i] = np.sqrt(x[3 + i])  # NaN for a negative rate

    with pytest.raises(LawCheckError, match="finite torque"):
        check_law(NaNLaw())


def test_check_law_catches_a_write_past_the_memory():
    @ps.law(memory_size=2)
    @dataclass(frozen=True)
    class Overflow:
        @staticmethod
        def torque(t, x, ref, p, memory, tau):
            for i in range(3):
                memory[i] = 1.0  # memory has 2 entries
                tau[i] = 0.0

    with pytest.raises(LawCheckError, match="memory size"):
        check_law(Overflow())


_RUNS = [0]


@ps.law(compiled=False)
@dataclass(frozen=True)
class Stateful:
    """Counts runs outside its memory, so a batch differs from its single runs."""

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        if t == 0.0:
            _RUNS[0] += 1
        tau[:] = -0.5 * (x[:3] - ref[:3]) - 0.2 * x[3:] + 1e-6 * _RUNS[0]


def test_check_law_catches_a_batch_that_differs_from_its_single_runs():
    with pytest.raises(LawCheckError, match="batch equals single runs"):
        check_law(Stateful(), samples=8, duration=0.2)


def test_evaluate_calls_the_compiled_entry_point():
    tau = evaluate(PD(kp=2.0, kd=0.5), 0.0, [0.1, 0.2, 0.3, 1.0, 2.0, 3.0], np.zeros(9))
    assert np.allclose(tau, [-0.2 - 0.5, -0.4 - 1.0, -0.6 - 1.5], rtol=0, atol=1e-15)


# --------------------------------------------------------------------------- scenario files


def _cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "prescribed.cli", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=600,
    )


def test_scenario_names_a_user_law_beside_it():
    sc = load_scenario(EXAMPLES / "pd.toml")
    assert type(sc.controller).__name__ == "PD" and sc.controller.kp == 2.0
    direct = ps.simulate(
        plant=sc.plant,
        controller=PD(),
        reference=sc.reference,
        disturbance=sc.disturbance,
        initial=sc.initial,
        duration=sc.duration,
    )
    assert np.array_equal(sc.simulate().state, direct.state)


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("kind", '"no_such_module:PD"', "controller.kind: cannot import module 'no_such_module'"),
        ("kind", '"my_laws:Nope"', "controller.kind: module 'my_laws' has no 'Nope'"),
        ("kq", "1.0", "controller.kq: unknown key for kind 'my_laws:PD' (its keys: kp, kd)"),
        ("kp", '"2.0"', "controller.kp: must be a number, got '2.0'"),
        ("kp", "true", "controller.kp: must be a number, got True"),
    ],
)
def test_user_law_tables_are_validated_with_one_line(tmp_path, key, value, message):
    text = (EXAMPLES / "pd.toml").read_text()
    if key == "kind":
        text = text.replace('kind = "my_laws:PD"', f"kind = {value}")
    else:
        text = text.replace("kp = 2.0", f"{key} = {value}")
    (tmp_path / "s.toml").write_text(text)
    (tmp_path / "my_laws.py").write_text((EXAMPLES / "my_laws.py").read_text())
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path / "s.toml")
    assert str(info.value).startswith(message)


def test_cli_run_and_compare_accept_a_user_law(tmp_path):
    run = _cli("run", str(EXAMPLES / "pd.toml"), "--out", str(tmp_path / "run"))
    assert run.returncode == 0, run.stderr
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    expected = load_scenario(EXAMPLES / "pd.toml").simulate().metrics_of(0)
    assert metrics["steady_error"] == expected["steady_error"]
    comp = _cli(
        "compare",
        str(EXAMPLES / "pd.toml"),
        "--controllers",
        "paper-ppt,my_laws:PD",
        "--out",
        str(tmp_path / "cmp"),
    )
    assert comp.returncode == 0, comp.stderr
    table = pd.read_csv(tmp_path / "cmp" / "comparison.csv")
    assert list(table["controller"]) == ["paper-ppt", "my_laws:PD"]
    assert table["steady_error"].iloc[1] == pytest.approx(expected["steady_error"], rel=1e-12)
    bad = _cli("validate", str(tmp_path / "missing.toml"))
    assert bad.returncode == 2


def test_sweep_makes_the_controller_a_grid_axis(tmp_path):
    (tmp_path / "my_laws.py").write_text((EXAMPLES / "my_laws.py").read_text())
    (tmp_path / "pd.toml").write_text((EXAMPLES / "pd.toml").read_text())
    (tmp_path / "sweep.toml").write_text(
        textwrap.dedent("""
        runs = 6
        seed = 3
        chunk = 4
        scenario = "pd.toml"
        [vary]
        "initial.attitude" = { uniform = [[-0.5, -0.5, -0.5], [0.5, 0.5, 0.5]] }
        [grid]
        controller = [{ kind = "paper-ppt", ts = 6.0 }, { kind = "my_laws:PD", kp = 3.0 }]
    """)
    )
    done = _cli("sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    runs = pd.read_parquet(tmp_path / "out" / "runs.parquet")
    assert len(runs) == 12 and set(runs["status"]) == {"ok"}
    assert set(runs["controller.kind"]) == {"paper-ppt", "my_laws:PD"}
    pd_runs = runs[runs["controller.kind"] == "my_laws:PD"]
    sc = load_scenario(tmp_path / "pd.toml")
    first = pd_runs.iloc[0]
    x0 = np.array([first[f"initial.attitude[{i}]"] for i in range(3)] + [0, 0, 0])
    alone = ps.simulate(
        plant=sc.plant,
        controller=PD(kp=3.0),
        reference=sc.reference,
        disturbance=sc.disturbance,
        initial=x0,
        duration=sc.duration,
        method=ps.FixedStep(record_every=0),
    )
    assert first["steady_error"] == alone.metrics_of(0)["steady_error"]


def test_installed_packages_register_laws_by_entry_point(tmp_path, monkeypatch):
    package = tmp_path / "acme_laws"
    package.mkdir()
    (package / "__init__.py").write_text((EXAMPLES / "my_laws.py").read_text())
    info = tmp_path / "acme_laws-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: acme-laws\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text("[prescribed.controllers]\nacme-pd = acme_laws:PD\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    from prescribed.control.registry import known_kinds

    assert "acme-pd" in known_kinds()
    law = ps.controller("acme-pd", kp=4.0)
    assert type(law).__name__ == "PD" and law.kp == 4.0
    assert ps.kind_of(law) == "acme-pd"
    check_law(law, samples=20)
