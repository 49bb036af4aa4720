"""Flight scenarios in the studio: the flown path, its reference, errors and metrics.

A flight (``[plant] model = "rigid-body"``, :mod:`prescribed.scenario.flight`)
is drawn from the loop's own record at every k-th attitude instant
(``record_every = k``, k = ⌈periods / :data:`~.runs.MAX_POINTS`⌉); its metrics
are computed by the loop over every instant, so they are those of
``prescribed run`` on the same document.
"""

from __future__ import annotations

import dataclasses
import io
import math

import numpy as np

from ..scenario.flight import POSITION_KINDS, FlightScenario

#: The page's name and unit of each flight metric, in the order the table shows them.
METRIC_LABELS = {
    "position_rmse": "m",
    "position_max_error": "m",
    "attitude_rmse": "rad",
    "attitude_max_error": "rad",
    "thrust_peak": "N",
    "torque_peak_x": "N·m",
    "torque_peak_y": "N·m",
    "torque_peak_z": "N·m",
    "saturation_time": "s",
    "energy": "J",
    "final_position_error": "m",
}


def _clean(values: np.ndarray) -> list:
    out = values.astype(object)
    out[~np.isfinite(values)] = None
    return out.tolist()


def flight_record_every(scenario: FlightScenario, points: int) -> int:
    """The k of the plotted record: every k-th attitude instant, at most ``points`` rows."""
    periods = round(scenario.duration / scenario.period)
    return max(1, math.ceil(periods / points))


def flown(scenario: FlightScenario, points: int):
    """The :class:`~prescribed.sim.flight.FlightResult` the page draws (every k-th row)."""
    every = flight_record_every(scenario, points)
    return dataclasses.replace(scenario, record_every=every).simulate()


def position_error(result) -> np.ndarray:
    """‖p − r_d‖ at each recorded instant, shape (R,), m (the loop's ``err_p``)."""
    e = result.position - result.record[:, 17:20]
    return np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1] + e[:, 2] * e[:, 2])


def flight_traces(result) -> dict:
    """The curves of a flight as lists: t (s); p, r_d (3 rows, m); ‖p − r_d‖ (m); Θ, Θd (rad);
    ω (rad/s); τ (N·m); thrust (N); rotor speeds (rad/s)."""
    column = result.column
    rows = lambda names: _clean(np.array([column(n) for n in names]))  # noqa: E731
    return {
        "t": _clean(result.time),
        "position": _clean(result.position.T),
        "position_ref": rows(("x_ref", "y_ref", "z_ref")),
        "position_error": _clean(position_error(result)),
        "theta": rows(("phi", "theta", "psi")),
        "theta_d": rows(("phi_ref", "theta_ref", "psi_ref")),
        "rate": rows(("p", "q", "r")),
        "tau": rows(("tau_x", "tau_y", "tau_z")),
        "thrust": _clean(column("thrust")),
        "motor_speed": rows([f"eta_{i + 1}" for i in range(result.rotors)]),
    }


def flight_metrics(result) -> dict:
    """The metrics as JSON holds them (a non-finite number as null)."""
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v)
        for k, v in result.metrics.items()
    }


def block_values(block) -> dict:
    """Every init field of a block as a TOML value (enums as values, arrays as lists)."""
    import enum

    out = {}
    for f in dataclasses.fields(block):
        if not f.init:
            continue
        value = getattr(block, f.name)
        if isinstance(value, enum.Enum):
            value = value.value
        elif isinstance(value, np.ndarray | tuple):
            value = np.asarray(value).tolist()
        elif isinstance(value, np.generic):
            value = value.item()
        out[f.name] = value
    return out


def position_kind(scenario: FlightScenario, document: dict) -> str:
    """The ``[position]`` kind of a flight: the built-in name or the file's ``module:Class``."""
    for name, cls in POSITION_KINDS.items():
        if type(scenario.position) is cls:
            return name
    return str(document["position"]["kind"])


