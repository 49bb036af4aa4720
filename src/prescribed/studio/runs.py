"""What the page asks the simulator for: decimated traces, metrics and verdicts, Monte-Carlo, CSV.

The plotted trajectories are recorded by the loop itself every k-th control
instant (``FixedStep(record_every=k)``, k = ⌈periods / :data:`MAX_POINTS`⌉),
so the points on the page are exactly those of a full run at the same
instants, and the metrics, computed on the fly over every instant, are those
of ``prescribed run``. A flight is drawn the same way (:mod:`.flights`).
"""

from __future__ import annotations

import dataclasses
import io
import math
from dataclasses import dataclass

import numpy as np

from ..errors import ScenarioError
from ..scenario.flight import is_flight
from ..scenario.schema import Scenario, parse_scenario
from ..sim.metrics import MetricSpec
from ..sim.simulate import pack, run_packed, step_count
from .documents import (
    PageError,
    check_bounds,
    documents,
    effective,
    law_fields,
    share_deadline,
)

#: Most points per plotted curve (the loop records every k-th instant to stay below it).
MAX_POINTS = 500
#: Initial states of the Monte-Carlo button by default, and the most one request may ask for.
MONTE_CARLO_RUNS, MAX_MONTE_CARLO_RUNS = 200, 500


@dataclass(frozen=True)
class Prepared:
    """The validated scenarios of a page state: one per controller, the first one's document."""

    scenarios: list  # of Scenario, or of FlightScenario for a flight
    documents: list[dict]
    deadline: float | None

    @property
    def flight(self) -> bool:
        """Whether the state is a flight (``[plant] model = "rigid-body"``)."""
        return is_flight(self.documents[0])


def prepare(state: dict, served: dict, folder=None) -> Prepared:
    """Validate a page state into one :class:`Scenario` per controller (errors name the field).

    Controllers after the first read ``error_at_ts`` at the first one's ts
    and take it as their own ts where they have one and none is given.
    """
    docs, base = documents(state, served, folder)
    search = [p for p in (base.folder, folder) if p is not None]
    scenarios: list = []
    deadline = None
    for i, doc in enumerate(docs):
        if i == 1 and not is_flight(doc):
            share_deadline(docs, deadline, lambda kind: law_fields(kind, base.folder))
        try:
            scenario = parse_scenario(doc, folder=search)
            check_bounds(scenario)
        except ScenarioError as exc:
            raise PageError(
                exc.field, exc.message, i if exc.field.startswith("controller") else None
            ) from None
        if i == 0 and not is_flight(doc):
            deadline = scenario.deadline
        scenarios.append(scenario)
    return Prepared(scenarios, docs, deadline)


def _clean(values: np.ndarray) -> list:
    out = values.astype(object)
    out[~np.isfinite(values)] = None
    return out.tolist()


def record_every(scenario: Scenario) -> int:
    """The k of the plotted record: every k-th control instant, at most :data:`MAX_POINTS`."""
    periods = step_count(scenario.duration, scenario.method.dt)
    return max(1, math.ceil(periods / MAX_POINTS))


def plotted(scenario: Scenario, deadline: float | None = None):
    """The run the page draws: the :class:`~prescribed.sim.result.SimResult` at every k-th
    instant (see :func:`record_every`), ``error_at_ts`` read at ``deadline``."""
    method = dataclasses.replace(scenario.method, record_every=record_every(scenario))
    return scenario.simulate(method=method, deadline=deadline)


def traces(result) -> dict:
    """The curves of run 0 of ``result`` as lists: t, Θ, Θd, z1, max|z1|, τ (and rotors)."""
    n = int(result.rows[0])
    z1 = result.error[0, :n]
    out = {
        "t": _clean(result.time[:n]),
        "theta": _clean(result.state[0, :n, :3].T),
        "theta_d": _clean(result.reference[0, :n].T),
        "z1": _clean(z1.T),
        "z1_norm": _clean(np.max(np.abs(z1), axis=1)) if n else [],
        "tau": _clean(result.torque[0, :n].T),
        "tau_applied": None,
        "motor_speed": None,
    }
    if result.has_rotors:
        out["tau_applied"] = _clean(result.applied_torque[0, :n].T)
        out["motor_speed"] = _clean(result.motor_speed[0, :n].T)
    return out


