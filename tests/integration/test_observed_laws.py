"""Observers attached to any law: by kind suffix in scenario files and on the command line,
to a user's law, and the errors a wrong observer setting gives."""

import json
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import prescribed as ps
from prescribed.cli import main
from prescribed.control.registry import kind_of, law_class
from prescribed.scenario import ScenarioError, parse_scenario
from prescribed.scenario.laws import controller_table
from prescribed.study.report import packaged_scenario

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
    observed = parse_scenario(_with_controller({"kind": "backstepping+eso",
                                                "observer_bandwidth": 100.0}))  # fmt: skip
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


def test_a_user_law_takes_an_observer_by_suffix_and_by_function(tmp_path):
    doc = _with_controller({"kind": "my_laws:PD+ndo", "kp": 3.0, "kd": 0.4,
                            "observer_bandwidth": 60.0})  # fmt: skip
    sc = parse_scenario(doc, folder=EXAMPLES)
    law = sc.controller
    assert isinstance(law, PD) and law.observer is ps.ObserverKind.NDO and law.kp == 3.0
    made = ps.with_observer(PD)
    assert type(law) is ps.with_observer(PD, "ndo") and made is ps.with_observer(PD)
    assert np.array_equal(law.inertia, sc.plant.inertia)  # the observer's model: the plant's
    m = sc.simulate().metrics_of(0)
    assert m["status"] == "ok"
    bare = parse_scenario(_with_controller({"kind": "my_laws:PD", "kp": 3.0, "kd": 0.4}),
                          folder=EXAMPLES).simulate().metrics_of(0)  # fmt: skip
    # d is gone; what is left is PD's own lag behind the moving reference (no feed-forward)
    assert m["steady_error"] < bare["steady_error"] / 4


@pytest.mark.parametrize("key,value,rule", [
    ("observer_order", 5, "observer_order must be one of 2, 3, 4"),
    ("observer_bandwidth", -1.0, "observer_bandwidth must be finite and > 0"),
    ("observer_lag", -0.1, "observer_lag must be finite and ≥ 0"),
    ("observer", "kalman", 'must be one of \'eso\', \'ndo\''),
])  # fmt: skip
def test_wrong_observer_settings_name_the_field(key, value, rule):
    with pytest.raises(ScenarioError) as info:
        parse_scenario(_with_controller({"kind": "backstepping+eso", key: value}))
    assert info.value.field == f"controller.{key}"
    assert rule.split(" must ")[-1] in str(info.value)


def test_unknown_and_doubled_observers_are_refused():
    for kind, text in (("backstepping+kalman", "unknown kind"),
                       ("pt-observer+eso", "already has an observer")):  # fmt: skip
        with pytest.raises(ScenarioError) as info:
            parse_scenario(_with_controller({"kind": kind}))
        assert info.value.field == "controller.kind" and text in str(info.value)
    with pytest.raises(TypeError, match=r"registered with @prescribed\.law"):
        ps.with_observer(dict)


def test_compare_on_the_command_line_with_observers(tmp_path):
    out = tmp_path / "cmp"
    code = main(["compare", str(packaged_scenario("paper-ts6")), "--controllers",
                 "backstepping+eso,pt-observer", "--out", str(out)])  # fmt: skip
    assert code == 0
    table = json.loads((out / "comparison.json").read_text())
    rows = {r["controller"]: r for r in table}
    assert rows["pt-observer"]["error_at_ts"] <= 1e-5
    assert rows["backstepping+eso"]["status"] == "ok"
    assert (out / "backstepping+eso" / "metrics.json").is_file()
