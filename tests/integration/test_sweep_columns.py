"""A sweep's prepared columns are what each run's own document gives through the parser.

The oracle is the slow path: run i's scenario document (:meth:`Sweep.document`),
parsed by :func:`prescribed.scenario.parse_scenario` and packed alone with
:func:`prescribed.sim.simulate.pack` as run i. The prepared chunk must hold, for every
run, the same bytes in every record the loops read, the same step and duration, the
same values columns as the old one-dict-per-run table (:func:`flat_columns` of the
run's values), and the parser's own message for a run it refuses.
"""

from pathlib import Path

import numpy as np
import pytest

from prescribed.errors import ScenarioError
from prescribed.scenario import parse_scenario
from prescribed.sim.metrics import MetricSpec
from prescribed.sim.simulate import pack
from prescribed.study.columns import flat_columns
from prescribed.study.sweep import load_sweep, prepare_chunk

SCENARIOS = Path(__file__).resolve().parents[2] / "src" / "prescribed" / "scenarios"
UNIFORM_STATE = (
    '"initial.attitude" = { uniform = [[-1.0, -1.2, -1.0], [1.0, 1.2, 1.0]] }\n'
    '"initial.rate" = { uniform = [[-2.0, -2.0, -2.0], [2.0, 2.0, 2.0]] }\n'
)

CASES = {
    "initial state": ("paper-ts6-accel", UNIFORM_STATE, ""),
    "initial quaternion": (
        "paper-ts6-accel-quaternion",
        '"initial.quaternion" = { uniform_rotation = true }\n',
        "",
    ),
    "disturbance": (
        "paper-ts6-accel",
        UNIFORM_STATE + '"disturbance.amplitude" = '
        "{ uniform = [[-0.6, 0.0, -0.6], [-0.4, 0.1, -0.4]] }\n",
        "",
    ),
    "inertia": (
        "paper-ts6-accel",
        '"plant.inertia" = { normal = [[0.039, 0.039, 0.071], [0.02, 0.02, 0.03]] }\n',
        "",
    ),  # some draws are not positive definite
    "observer lag": (
        "pt-observer-ts6-rotors",
        '"controller.observer_lag" = '
        '{ uniform = [0.01, 0.03] }\n"actuator.time_constant" = '
        "{ uniform = [0.01, 0.03] }\n",
        "",
    ),
    "noise": (
        "paper-ts6-accel",
        UNIFORM_STATE + '"sensors.rate_noise" = { uniform = [0.0, '
        '0.01] }\n"sensors.attitude_noise" = { choice = [0.0, 0.001] }\n',
        "",
    ),
    "law gains": (
        "paper-ts6-accel",
        '"controller.eta1" = { uniform = [1.0, 2.5] }\n"controller.c1" = { choice = [3.0, 5.0] }\n',
        "",
    ),
    "grid": (
        "paper-ts6-accel",
        UNIFORM_STATE,
        '"disturbance.enters" = ["torque", '
        '"acceleration"]\n"controller.ts" = [1.5, 1.0]\n"plant.model" = ["euler", '
        '"quaternion"]\n',
    ),
    "quaternion near zero": (
        "paper-ts6-accel-quaternion",
        '"initial.quaternion" = { uniform = '
        "[[-1e-12, -1e-12, -1e-12, -1e-12], [2e-12, 2e-12, 2e-12, 2e-12]] }\n",
        '"disturbance.enters" = ["torque", "acceleration"]\n',
    ),
    "quaternion partly near zero": (
        "paper-ts6-accel-quaternion",
        '"initial.quaternion" = { '
        "uniform = [[-1e-12, -1e-12, -1e-12, -1e-12], [2e-12, 2e-12, "
        "2e-12, 2e-9]] }\n",
        "",
    ),
    "grid of tables": (
        "paper-ts6-accel",
        '"initial.rate" = { uniform = [-0.5, 0.5] }\n',
        'controller = [{ kind = "paper-ppt", ts = 1.5 }, { kind = '
        '"backstepping" }]\n"initial" = [{ attitude = [0.1, 0.2, 0.3], rate = '
        "[0.0, 0.0, 0.0] }]\n",
    ),
}


