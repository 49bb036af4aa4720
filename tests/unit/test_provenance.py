"""What a result records about its code: the user files its blocks reach, versions, backend."""

import importlib
import sys
import textwrap

import pytest

import prescribed as ps
from prescribed.provenance import block_files, changed, closure_digest, provenance


@pytest.fixture
def user_package(tmp_path, monkeypatch):
    """A law module importing a helper from a subfolder, and an unrelated sibling file."""
    (tmp_path / "helpers").mkdir()
    (tmp_path / "helpers" / "__init__.py").write_text("")
    (tmp_path / "helpers" / "gains.py").write_text("import math\n\nK = 2.0\n")
    (tmp_path / "unrelated.py").write_text("X = 1\n")
    (tmp_path / "prov_laws.py").write_text(
        textwrap.dedent("""
        from dataclasses import dataclass
        import prescribed as ps
        from helpers.gains import K

        @ps.law
        @dataclass(frozen=True)
        class Gain:
            kp: float = K

            @staticmethod
            def torque(t, x, ref, p, memory, tau):
                for i in range(3):
                    tau[i] = -p.kp * (x[i] - ref[i])
    """)
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    for name in ("prov_laws", "helpers", "helpers.gains"):
        monkeypatch.delitem(sys.modules, name, raising=False)
    module = importlib.import_module("prov_laws")
    return tmp_path, module.Gain


def test_a_block_reaches_its_module_and_the_helpers_it_imports(user_package):
    root, law = user_package
    files = {p.relative_to(root).as_posix() for p in block_files([law()])}
    assert files == {"prov_laws.py", "helpers/__init__.py", "helpers/gains.py"}
    # the package's own blocks are covered by the hash of its sources
    assert block_files([ps.Sinusoid, ps.CONTROLLERS["paper-ppt"]]) == []


def test_an_edited_helper_is_named_and_changes_the_compile_key(user_package):
    root, law = user_package
    before = provenance([law()], roots=[root], backend="auto")
    key = closure_digest(law)
    (root / "unrelated.py").write_text("X = 2\n")  # not reached: nothing changes
    assert changed(before, provenance([law()], roots=[root], backend="auto")) is None
    assert closure_digest(law) == key
    (root / "helpers" / "gains.py").write_text("import math\n\nK = 8.0\n")
    assert (
        changed(before, provenance([law()], roots=[root], backend="auto"))
        == "helpers/gains.py changed"
    )
    assert closure_digest(law) != key
    assert (
        changed(before, provenance([law()], roots=[root], backend="numba"))
        == "backend changed (auto → numba)"
    )


def test_a_data_file_is_recorded_and_its_edit_named(tmp_path):
    csv = tmp_path / "points.csv"
    csv.write_text("t,phi,theta,psi\n0,0,0,0\n1,0.1,0,0\n")
    before = provenance(files=[csv], roots=[tmp_path])
    assert {"prescribed", "prescribed sources", "numba", "numpy", "points.csv"} <= set(before)
    csv.write_text("t,phi,theta,psi\n0,0,0,0\n1,0.2,0,0\n")
    assert changed(before, provenance(files=[csv], roots=[tmp_path])) == "points.csv changed"
    csv.unlink()
    assert changed(before, provenance(files=[csv], roots=[tmp_path])) == "points.csv is missing"


def test_numba_cache_dir_moves_the_cache_but_keeps_the_package_hash(tmp_path):
    import os
    import subprocess

    from prescribed._jit import source_digest

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path)}
    code = (
        "import numba, prescribed._jit as j; print(j.cache_folder()); print(numba.config.CACHE_DIR)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code],
        env=env,
        capture_output=True,
        text=True,
        check=True,
        timeout=120,
    ).stdout.split()
    assert out == [str(tmp_path / f"numba-{source_digest()}")] * 2


def test_the_lane_target_is_recorded_but_a_resume_on_another_cpu_is_not_refused():
    here = provenance(lanes="8 runs per block, avx2, cc (GCC) 12.2.0")
    there = {**here, "lanes": "8 runs per block, avx512f, cc (GCC) 12.2.0"}
    assert here["lanes"].startswith("8 runs per block")
    assert changed(here, there) is None
    assert changed(here, {**there, "numba": "0.1"}) == f"numba changed ({here['numba']} → 0.1)"


@pytest.mark.parametrize(
    ("flags", "named"),
    [
        ({"sse2", "avx", "avx2", "fma"}, "avx2"),
        ({"sse2", "avx", "avx2", "avx512f"}, "avx512f"),
        ({"sse2"}, "sse2"),
        ({"asimd", "fp"}, "asimd"),
    ],
)
def test_the_lane_target_names_the_widest_vector_extension(monkeypatch, flags, named):
    from prescribed.sim.backends import lanes

    monkeypatch.setattr(lanes, "_cpu_flags", lambda: flags)
    monkeypatch.setattr(lanes, "compiler", lambda: sys.executable)  # answers --version
    lanes.lane_target.cache_clear()
    try:
        target = lanes.lane_target()
    finally:
        lanes.lane_target.cache_clear()
    assert target.startswith(f"{lanes.WIDTH} runs per block, {named}, ")


def test_without_a_compiler_the_lane_target_says_where_batches_run(monkeypatch):
    from prescribed.sim.backends import lanes

    monkeypatch.setattr(lanes, "compiler", lambda: None)
    lanes.lane_target.cache_clear()
    try:
        assert lanes.lane_target() == "no C compiler: batches run on the numba kernel"
    finally:
        lanes.lane_target.cache_clear()
