"""One rule for parameters: a field takes the vehicle's value only through ``ps.from_plant``.

The same law, built from Python and from a scenario file with the same values
on the same vehicle, packs to the same record; a field's name alone never
changes its value.
"""

import dataclasses
import enum
import textwrap

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import prescribed as ps
from prescribed._from_plant import bind
from prescribed.control.layout import layout_of
from prescribed.control.registry import BUILTIN, law_class
from prescribed.errors import ScenarioError
from prescribed.model.rotors import RotorParams
from prescribed.scenario.laws import build_controller
from prescribed.scenario.schema import Scenario, load_scenario

KINDS = [*sorted(BUILTIN), "paper-ppt+eso", "backstepping+ndo"]


def _row(law) -> bytes:
    return layout_of(law).row(law).tobytes()


def _python_scenario(law, plant, actuator) -> Scenario:
    return Scenario(
        duration=6.0,
        plant=plant,
        initial=np.zeros(6),
        reference=ps.PAPER_REFERENCE,
        disturbance=ps.NO_DISTURBANCE,
        controller=law,
        method=ps.FixedStep(),
        actuator=actuator,
    )


def _scaled_values(cls, factors):
    """Some of the class's plain float fields, scaled (a marker field is left to the vehicle)."""
    values = {}
    floats = [
        f
        for f in dataclasses.fields(cls)
        if f.init and type(f.default) is float and np.isfinite(f.default) and f.default > 0
    ]
    for f, factor in zip(floats, factors, strict=False):
        values[f.name] = f.default * factor
    return values


@st.composite
def vehicles(draw):
    diagonal = draw(st.lists(st.floats(0.01, 0.3), min_size=3, max_size=3))
    plant = ps.Plant(inertia=tuple(diagonal))
    if draw(st.booleans()):
        return plant, ps.IdealActuator()
    rotors = RotorParams(
        arm_length=draw(st.floats(0.1, 0.4)),
        mass=draw(st.floats(1.0, 3.0)),
        speed_max=draw(st.floats(700.0, 900.0)),
    )
    return plant, ps.RotorActuator(rotors=rotors, time_constant=draw(st.floats(0.0, 0.05)))


@pytest.mark.parametrize("kind", KINDS)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(vehicle=vehicles(), factors=st.lists(st.sampled_from([0.5, 1.0, 1.5]), max_size=4))
def test_a_law_from_python_and_from_a_scenario_file_packs_the_same_record(kind, vehicle, factors):
    plant, actuator = vehicle
    cls = law_class(kind)
    values = _scaled_values(cls, factors)
    try:
        from_python = _python_scenario(cls(**values), plant, actuator).controller
    except ValueError:
        with pytest.raises(ScenarioError):
            build_controller({"kind": kind, **values}, plant, actuator=actuator)
        return
    from_file = build_controller({"kind": kind, **values}, plant, actuator=actuator)
    assert _row(from_python) == _row(from_file)
    assert _row(from_python) == _row(bind(cls(**values), plant, actuator))


def test_a_marked_field_reads_the_vehicle_and_an_explicit_value_is_kept():
    plant = ps.Plant(inertia=(0.05, 0.06, 0.07))
    rotors = ps.RotorActuator(rotors=RotorParams(mass=1.5), time_constant=0.03)
    law = _python_scenario(ps.PTObserver(), plant, rotors).controller
    assert np.array_equal(law.inertia, plant.inertia)
    assert law.observer_lag == 0.03
    px4 = _python_scenario(ps.PX4Attitude(), plant, rotors).controller
    assert px4.vehicle_mass == 1.5
    given_j = (0.1, 0.1, 0.2)
    kept = _python_scenario(ps.PaperPPT(inertia=given_j), plant, rotors).controller
    assert np.array_equal(kept.inertia, np.diag(given_j))
    alone = ps.PaperPPT()  # not bound: the default vehicle's inertia in its record
    assert np.array_equal(layout_of(alone).record(alone)["inertia"][0], ps.Plant().inertia)


def test_from_plant_refuses_an_unknown_quantity():
    with pytest.raises(ValueError, match="from_plant takes one of"):
        ps.from_plant("inertial")