def _sweep(tmp_path, base, vary, grid, runs):
    text = (SCENARIOS / f"{base}.toml").read_text()
    text = text.replace("duration = 30.0", "duration = 2.0").replace("ts = 6.0", "ts = 1.5")
    (tmp_path / "base.toml").write_text(text)
    path = tmp_path / "sweep.toml"
    path.write_text(
        f'runs = {runs}\nseed = 5\nchunk = 4\nscenario = "base.toml"\n[vary]\n{vary}[grid]\n{grid}'
    )
    return load_sweep(path)


def _records(batch, row):
    """Row ``row`` of every input as bytes, field by field (the padding of an aligned record
    is not part of it)."""
    return [_field_bytes(part[row : row + 1]) for part in batch.inputs]


def _field_bytes(array):
    if array.dtype.names is None:
        return np.ascontiguousarray(array).tobytes()
    return b"".join(_field_bytes(array[name]) for name in array.dtype.names)


@pytest.mark.parametrize("case", sorted(CASES))
def test_prepared_runs_are_their_documents_parsed_and_packed_alone(tmp_path, case):
    base, vary, grid = CASES[case]
    sweep = _sweep(tmp_path, base, vary, grid, runs=6)
    base_deadline = sweep.parse(sweep.base).deadline
    for start, stop in ((0, sweep.total), (1, min(sweep.total, 9))):  # any chunk
        prepared = prepare_chunk(sweep, start, stop)
        rows = prepared.rows()
        where = {
            int(run): (group, k) for group in prepared.groups for k, run in enumerate(group.runs)
        }
        for position, index in enumerate(range(start, stop)):
            document, values = sweep.document(index)
            row = rows[index]
            for name, value in flat_columns(values).items():
                assert row[name] == value or (value != value and row[name] != row[name])
            try:
                sc = parse_scenario(document, folder=sweep.folders)
            except ScenarioError as exc:
                assert row["status"] == "invalid" and row["message"] == str(exc)
                assert position not in where
                continue
            group, k = where[position]
            deadline = sc.deadline if sc.deadline is not None else base_deadline
            alone = pack(
                sc.plant,
                sc.controller,
                sc.reference,
                sc.disturbance,
                sc.initial,
                MetricSpec(tol=sc.tol, deadline=deadline),
                sc.actuator,
                sc.sensors,
                first_run=index,
            )
            assert _records(group.batch, k) == _records(alone, 0), (case, index)
            assert group.batch.blocks == alone.blocks
            assert (group.duration, group.method.dt, group.method.substeps) == (
                sc.duration,
                sc.method.dt,
                sc.method.substeps,
            )
            error = sc.initial_error
            assert row["initial_error_norm"] == float(np.linalg.norm(error))


def test_runs_of_one_law_share_one_batch_whatever_their_gains(tmp_path):
    base, vary, grid = CASES["law gains"]
    sweep = _sweep(tmp_path, base, vary, grid, runs=5)
    prepared = prepare_chunk(sweep, 0, sweep.total)
    assert len(prepared.groups) == 1  # gains are records of one compiled law
    assert sorted(prepared.groups[0].runs.tolist()) == list(range(sweep.total))
    gains = {sweep.values(i)["controller.eta1"] for i in range(sweep.total)}
    assert len(gains) == sweep.total  # every run its own gain


def test_a_quaternion_the_parser_refuses_makes_only_its_own_run_invalid(tmp_path):
    base, vary, grid = CASES["quaternion near zero"]
    sweep = _sweep(tmp_path, base, vary, grid, runs=6)
    rows = prepare_chunk(sweep, 0, sweep.total).rows()
    refused = {i for i, row in rows.items() if row.get("status") == "invalid"}
    assert refused and len(refused) < sweep.total
    for i in refused:
        assert rows[i]["message"].startswith("initial.quaternion: must be nonzero")
