"""The page's state → scenario documents → TOML, and the bounds of one request (no server)."""

import tomllib

import pytest

from prescribed.errors import ScenarioError
from prescribed.scenario import parse_scenario, read_document, shipped_scenarios
from prescribed.scenario.laws import controller_table
from prescribed.studio.documents import (
    PageError,
    controller_tables,
    documents,
    toml_text,
)
from prescribed.studio.forms import law_form, nice_step, number_range
from prescribed.studio.runs import prepare

BASE = {"scenario": "paper-ts6-accel"}


@pytest.mark.parametrize("name", sorted(shipped_scenarios()))
def test_toml_text_reads_back_to_the_same_document(name):
    document = read_document(shipped_scenarios()[name])
    assert tomllib.loads(toml_text(document, "a header\nof two lines")) == document


def test_toml_text_writes_nested_tables_inline_tables_and_odd_keys():
    document = {
        "title": 'a "quoted" ψ\n',
        "n": 3,
        "on": True,
        "x": 1e-300,
        "grid": {
            "controller": [{"kind": "paper-ppt", "ts": 6.0}],
            "a b": {"deep": [[1.0, 2], [3, 4]]},
        },
    }
    assert tomllib.loads(toml_text(document)) == document


def test_settings_are_laid_over_the_base_file(served):
    state = {
        "base": BASE,
        "settings": {
            "duration": 20.0,
            "disturbance.enters": "torque",
            "control_rate": 500.0,
            "actuator.model": "rotors",
            "sensors.delay": 2,
            "plant.model": "quaternion",
            "disturbance.amplitude": [0.1, 0.0, 0.1],
        },
    }
    (doc,), _ = documents(state, served)
    assert doc["duration"] == 20.0 and doc["disturbance"]["enters"] == "torque"
    assert doc["simulation"]["control_dt"] == 0.002 and doc["simulation"]["dt"] == 0.001
    assert doc["actuator"] == {"model": "rotors"} and doc["sensors"]["delay"] == 2
    assert doc["plant"]["model"] == "quaternion"
    assert doc["disturbance"]["amplitude"] == [0.1, 0.0, 0.1]
    assert served["paper-ts6-accel"].document["duration"] == 30.0  # the base is left alone


def test_the_base_files_own_rate_leaves_its_simulation_table_as_written(served):
    (doc,), _ = documents(
        {"base": {"scenario": "pt-observer-ts6-rotors"}, "settings": {"control_rate": 1000.0}},
        served,
    )
    assert doc["simulation"] == served["pt-observer-ts6-rotors"].document["simulation"]


def test_a_controller_of_the_base_kind_starts_from_the_base_table(served):
    base = served["paper-ts6-accel"]
    tables = controller_tables(
        {
            "controllers": [
                {"kind": "paper-ppt", "params": {"ts": 7.0}},
                {"kind": "px4", "params": {"MC_ROLL_P": None}},
            ]
        },
        base,
    )
    assert tables[0] == {**base.document["controller"], "ts": 7.0}
    assert tables[1] == {"kind": "px4"}  # None: the field's default


@pytest.mark.parametrize(
    ("state", "field", "line"),
    [
        (
            {"settings": {"duration": 300.0}},
            "duration",
            "duration: the studio simulates at most 120 s, got 300",
        ),
        (
            {"settings": {"control_rate": 8000.0}},
            "control_rate",
            "control_rate: 240000 control periods: the studio takes at most 120000; "
            "lower the rate or the duration",
        ),
        ({"settings": {"nope": 1}}, "nope", "nope: unknown setting"),
        (
            {"controllers": [{"kind": "paper-ppt", "params": {"eta1": -1.0}}]},
            "controller.eta1",
            "controller.eta1: must be finite and > 0, got -1.0",
        ),
        (
            {
                "controllers": [
                    {"kind": k} for k in ("paper-ppt", "px4", "smc", "pt-observer", "none")
                ]
            },
            "controllers",
            "controllers: choose 1 to 4 controllers",
        ),
        (
            {"base": {"upload": "duration = [", "name": "broken.toml"}},
            "upload",
            "broken.toml: TOML syntax error: Invalid value (at end of document)",
        ),
    ],
)
def test_invalid_input_names_the_field_with_the_command_lines_message(served, state, field, line):
    with pytest.raises(ScenarioError) as info:
        prepare({"base": BASE, **state}, served)
    assert info.value.field == field and str(info.value) == line