def position_document(scenario: FlightScenario, document: dict) -> dict:
    """``[position]`` holding every parameter as the flight ran it (and the file's ``rate``)."""
    own = document.get("position") or {}
    table = {"kind": position_kind(scenario, document)}
    if "rate" in own:
        table["rate"] = own["rate"]
    table.update({k: v for k, v in block_values(scenario.position).items() if v is not None})
    return table


def simulate_flights(prepared, points: int) -> dict:
    """Every controller's flight as the page draws it: traces, metrics, effective values."""
    from ..control.registry import kind_of
    from .documents import effective

    runs = []
    for scenario in prepared.scenarios:
        result = flown(scenario, points)
        runs.append(
            {
                "kind": kind_of(scenario.controller),
                "metrics": flight_metrics(result),
                "verdicts": [],
                "values": effective(scenario.controller),
                "position_values": _finite_values(block_values(scenario.position)),
                "traces": flight_traces(result),
                "record_every": flight_record_every(scenario, points),
            }
        )
    first = prepared.scenarios[0]
    return {
        "flight": True,
        "runs": runs,
        "ts": None,
        "tol": None,
        "authority": None,
        "duration": first.duration,
        "metric_units": METRIC_LABELS,
        "position_kind": position_kind(first, prepared.documents[0]),
    }


def _finite_values(values: dict) -> dict:
    return {
        k: (None if isinstance(v, float) and not math.isfinite(v) else v) for k, v in values.items()
    }


def flight_csv(scenario: FlightScenario) -> bytes:
    """``trajectory.csv`` of the full flight, as ``prescribed run`` writes it."""
    buffer = io.BytesIO()
    scenario.simulate().write_csv(buffer)
    return buffer.getvalue()


# --------------------------------------------------------------------------- the page's fields

_LABELS = {
    "duration": "duration (s)",
    "control_rate": "attitude rate (Hz)",
    "position.rate": "position rate (Hz)",
    "sensors.attitude_noise": "attitude noise σΘ (rad)",
    "sensors.rate_noise": "rate noise σω (rad/s)",
    "sensors.delay": "sensor delay (periods)",
}


def flight_settings_form(scenario: FlightScenario) -> list[dict]:
    """The flight-wide fields (:data:`~.documents.FLIGHT_SETTINGS`), valued from the scenario."""
    from .documents import MAX_DURATION

    rate = 1.0 / scenario.period
    sensors = scenario.sensors
    specs = [
        {
            "name": "duration",
            "type": "number",
            "value": scenario.duration,
            "min": 0.0,
            "max": MAX_DURATION,
            "step": 0.5,
        },
        {
            "name": "control_rate",
            "type": "number",
            "value": rate,
            "min": 50.0,
            "max": 4000.0,
            "step": 50.0,
        },
        {
            "name": "position.rate",
            "type": "number",
            "value": rate / scenario.position_every,
            "min": 10.0,
            "max": max(1000.0, rate),
            "step": 10.0,
        },
    ]
    specs += sensor_fields(sensors)
    for spec in specs:
        spec["label"], spec["doc"] = _LABELS[spec["name"]], ""
    return specs


def sensor_fields(sensors) -> list[dict]:
    """Form fields of a :class:`~prescribed.model.sensors.Sensors`: noise (rad, rad/s), delay."""
    return [
        {
            "name": "sensors.attitude_noise",
            "type": "number",
            "value": sensors.attitude_noise,
            "min": 0.0,
            "max": max(0.01, sensors.attitude_noise),
            "step": 1e-4,
        },
        {
            "name": "sensors.rate_noise",
            "type": "number",
            "value": sensors.rate_noise,
            "min": 0.0,
            "max": max(0.1, sensors.rate_noise),
            "step": 1e-3,
        },
        {
            "name": "sensors.delay",
            "type": "int",
            "value": sensors.delay,
            "min": 0,
            "max": max(20, sensors.delay),
            "step": 1,
        },
    ]
