"""--resume refuses to mix rows of two codes: any edit to a block, a helper it imports, a file the
scenario reads, or the backend since the sweep started is named in one line; an unchanged
sweep resumes to the rows of a clean one. Every result folder records the provenance."""

import json
import shutil
import textwrap
import uuid

import pandas as pd
import pytest

from prescribed.cli import main
from prescribed.sim.backends.lanes import lane_target

LAW = """
from dataclasses import dataclass
import prescribed as ps
from {helpers}.gains import scale

@ps.law
@dataclass(frozen=True)
class Gain:
    kp: float = 2.0
    kd: float = 1.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -scale(p.kp) * (x[i] - ref[i]) - p.kd * x[3 + i]
"""
HELPER = "import numba\n\n\n@numba.njit\ndef scale(k):\n    return 1.0 * k\n"
DISTURBANCE = """
from dataclasses import dataclass
import prescribed as ps

@ps.reference
@dataclass(frozen=True)
class Push:
    level: float = 0.1

    @staticmethod
    def evaluate(t, p, out):
        for i in range(9):
            out[i] = 0.0
        out[0] = p.level
"""
POINTS = "t,phi,theta,psi\n0,0,0,0\n1,0.1,0,0\n2,0.1,0.1,0\n"


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    """A sweep of a user law (with a helper in a subfolder), a user disturbance and a waypoints
    CSV, run to the end once: (folder, names of its files, the sweep file, out, rows)."""
    root = tmp_path_factory.mktemp("provenance")
    tag = uuid.uuid4().hex[:8]  # module names of their own: this process imports them once
    names = {"law": f"plaw_{tag}", "helpers": f"phelp_{tag}", "push": f"ppush_{tag}"}
    (root / names["helpers"]).mkdir()
    (root / names["helpers"] / "__init__.py").write_text("")
    (root / names["helpers"] / "gains.py").write_text(HELPER)
    (root / f"{names['law']}.py").write_text(LAW.format(helpers=names["helpers"]))
    (root / f"{names['push']}.py").write_text(DISTURBANCE)
    (root / "points.csv").write_text(POINTS)
    (root / "base.toml").write_text(
        textwrap.dedent(f"""
        duration = 1.0
        [plant]
        inertia = [0.039, 0.039, 0.071]
        [initial]
        attitude = [0.3, 0.2, -0.4]
        rate = [0.0, 0.0, 0.0]
        [reference]
        kind = "waypoints"
        file = "points.csv"
        [disturbance]
        kind = "{names["push"]}:Push"
        [controller]
        kind = "{names["law"]}:Gain"
        [simulation]
        method = "rk4"
        dt = 0.01
    """)
    )
    sweep = root / "sweep.toml"
    sweep.write_text(
        'runs = 6\nseed = 5\nchunk = 2\nscenario = "base.toml"\n[vary]\n'
        '"initial.attitude" = { uniform = [[-1, -1, -1], [1, 1, 1]] }\n'
    )
    out = root / "done"
    assert main(["sweep", str(sweep), "--out", str(out)]) == 0
    return root, names, sweep, out, pd.read_parquet(out / "runs.parquet")


def _interrupted(project, tmp_path):
    """A copy of the finished sweep with its last two chunks gone, as a kill would leave it."""
    _, _, sweep, out, rows = project
    copy = tmp_path / "partial"
    shutil.copytree(out, copy)
    (copy / "runs.parquet").unlink()
    chunks = sorted((copy / "chunks").glob("chunk-*.parquet"))
    assert len(chunks) == 3
    for chunk in chunks[1:]:
        chunk.unlink()
    return sweep, copy, rows


