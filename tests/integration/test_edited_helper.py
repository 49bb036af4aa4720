"""An edited helper imported from a subfolder is compiled afresh on every path (run, compare,
sweep), with or without NUMBA_CACHE_DIR: each fresh process runs the current source."""

import json
import os
import subprocess
import sys
import textwrap
import uuid

import pandas as pd
import pytest

from prescribed._jit import cache_folder

LAW = """
from dataclasses import dataclass
import prescribed as ps
from {helpers}.gains import scale

@ps.law
@dataclass(frozen=True)
class Gain:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -scale(p.kp) * (x[i] - ref[i]) - x[3 + i]
"""
HELPER = "import numba\n\n\n@numba.njit\ndef scale(k):\n    return {factor} * k\n"


def _cli(*args, env=None):
    proc = subprocess.run(
        [sys.executable, "-m", "prescribed.cli", *args],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert proc.returncode == 0, proc.stderr
    return proc


def _first_torque(folder) -> float:
    """τ1 at t = 0 (N·m): −scale(kp)·e1(0), the same state in every run."""
    return float(pd.read_csv(folder / "trajectory.csv")["tau_1"].iloc[0])


def _project(tmp_path):
    """A user law importing ``scale`` from a subfolder; returns (law module, helpers, scenario)."""
    tag = uuid.uuid4().hex[:8]
    law, helpers = f"elaw_{tag}", f"ehelp_{tag}"
    (tmp_path / helpers).mkdir()
    (tmp_path / helpers / "__init__.py").write_text("")
    (tmp_path / f"{law}.py").write_text(LAW.format(helpers=helpers))
    scenario = tmp_path / "s.toml"
    scenario.write_text(
        textwrap.dedent(f"""
        duration = 0.5
        [plant]
        inertia = [0.039, 0.039, 0.071]
        [initial]
        attitude = [0.3, 0.2, -0.4]
        rate = [0.0, 0.0, 0.0]
        [reference]
        kind = "constant"
        value = [0.0, 0.0, 0.0]
        [controller]
        kind = "{law}:Gain"
        [simulation]
        method = "rk4"
        dt = 0.01
    """)
    )
    return law, tmp_path / helpers, scenario


@pytest.mark.parametrize("numba_cache_dir", [False, True])
def test_an_edited_helper_in_a_subfolder_gives_the_new_result(tmp_path, numba_cache_dir):
    law, helpers, scenario = _project(tmp_path)
    gains = helpers / "gains.py"
    gains.write_text(HELPER.format(factor="1.0"))
    sweep = tmp_path / "sweep.toml"
    sweep.write_text('runs = 1\nbackend = "numba"\nscenario = "s.toml"\n')
    env = dict(os.environ)
    if numba_cache_dir:  # the same folder, named by the user: the loop stays compiled
        env["NUMBA_CACHE_DIR"] = str(cache_folder().parent)
    else:
        env.pop("NUMBA_CACHE_DIR", None)
    _cli("run", str(scenario), "--out", str(tmp_path / "before"), env=env)
    before = _first_torque(tmp_path / "before")
    assert before == pytest.approx(-2.0 * 0.3, rel=1e-9)
    gains.write_text(HELPER.format(factor="3.0"))
    _cli("run", str(scenario), "--out", str(tmp_path / "run"), env=env)
    assert _first_torque(tmp_path / "run") == pytest.approx(3.0 * before, rel=1e-9)
    _cli(
        "compare",
        str(scenario),
        "--controllers",
        f"{law}:Gain,none",
        "--out",
        str(tmp_path / "cmp"),
        env=env,
    )
    folder = next(p for p in (tmp_path / "cmp").iterdir() if p.name.startswith(law))
    assert _first_torque(folder) == pytest.approx(3.0 * before, rel=1e-9)
    _cli("sweep", str(sweep), "--out", str(tmp_path / "sw"), env=env)
    row = pd.read_parquet(tmp_path / "sw" / "runs.parquet").iloc[0]
    run = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert row["peak_torque"] == pytest.approx(run["peak_torque"], rel=1e-9)


def test_a_cached_helper_sees_an_edit_to_the_helper_it_calls(tmp_path):
    """``scale`` is compiled with cache=True and calls ``factor`` from another file: Numba
    alone would keep the old ``factor`` in ``scale``'s cache."""
    _, helpers, scenario = _project(tmp_path)
    (helpers / "gains.py").write_text(
        f"import numba\n\nfrom {helpers.name}.base import factor\n\n\n"
        "@numba.njit(cache=True)\ndef scale(k):\n    return factor() * k\n"
    )
    base = helpers / "base.py"
    base.write_text("import numba\n\n\n@numba.njit\ndef factor():\n    return 1.0\n")
    _cli("run", str(scenario), "--out", str(tmp_path / "before"))
    before = _first_torque(tmp_path / "before")
    base.write_text(base.read_text().replace("return 1.0", "return 3.0"))
    _cli("run", str(scenario), "--out", str(tmp_path / "after"))
    assert _first_torque(tmp_path / "after") == pytest.approx(3.0 * before, rel=1e-9)
