"""The compile cache across processes: keyed by the code a block calls, not by the files
beside it; shared safely by processes compiling at once; kept under its cap.

Each process compiles the law's entry point only (no simulation loop) and reports the
torque at one state with the entry points it compiled and loaded
(:data:`prescribed.blocks.cache.STATS`).
"""

import json
import os
import subprocess
import sys
import textwrap
import uuid

import pytest

LAW = """
from dataclasses import dataclass
import prescribed as ps
from {helpers}.gains import scale
from {helpers} import notes  # a sibling the torque never calls

@ps.law
@dataclass(frozen=True)
class Gain:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -scale(p.kp) * (x[i] - ref[i])
"""
HELPER = "import numba\n\n\n@numba.njit\ndef scale(k):\n    return {factor} * k\n"
NOTES = "def describe():\n    return {text!r}\n"
PROBE = """
import json, sys
import numpy as np
sys.path.insert(0, {folder!r})
{setup}
from prescribed.blocks import cache
from prescribed.testing import evaluate
tau = evaluate(law, 0.0, [0.3, 0.0, 0.0, 0.0, 0.0, 0.0], np.zeros(9))
print(json.dumps({{"tau": float(tau[0]), **cache.STATS}}))
"""


def _probe(folder, setup, env=None, wait=True):
    """A fresh process that builds ``law`` with ``setup`` and reports its torque τ1 (N·m)."""
    code = PROBE.format(folder=str(folder), setup=textwrap.dedent(setup))
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env or dict(os.environ),
    )
    return _report(proc) if wait else proc


def _report(proc) -> dict:
    out, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err
    return json.loads(out.strip().splitlines()[-1])


@pytest.fixture
def project(tmp_path):
    """A user law module importing ``scale`` and a sibling ``notes`` from a subfolder."""
    tag = uuid.uuid4().hex[:8]
    law, helpers = f"claw_{tag}", f"chelp_{tag}"
    (tmp_path / helpers).mkdir()
    (tmp_path / helpers / "__init__.py").write_text("")
    (tmp_path / helpers / "gains.py").write_text(HELPER.format(factor="1.0"))
    (tmp_path / helpers / "notes.py").write_text(NOTES.format(text="first"))
    (tmp_path / f"{law}.py").write_text(LAW.format(helpers=helpers))
    return tmp_path, f"from {law} import Gain\nlaw = Gain()", tmp_path / helpers


def test_an_edit_beside_the_law_compiles_nothing_and_an_edited_helper_is_seen(project):
    folder, setup, helpers = project
    first = _probe(folder, setup)
    assert first["tau"] == pytest.approx(-2.0 * 0.3, rel=1e-12)  # τ1 = −scale(kp)·e1
    assert first["compiled"] == 1
    (helpers / "notes.py").write_text(NOTES.format(text="edited, never called"))
    again = _probe(folder, setup)
    assert again == {"tau": first["tau"], "compiled": 0, "loaded": 1}
    (helpers / "gains.py").write_text(HELPER.format(factor="3.0"))
    edited = _probe(folder, setup)
    assert edited["compiled"] == 1
    assert edited["tau"] == pytest.approx(3.0 * first["tau"], rel=1e-12)


def test_a_law_defined_in_a_function_is_cached_across_processes(tmp_path):
    gain = 1.0 + int(uuid.uuid4().hex[:6], 16) / 2**24  # a law no other run has compiled
    setup = f"""
    from dataclasses import dataclass
    import prescribed as ps

    def make():
        @ps.law
        @dataclass(frozen=True)
        class Local:
            @staticmethod
            def torque(t, x, ref, p, memory, tau):
                for i in range(3):
                    tau[i] = -{gain!r} * x[i]
        return Local

    law = make()()
    """
    first = _probe(tmp_path, setup)
    second = _probe(tmp_path, setup)
    assert first["tau"] == second["tau"] == pytest.approx(-gain * 0.3, rel=1e-12)
    assert (first["compiled"], second["compiled"], second["loaded"]) == (1, 0, 1)


def test_two_processes_compiling_the_same_law_at_once_both_succeed(project):
    folder, setup, _ = project
    start = folder / "start"
    gate = (
        f"import pathlib, time\nwhile not pathlib.Path({str(start)!r}).exists():\n"
        "    time.sleep(0.01)\n"
    )
    procs = [_probe(folder, gate + setup, wait=False) for _ in range(2)]
    start.write_text("")
    reports = [_report(p) for p in procs]
    assert [r["tau"] for r in reports] == [pytest.approx(-2.0 * 0.3, rel=1e-12)] * 2
    assert _probe(folder, setup) == {"tau": reports[0]["tau"], "compiled": 0, "loaded": 1}


def test_the_cache_stays_under_its_cap(tmp_path):
    env = {
        **os.environ,
        "PRESCRIBED_CACHE_ENTRIES": "2",
        "NUMBA_CACHE_DIR": str(tmp_path / "cache"),
    }  # the shared cache keeps its entries
    gains = [1.0 + int(uuid.uuid4().hex[:6], 16) / 2**24 + k for k in range(4)]
    setup = """
    from dataclasses import dataclass
    import prescribed as ps
    from prescribed._jit import cache_folder
    from prescribed.blocks.cache import entries_folder
    from prescribed.testing import evaluate

    def make(gain):
        @ps.law
        @dataclass(frozen=True)
        class Scaled:
            @staticmethod
            def torque(t, x, ref, p, memory, tau):
                for i in range(3):
                    tau[i] = -gain * x[i]
        return Scaled()

    for gain in GAINS:
        law = make(gain)
        evaluate(law, 0.0, np.zeros(6), np.zeros(9))
        count = len(list(entries_folder().glob("_prescribed_entry_*.py")))
        assert count <= 2, count
    assert len(list(cache_folder().rglob("_prescribed_entry_*.nbi"))) <= 2
    """.replace("GAINS", repr(gains))
    report = _probe(tmp_path, setup, env=env)
    assert report["compiled"] == 4
    assert report["tau"] == pytest.approx(-gains[-1] * 0.3, rel=1e-12)