@pytest.mark.parametrize(
    ("edit", "named"),
    [
        (lambda n: (f"{n['law']}.py", "kp: float = 2.0", "kp: float = 8.0"), "{law}.py changed"),
        (
            lambda n: (f"{n['helpers']}/gains.py", "1.0 * k", "2.0 * k"),
            "{helpers}/gains.py changed",
        ),
        (
            lambda n: (f"{n['push']}.py", "level: float = 0.1", "level: float = 0.3"),
            "{push}.py changed",
        ),
        (lambda n: ("points.csv", "1,0.1,0,0", "1,0.2,0,0"), "points.csv changed"),
        (
            lambda n: ("sweep.toml", "chunk = 2", 'chunk = 2\nbackend = "numba"'),
            "backend changed (auto → numba)",
        ),
    ],
)
def test_resume_after_an_edit_is_refused_naming_it(project, tmp_path, capsys, edit, named):
    root, names, _, _, _ = project
    sweep, out, rows = _interrupted(project, tmp_path)
    path, old, new = edit(names)
    original = (root / path).read_text()
    assert old in original
    (root / path).write_text(original.replace(old, new))
    try:
        assert main(["sweep", str(sweep), "--out", str(out), "--resume"]) == 2
    finally:
        (root / path).write_text(original)
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith(
        f"prescribed: error: cannot resume: {named.format(**names)} since the sweep started"
    ), err
    assert len(list((out / "chunks").glob("*.parquet"))) == 1  # nothing was computed
    # the edit undone, the same sweep resumes to the rows of the clean one
    assert main(["sweep", str(sweep), "--out", str(out), "--resume"]) == 0
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), rows)


def test_the_sweep_records_every_file_it_reaches(project):
    _, names, _, out, rows = project
    recorded = json.loads((out / "sweep.json").read_text())["provenance"]
    assert json.loads((out / "provenance.json").read_text()) == recorded
    files = {k for k in recorded if k.endswith((".py", ".csv"))}
    assert files == {
        f"{names['law']}.py",
        f"{names['helpers']}/__init__.py",
        f"{names['helpers']}/gains.py",
        f"{names['push']}.py",
        "points.csv",
    }
    assert recorded["backend"] == "auto" and {"prescribed", "numba"} <= set(recorded)
    assert recorded["lanes"] == lane_target()  # what the batches were built for here
    assert set(rows["status"]) == {"ok"}


def test_a_resume_on_another_cpu_names_both_lane_targets(project, tmp_path):
    sweep, out, rows = _interrupted(project, tmp_path)
    manifest = json.loads((out / "sweep.json").read_text())
    manifest["provenance"]["lanes"] = "8 runs per block, avx512f, cc (GCC) 14.2.0"
    (out / "sweep.json").write_text(json.dumps(manifest))
    assert main(["sweep", str(sweep), "--out", str(out), "--resume"]) == 0
    both = f"8 runs per block, avx512f, cc (GCC) 14.2.0; then {lane_target()}"
    assert json.loads((out / "provenance.json").read_text())["lanes"] == both
    assert json.loads((out / "sweep.json").read_text())["provenance"]["lanes"] == both
    pd.testing.assert_frame_equal(pd.read_parquet(out / "runs.parquet"), rows)


def test_a_manifest_without_provenance_is_refused(project, tmp_path, capsys):
    sweep, out, _ = _interrupted(project, tmp_path)
    manifest = json.loads((out / "sweep.json").read_text())
    del manifest["provenance"]
    (out / "sweep.json").write_text(json.dumps(manifest))
    assert main(["sweep", str(sweep), "--out", str(out), "--resume"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot resume" in err[0] and "records no provenance" in err[0]


def test_run_and_compare_record_their_provenance(project, tmp_path):
    root, names, _, _, _ = project
    scenario = str(root / "base.toml")
    assert main(["run", scenario, "--out", str(tmp_path / "run")]) == 0
    run = json.loads((tmp_path / "run" / "provenance.json").read_text())
    assert {f"{names['law']}.py", f"{names['helpers']}/gains.py", "points.csv"} <= set(run)
    assert main(["compare", scenario, "--controllers", "none", "--out", str(tmp_path / "cmp")]) == 0
    compared = json.loads((tmp_path / "cmp" / "provenance.json").read_text())
    assert "points.csv" in compared and f"{names['law']}.py" not in compared  # not run
