"""Scenario fuzzing: valid documents are accepted; each broken one exits 2 naming its field.

The default run tries a few hundred documents; ``pytest -m campaign`` runs the
full campaign (10,000 documents) and prints its count.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from prescribed.cli import main
from prescribed.control.pt_scaling import UnboundedTorqueWarning

finite = st.floats(-5, 5, allow_nan=False, allow_infinity=False)
vec3 = st.lists(finite, min_size=3, max_size=3)


def _toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
    return "[" + ", ".join(_toml_value(x) for x in v) + "]"


def to_toml(doc: dict) -> str:
    """A tiny TOML writer for scenario documents (top-level keys, then tables)."""
    lines = [f"{k} = {_toml_value(v)}" for k, v in doc.items() if not isinstance(v, dict)]
    for name, table in doc.items():
        if isinstance(table, dict):
            lines.append(f"[{name}]")
            lines += [f"{k} = {_toml_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


@st.composite
def inertias(draw):
    if draw(st.booleans()):
        return draw(st.lists(st.floats(0.001, 1.0), min_size=3, max_size=3))
    a = np.array(draw(st.lists(st.floats(-0.1, 0.1), min_size=9, max_size=9))).reshape(3, 3)
    j = a @ a.T + np.eye(3) * draw(st.floats(0.01, 0.2))
    return j.tolist()


@st.composite
def valid_documents(draw):
    dt = draw(st.sampled_from([1e-3, 2e-3, 5e-3, 0.01]))
    steps = draw(st.integers(0, 2000))
    duration = steps * dt
    doc = {
        "duration": duration,
        "plant": {"inertia": draw(inertias())},
        "initial": {"attitude": draw(vec3), "rate": draw(vec3)},
    }
    if draw(st.booleans()):
        doc["reference"] = {"kind": "constant", "value": draw(vec3)}
    else:
        doc["reference"] = {
            "kind": "sinusoid",
            "amplitude": draw(vec3),
            "frequency": draw(vec3),
            "phase": draw(vec3),
        }
    kind = draw(st.sampled_from(["none", "constant", "sinusoid"]))
    dist = {"kind": kind, "enters": draw(st.sampled_from(["torque", "acceleration"]))}
    if kind == "constant":
        dist["value"] = draw(vec3)
    elif kind == "sinusoid":
        dist.update(amplitude=draw(vec3), frequency=draw(vec3), offset=draw(vec3))
    doc["disturbance"] = dist
    kind = draw(
        st.sampled_from(
            [
                "paper-ppt",
                "pt-scaling",
                "backstepping",
                "cascade-pid",
                "smc",
                "finite-time",
                "fixed-time",
                "predefined-time",
                "none",
            ]
        )
    )
    if kind in ("paper-ppt", "pt-scaling") and duration == 0:
        kind = "none"
    doc["controller"] = {"kind": kind, **draw(_controller_keys(kind, duration))}
    # the adaptive path has no memory to keep: cascade-pid (7 floats of memory) runs fixed-step
    methods = ["rk4", "euler"] if kind == "cascade-pid" else ["rk4", "euler", "adaptive"]
    method = draw(st.sampled_from(methods))
    doc["simulation"] = {"method": method, "dt": dt}
    if method != "adaptive":
        if draw(st.booleans()):
            doc["actuator"] = {"model": "rotors", "time_constant": draw(st.floats(0, 0.1))}
        if draw(st.booleans()):
            doc["sensors"] = {
                "delay": draw(st.integers(0, 5)),
                "seed": draw(st.integers(0, 99)),
                "rate_noise": draw(st.floats(0, 0.1)),
            }
    doc.setdefault("actuator", {"model": "ideal"})
    doc.setdefault("sensors", {"delay": 0})
    return doc


@st.composite
def _controller_keys(draw, kind, duration):
    gain = st.floats(0.1, 10)
    if kind == "paper-ppt":
        return {
            "ts": draw(st.floats(min(1e-3, duration), duration)),
            "eta1": draw(gain),
            "after_ts": draw(st.sampled_from(["as-printed", "corrected"])),
        }
    if kind == "pt-scaling":
        return {"ts": draw(st.floats(min(1e-3, duration), duration)), "h": draw(gain)}
    if kind == "cascade-pid":
        return {"rate_p": draw(st.lists(gain, min_size=3, max_size=3))}
    if kind == "smc":
        return {"lam": draw(gain), "boundary": draw(st.sampled_from(["sat", "tanh"]))}
    if kind == "finite-time":
        return {"a2": draw(st.floats(0.1, 0.9))}
    if kind == "fixed-time":
        return {"p": draw(st.floats(0.5, 0.9)), "q": draw(st.floats(1.1, 3))}
    if kind == "predefined-time":
        return {"t1": draw(gain), "p": draw(st.floats(0.05, 0.5))}
    return {}


# Each mutation breaks one rule and names the field the message must contain.
def _set(table, key, value):
    def apply(doc):
        (doc if table is None else doc[table])[key] = value
        return f"{table}.{key}" if table else key

    return apply


def _delete(table, key):
    def apply(doc):
        del (doc if table is None else doc[table])[key]
        return f"{table}.{key}" if table else key

    return apply


MUTATIONS = {
    "nan duration": _set(None, "duration", math.nan),
    "inf rate": _set("initial", "rate", [0.0, math.inf, 0.0]),
    "-inf attitude": _set("initial", "attitude", [-math.inf, 0.0, 0.0]),
    "negative inertia": _set("plant", "inertia", [0.039, -0.039, 0.071]),
    "non-symmetric inertia": _set("plant", "inertia", [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]),
    "indefinite inertia": _set("plant", "inertia", [[1, 2, 0], [2, 1, 0], [0, 0, 1]]),
    "zero dt": _set("simulation", "dt", 0.0),
    "negative dt": _set("simulation", "dt", -1e-3),
    "string dt": _set("simulation", "dt", "fast"),
    "string gain": _set("controller", "kind", "pid"),
    "unknown key": _set("plant", "mass", 1.5),
    "unknown table": _set(None, "wind", {"speed": 3.0}),
    "bad actuator model": _set("actuator", "model", "servo"),
    "negative delay": _set("sensors", "delay", -2),
    "fractional delay": _set("sensors", "delay", 1.5),
    "negative noise": _set("sensors", "rate_noise", -0.1),
    "missing initial": _delete(None, "initial"),
    "missing attitude": _delete("initial", "attitude"),
    "huge array": _set("initial", "rate", [0.0] * 1000),
    "short array": _set("initial", "attitude", [0.1]),
    "bad enters": _set("disturbance", "enters", "force"),
    "bad method": _set("simulation", "method", "rk45"),
    # wrong types are never coerced: numbers must be TOML numbers
    "string duration": _set(None, "duration", "10"),
    "boolean duration": _set(None, "duration", True),
    "boolean attitude": _set("initial", "attitude", [True, False, True]),
    "string inertia": _set("plant", "inertia", ["0.039", "0.039", "0.071"]),
    "boolean noise": _set("sensors", "rate_noise", True),
    "string dt number": _set("simulation", "dt", "0.001"),
    # huge values become validation errors, never overflow
    "huge duration": _set(None, "duration", 1e308),
    "huge inertia": _set("plant", "inertia", [1e308, 1e308, 1e308]),
}


def _ppt_mutations(doc):
    out = {}
    if doc["controller"]["kind"] in ("paper-ppt", "pt-scaling"):
        out["ts zero"] = _set("controller", "ts", 0.0)
        out["ts negative"] = _set("controller", "ts", -1.0)
        out["ts beyond duration"] = _set("controller", "ts", doc["duration"] + 1.0)
        gain = "eta2" if doc["controller"]["kind"] == "paper-ppt" else "k1"
        out["nan gain"] = _set("controller", gain, math.nan)
    if doc["controller"]["kind"] != "none":
        out["controller unknown key"] = _set("controller", "gain", 1.0)
        key = next(
            (k for k in doc["controller"] if k not in ("kind", "after_ts", "boundary")), None
        )
        if key is not None:
            value = doc["controller"][key]
            wrong = [str(v) for v in value] if isinstance(value, list) else str(value)
            out["controller string number"] = _set("controller", key, wrong)
            out["controller boolean number"] = _set("controller", key, True)
    if doc["duration"] > 0:
        out["dt beyond duration"] = _set("simulation", "dt", doc["duration"] * 1.5)
        out["tiny dt"] = _set("simulation", "dt", 1e-300)
    if doc["simulation"]["method"] != "adaptive":
        out["control_dt not a multiple"] = _set(
            "simulation", "control_dt", doc["simulation"]["dt"] * 1.5
        )
    return out


def _validate(tmp_path_factory, data: bytes):
    path = tmp_path_factory.mktemp("fuzz") / "s.toml"
    path.write_bytes(data)
    return main(["validate", str(path)])


COUNT = {"valid": 0, "invalid": 0, "bytes": 0}


def _one_document(tmp_path_factory, capsys, doc, data):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        _check_document(tmp_path_factory, capsys, doc, data)
    for warning in caught:  # drawn on purpose: a pt-scaling h whose ideal torque is unbounded
        assert issubclass(warning.category, UnboundedTorqueWarning), warning
        assert str(warning.message).startswith("h="), warning


def _check_document(tmp_path_factory, capsys, doc, data):
    assert _validate(tmp_path_factory, to_toml(doc).encode()) == 0, capsys.readouterr().err
    COUNT["valid"] += 1
    capsys.readouterr()
    mutations = {**MUTATIONS, **_ppt_mutations(doc)}
    name = data.draw(st.sampled_from(sorted(mutations)))
    field = mutations[name](doc)
    assert _validate(tmp_path_factory, to_toml(doc).encode()) == 2, name
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0], (name, err)
    COUNT["invalid"] += 1
    # Raw-byte damage: non-UTF-8 bytes or a TOML syntax error, both file-level.
    text = to_toml(doc).encode()
    cut = data.draw(st.integers(0, len(text)))
    damage = data.draw(st.sampled_from([b"\xff\xfe", b"[[", b"= =", b'"unterminated']))
    assert _validate(tmp_path_factory, text[:cut] + damage + text[cut:]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "Traceback" not in err[0]
    COUNT["bytes"] += 1


FAST = settings(
    max_examples=150,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
FULL = settings(
    max_examples=3400,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)


@FAST
@given(doc=valid_documents(), data=st.data())
def test_scenario_fuzz_fast(tmp_path_factory, capsys, doc, data):
    _one_document(tmp_path_factory, capsys, doc, data)


@pytest.mark.campaign
@FULL
@given(doc=valid_documents(), data=st.data())
def test_scenario_fuzz_campaign(tmp_path_factory, capsys, doc, data):
    _one_document(tmp_path_factory, capsys, doc, data)


@pytest.mark.campaign
def test_campaign_count(capsys):
    """Runs after the campaign in file order and prints what it tried."""
    total = sum(COUNT.values())
    with capsys.disabled():
        print(
            f"\nscenario fuzz campaign: {COUNT['valid']} valid, {COUNT['invalid']} invalid, "
            f"{COUNT['bytes']} damaged files; {total} documents, 0 tracebacks"
        )
    assert total >= 10_000