def verdicts(metrics: dict, scenario: Scenario, deadline: float | None) -> list[dict]:
    """The claims of the report, each with ``holds`` (True, False or None) and a detail line."""
    tol, ok = scenario.tol, metrics["status"] == "ok"
    out = []
    for claim, key, what in (
        ("converged by ts", "error_at_ts", "max|z1| at ts"),
        ("stays after ts", "error_after_ts", "max|z1| after ts"),
    ):
        value = metrics[key]
        if deadline is None:
            out.append({"claim": claim, "holds": None, "detail": "no ts"})
            continue
        holds = ok and value is not None and value <= tol
        shown = "not reached" if value is None else f"{value:.3g} rad"
        sign = "≤" if holds else ">" if value is not None else "vs"
        out.append(
            {"claim": claim, "holds": holds, "detail": f"{what} {shown} {sign} tol {tol:g} rad"}
        )
    if scenario.actuator.has_rotors:
        authority = scenario.actuator.authority()
        peaks = [metrics[f"peak_torque_{i}"] for i in (1, 2, 3)]
        over = [
            axis
            for axis, p, a in zip(("roll", "pitch", "yaw"), peaks, authority, strict=True)
            if p is None or p > a
        ]
        detail = ", ".join(
            f"{p:.3g}/{a:.3g}" if p is not None else "—"
            for p, a in zip(peaks, authority, strict=True)
        )
        out.append(
            {
                "claim": "peak torque within authority",
                "holds": not over,
                "detail": f"peak/authority per axis {detail} N·m"
                + (f"; exceeds on {', '.join(over)}" if over else ""),
            }
        )
    else:
        peak = metrics["peak_torque"]
        shown = "—" if peak is None else f"{peak:.3g} N·m"
        out.append(
            {
                "claim": "peak torque within authority",
                "holds": None,
                "detail": f"peak {shown}; ideal actuator: no limit",
            }
        )
    return out


def simulate_page(prepared: Prepared) -> dict:
    """Every controller's run as the page draws it: traces, metrics, verdicts, effective values."""
    from ..control.registry import kind_of

    if prepared.flight:
        from .flights import simulate_flights

        return simulate_flights(prepared, MAX_POINTS)
    runs = []
    for i, scenario in enumerate(prepared.scenarios):
        result = plotted(scenario, None if i == 0 else prepared.deadline)
        metrics = result.metrics_of(0)
        runs.append(
            {
                "kind": kind_of(scenario.controller),
                "metrics": metrics,
                "verdicts": verdicts(metrics, scenario, prepared.deadline),
                "values": effective(scenario.controller),
                "traces": traces(result),
                "record_every": record_every(scenario),
            }
        )
    first = prepared.scenarios[0]
    authority = first.actuator.authority().tolist() if first.actuator.has_rotors else None
    return {
        "runs": runs,
        "ts": prepared.deadline,
        "tol": first.tol,
        "authority": authority,
        "duration": first.duration,
    }


def initial_states(runs: int, seed: int = 0) -> np.ndarray:
    """``runs`` initial (Θ, ω): roll and yaw uniform in ±1 rad, pitch in ±1.2 rad, rates in
    ±2 rad/s (the ranges of ``sweeps/paper-claim-ts6.toml``), from ``SeedSequence(seed)``."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    high = np.array([1.0, 1.2, 1.0, 2.0, 2.0, 2.0])
    return rng.uniform(-high, high, size=(runs, 6))


def monte_carlo(scenario: Scenario, runs: int = MONTE_CARLO_RUNS, seed: int = 0) -> dict:
    """The first controller from ``runs`` random initial states on the batch path (metrics only).

    Success is status ``ok`` with max|z1| ≤ tol at ts (the steady error for a law without ts).
    """
    if not isinstance(scenario, Scenario):
        raise PageError(
            "plant.model",
            "the Monte-Carlo draws initial attitudes of an attitude "
            "scenario; a flight starts from its [initial] table",
        )
    if isinstance(runs, bool) or not isinstance(runs, int) or not 1 <= runs <= MAX_MONTE_CARLO_RUNS:
        raise PageError("runs", f"must be an integer in [1, {MAX_MONTE_CARLO_RUNS}], got {runs!r}")
    spec = MetricSpec(tol=scenario.tol, deadline=scenario.deadline)
    batch = pack(
        scenario.plant,
        scenario.controller,
        scenario.reference,
        scenario.disturbance,
        initial_states(runs, seed),
        spec,
        scenario.actuator,
        scenario.sensors,
    )
    result = run_packed(
        batch, scenario.duration, dataclasses.replace(scenario.method, record_every=0)
    )
    frame = result.metrics_frame()
    key = "error_at_ts" if scenario.deadline is not None else "steady_error"
    errors = frame[key].to_numpy(dtype=float)
    ok = (frame["status"] == "ok").to_numpy() & (errors <= scenario.tol)
    counts = frame["status"].value_counts().to_dict()
    return {
        "runs": runs,
        "success": int(ok.sum()),
        "fraction": float(ok.mean()),
        "statuses": {str(k): int(v) for k, v in counts.items()},
        "metric": key,
        "errors": _clean(errors),
        "tol": scenario.tol,
    }


def trajectory_csv(scenario: Scenario) -> bytes:
    """``trajectory.csv`` of the full run, as ``prescribed run`` writes it."""
    if not isinstance(scenario, Scenario):
        from .flights import flight_csv

        return flight_csv(scenario)
    buffer = io.BytesIO()
    scenario.simulate().write_csv(buffer)
    return buffer.getvalue()
