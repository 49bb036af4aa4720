"""Observers attached to any law: by kind suffix in scenario files and on the command line,
to a user's law, and the errors a wrong observer setting gives."""

import dataclasses
import json
import pickle
import subprocess
import sys
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import prescribed as ps
from prescribed.cli import main
from prescribed.control.registry import kind_of, law_class
from prescribed.scenario import ScenarioError, packaged_scenario, parse_scenario
from prescribed.scenario.laws import controller_table
from prescribed.testing import check_law, evaluate

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
sys.path.insert(0, str(EXAMPLES))
from my_laws import PD  # noqa: E402


def _document(name="paper-ts6"):
    return tomllib.loads(packaged_scenario(name).read_text())


def _with_controller(table, name="paper-ts6"):
    doc = _document(name)
    doc["controller"] = table
    return doc


def test_an_observer_removes_the_printed_disturbance_from_a_plain_law():
    """Backstepping alone leaves d/(J c1 c2) of error; with an ESO the error is 100× smaller."""
    plain = parse_scenario(_with_controller({"kind": "backstepping"})).simulate().metrics_of(0)
    observed = parse_scenario(
        _with_controller({"kind": "backstepping+eso", "observer_bandwidth": 100.0})
    )
    m = observed.simulate().metrics_of(0)
    assert observed.controller.observer is ps.ObserverKind.ESO
    assert m["status"] == "ok" and plain["status"] == "ok"
    assert m["steady_error"] < plain["steady_error"] / 100


def test_the_suffix_sets_the_observer_and_the_kind_round_trips():
    for kind, expected in (("smc+eso", ps.ObserverKind.ESO), ("smc+ndo", ps.ObserverKind.NDO)):
        sc = parse_scenario(_with_controller({"kind": kind}))
        assert sc.controller.observer is expected
        assert isinstance(sc.controller, ps.SlidingMode)  # the law with an observer is the law
        assert kind_of(sc.controller) == kind
        again = parse_scenario(_with_controller(controller_table(sc.controller)))
        assert kind_of(again.controller) == kind and type(again.controller) is law_class(kind)


def test_a_user_law_takes_an_observer_by_suffix_and_by_function():
    doc = _with_controller(
        {"kind": "my_laws:PD+ndo", "kp": 3.0, "kd": 0.4, "observer_bandwidth": 60.0}
    )
    sc = parse_scenario(doc, folder=EXAMPLES)
    law = sc.controller
    assert isinstance(law, PD) and law.observer is ps.ObserverKind.NDO and law.kp == 3.0
    made = ps.with_observer(PD)
    assert type(law) is ps.with_observer(PD, "ndo") and made is ps.with_observer(PD)
    # PD has no inertia of its own: the observer's model is a field apart, the plant's by default
    assert np.array_equal(law.observer_inertia, sc.plant.inertia)
    m = sc.simulate().metrics_of(0)
    assert m["status"] == "ok"
    bare = (
        parse_scenario(
            _with_controller({"kind": "my_laws:PD", "kp": 3.0, "kd": 0.4}), folder=EXAMPLES
        )
        .simulate()
        .metrics_of(0)
    )
    # d is gone; what is left is PD's own lag behind the moving reference (no feed-forward)
    assert m["steady_error"] < bare["steady_error"] / 4


@pytest.mark.parametrize(
    "key,value,rule",
    [
        ("observer_order", 5, "observer_order must be one of 2, 3, 4"),
        ("observer_bandwidth", -1.0, "observer_bandwidth must be finite and > 0"),
        ("observer_lag", -0.1, "observer_lag must be finite and ≥ 0"),
        ("observer", "kalman", "must be one of 'eso', 'ndo'"),
    ],
)
def test_wrong_observer_settings_name_the_field(key, value, rule):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_with_controller({"kind": "backstepping+eso", key: value}))
    assert info.value.field == f"controller.{key}"
    assert rule.split(" must ")[-1] in str(info.value)


def test_unknown_and_doubled_observers_are_refused():
    for kind, text in (
        ("backstepping+kalman", "unknown kind"),
        ("pt-observer+eso", "already has an observer"),
    ):
        with pytest.raises(ScenarioError) as info:
            parse_scenario(_with_controller({"kind": kind}))
        assert info.value.field == "controller.kind" and text in str(info.value)
    with pytest.raises(TypeError, match=r"registered with @prescribed\.law"):
        ps.with_observer(dict)


def test_compare_on_the_command_line_with_observers(tmp_path):
    out = tmp_path / "cmp"
    code = main(
        [
            "compare",
            str(packaged_scenario("paper-ts6")),
            "--controllers",
            "backstepping+eso,pt-observer",
            "--out",
            str(out),
        ]
    )
    assert code == 0
    table = json.loads((out / "comparison.json").read_text())
    rows = {r["controller"]: r for r in table}
    assert rows["pt-observer"]["error_at_ts"] <= 1e-5
    assert rows["backstepping+eso"]["status"] == "ok"
    assert (out / "backstepping+eso" / "metrics.json").is_file()


@ps.law(compiled=False)
@dataclass(frozen=True)
class PythonPD:
    """A PD law Numba cannot compile (it imports), run as plain Python."""

    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        import math

        for i in range(3):
            tau[i] = -p.kp * (x[i] - ref[i]) - math.sqrt(p.kp) * x[3 + i]


@ps.law
@dataclass(frozen=True)
class DiagonalModel:
    """A law whose own inertia field is a diagonal (3,), which it keeps as it is."""

    inertia: np.ndarray = (0.039, 0.039, 0.071)

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.inertia[i] * (4.0 * (x[i] - ref[i]) + 4.0 * x[3 + i])


def test_a_python_law_keeps_running_as_python_with_an_observer():
    law = ps.with_observer(PythonPD)(kp=3.0)
    plain = evaluate(PythonPD(kp=3.0), 0.0, np.full(6, 0.1), np.zeros(9))
    assert np.array_equal(evaluate(law, 0.0, np.full(6, 0.1), np.zeros(9)), plain)  # f̂(0) = 0
    check_law(law)


def test_a_law_with_its_own_inertia_shape_gets_a_model_of_its_own():
    law = ps.with_observer(DiagonalModel)()
    assert np.shape(law.inertia) == (3,) and np.shape(law.observer_inertia) == (3, 3)
    check_law(law)


def test_observed_laws_pickle_into_a_fresh_process():
    law = dataclasses.replace(law_class("backstepping+eso")(), observer="ndo", c1=7.0)
    assert kind_of(law) == "backstepping+ndo"  # named after the instance's observer
    for obj in (law, ps.PTObserver(ts=5.0), ps.with_observer(PD)(kp=4.0)):
        again = pickle.loads(pickle.dumps(obj))
        assert type(again) is type(obj) and controller_table(again) == controller_table(obj)
    code = (
        "import pickle, sys; sys.path.insert(0, sys.argv[1]); "
        "law = pickle.loads(sys.stdin.buffer.read()); print(law.c1, law.observer.value)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code, str(EXAMPLES)],
        input=pickle.dumps(law),
        capture_output=True,
        check=True,
        timeout=120,
    )
    assert out.stdout.decode().split() == ["7.0", "ndo"]