PLAIN = '''
from dataclasses import dataclass

import numpy as np

import prescribed as ps


@ps.law
@dataclass(frozen=True)
class Plain:
    """Fields whose names once meant the vehicle's values; here ordinary gains."""

    inertia: np.ndarray = (0.5, 0.25, 0.125)
    observer_lag: float = 0.75
    vehicle_mass: float = 9.0
    rotor_count: int = 6

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.inertia[i] * (x[i] - ref[i]) * p.observer_lag
'''


def _scenario_file(folder, kind, actuator=""):
    path = folder / "plain.toml"
    path.write_text(
        textwrap.dedent(f"""
        duration = 1.0
        [plant]
        inertia = [0.05, 0.06, 0.07]
        [initial]
        attitude = [0.1, 0.0, 0.0]
        rate = [0.0, 0.0, 0.0]
        [reference]
        kind = "sinusoid"
        amplitude = [0.1, 0.0, 0.0]
        frequency = [1.0, 0.0, 0.0]
        phase = [0.0, 0.0, 0.0]
        [disturbance]
        kind = "none"
        [controller]
        kind = "{kind}"
        {actuator}
        """),
        encoding="utf-8",
    )
    return path


def test_plain_fields_named_like_the_vehicle_keep_their_own_defaults(tmp_path):
    (tmp_path / "plain_fields.py").write_text(PLAIN, encoding="utf-8")
    rotors = '[actuator]\nmodel = "rotors"\ntime_constant = 0.02\nmass = 1.5'
    scenario = load_scenario(_scenario_file(tmp_path, "plain_fields:Plain", rotors))
    law = scenario.controller
    assert np.array_equal(np.asarray(law.inertia), [0.5, 0.25, 0.125])
    assert (law.observer_lag, law.vehicle_mass, law.rotor_count) == (0.75, 9.0, 6)
    python = _python_scenario(type(law)(), scenario.plant, scenario.actuator).controller
    assert _row(python) == _row(law)


def test_enum_fields_are_not_mistaken_for_markers():
    member = next(iter(ps.AfterTs))
    assert isinstance(member, enum.Enum)
    law = _python_scenario(ps.PaperPPT(after_ts=member), ps.Plant(), ps.IdealActuator())
    assert law.controller.after_ts is member


def test_simulate_binds_a_law_to_the_plant_and_actuator_it_is_given():
    from prescribed.sim.metrics import MetricSpec
    from prescribed.sim.simulate import pack

    plant = ps.Plant(inertia=(0.05, 0.06, 0.07))
    rotors = ps.RotorActuator(time_constant=0.03)
    batch = pack(
        plant,
        ps.PTObserver(),
        ps.PAPER_REFERENCE,
        ps.NO_DISTURBANCE,
        np.zeros(6),
        MetricSpec(),
        rotors,
    )
    bound = _python_scenario(ps.PTObserver(), plant, rotors).controller
    assert batch.inputs.law[0].tobytes() == _row(bound)
    assert bound.observer_lag == 0.03


def test_marked_fields_name_what_each_field_reads():
    assert ps.PaperPPT.__dataclass_fields__["inertia"].default == ps.from_plant("inertia")
    from prescribed._from_plant import marked_fields

    assert marked_fields(ps.PaperPPT) == {"inertia": "inertia"}
    assert marked_fields(ps.PTObserver)["observer_lag"] == "actuator_lag"
    assert marked_fields(ps.PX4Attitude)["vehicle_mass"] == "mass"
    assert marked_fields(ps.ZeroTorque) == {}


def test_nominal_fields_keep_the_model_of_what_a_study_varies():
    from prescribed._from_plant import nominal_fields

    nominal = {"inertia": [[1.0, 0, 0], [0, 2.0, 0], [0, 0, 3.0]], "actuator_lag": 0.02}.get
    assert nominal_fields(ps.PaperPPT, {"plant.inertia"}, nominal) == {
        "inertia": nominal("inertia")
    }
    assert nominal_fields(ps.PaperPPT, {"actuator.time_constant"}, nominal) == {}
    assert nominal_fields(ps.PTObserver, {"actuator.time_constant"}, nominal) == {
        "observer_lag": 0.02
    }
    assert nominal_fields(ps.PTObserver, {"actuator.time_constant"}, lambda q: None) == {}