def test_an_upload_reads_as_the_file_would(served, tmp_path):
    text = (shipped_scenarios()["paper-ts6"]).read_text()
    prepared = prepare({"base": {"upload": text, "name": "mine.toml"}}, served)
    assert prepared.documents[0] == tomllib.loads(text)
    with pytest.raises(PageError, match="larger than the 1048576 byte limit"):
        prepare({"base": {"upload": "#" * (1 << 20) + "\n", "name": "big.toml"}}, served)


def test_other_controllers_take_the_first_ones_ts(served):
    prepared = prepare(
        {
            "base": BASE,
            "controllers": [
                {"kind": "paper-ppt", "params": {"ts": 8.0}},
                {"kind": "pt-observer"},
                {"kind": "backstepping"},
            ],
        },
        served,
    )
    assert prepared.deadline == 8.0
    assert prepared.scenarios[1].controller.ts == 8.0
    assert "ts" not in prepared.documents[2]["controller"]


def test_every_field_of_a_law_becomes_a_page_field():
    from prescribed.control.registry import BUILTIN

    for kind, cls in BUILTIN.items():
        specs = law_form(cls, cls())
        assert [s["name"] for s in specs] == [
            f for f in cls.__dataclass_fields__ if cls.__dataclass_fields__[f].init
        ], kind
    specs = {s["name"]: s for s in law_form(BUILTIN["pt-observer"], BUILTIN["pt-observer"]())}
    assert specs["ts"]["type"] == "number" and specs["ts"]["max"] == 24.0
    assert specs["observer_order"]["type"] == "int" and specs["observer_order"]["step"] == 1
    assert specs["after_ts"]["type"] == "enum" and "keep" in specs["after_ts"]["choices"]
    assert specs["inertia"]["type"] == "vector" and specs["inertia"]["value"] == [
        0.039,
        0.039,
        0.071,
    ]


def test_a_user_law_gets_fields_too(served, tmp_path):
    (tmp_path / "my_studio_law.py").write_text(
        "from dataclasses import dataclass\nimport prescribed as ps\n\n@ps.law\n"
        "@dataclass(frozen=True)\nclass Gain:\n    kp: float = 2.0\n    on: bool = True\n\n"
        "    @staticmethod\n    def torque(t, x, ref, p, memory, tau):\n"
        "        for i in range(3):\n            tau[i] = -p.kp * (x[i] - ref[i]) - x[3 + i]\n"
    )
    from prescribed.studio.forms import page_form

    form = page_form(
        {"base": BASE, "controllers": [{"kind": "paper-ppt"}, {"kind": "my_studio_law:Gain"}]},
        served,
        tmp_path,
    )
    specs = form["controllers"][1]["fields"]
    assert [(s["name"], s["type"]) for s in specs] == [("kp", "number"), ("on", "bool")]


def test_slider_steps_are_round():
    assert nice_step(24.0) == 0.1 and nice_step(7.04) == 0.02 and nice_step(0.2) == 0.001
    assert number_range(-0.5, -0.5) == {"min": -2.0, "max": 0.0, "step": 0.01}
    assert number_range(0.0, 3.0) == {"min": 0.0, "max": 3.0, "step": 0.01}


def test_a_downloaded_document_parses_to_the_pages_scenario(served):
    state = {
        "base": BASE,
        "settings": {"control_rate": 500.0},
        "controllers": [{"kind": "paper-ppt", "params": {"ts": 6.5, "c1": 4.0}}],
    }
    prepared = prepare(state, served)
    again = parse_scenario(tomllib.loads(toml_text(prepared.documents[0])))
    assert controller_table(again.controller) == controller_table(prepared.scenarios[0].controller)
    assert again.method == prepared.scenarios[0].method
