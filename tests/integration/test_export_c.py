"""The exported C is the simulated law: compiled with the system compiler, compared sample by
sample with the law's compiled entry point, and in closed loop with ``simulate``.

Needs a C compiler (``cc`` or ``$CC``): skipped without one, except under CI (env ``CI``),
where a missing compiler fails.
"""

import ctypes
import subprocess
import textwrap

import numpy as np
import pytest

from prescribed.cli import main
from prescribed.control.law import ENTRY_TYPE, compiled_law, deadline_of
from prescribed.control.registry import BUILTIN, kind_of, law_class
from prescribed.export import ExportError, export_law
from prescribed.export.build import build, compiler
from prescribed.export.closed_loop import loop_source
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.testing import sample_driver
from tests.requirements import require

#: Every built-in kind (discovered, so new laws are checked too) and two observed laws.
KINDS = [*BUILTIN, "backstepping+eso", "smc+ndo"]
SAMPLES = 10_000
MARGIN = 0.01  # the plant's default gimbal margin, rad


@pytest.fixture(scope="module")
def cc():
    found = compiler()
    require(
        found is not None,
        "no C compiler (cc or $CC) is installed, so the exported C is "
        "not checked: apt-get install gcc",
    )
    return found


def _samples(law, rng, n=SAMPLES):
    """Random states, references and times: both sides of ts, near ts and |θ| near π/2 − margin."""
    ts = deadline_of(law) or 6.0
    attitude = rng.uniform([-1.0, -1.2, -1.0], [1.0, 1.2, 1.0], (n, 3))
    near = rng.random(n) < 0.2
    attitude[near, 1] = rng.choice([-1.0, 1.0], near.sum()) * (
        np.pi / 2 - MARGIN - rng.uniform(0.0, 0.05, near.sum())
    )
    x = np.column_stack([attitude, rng.uniform(-2.0, 2.0, (n, 3))])
    ref = np.column_stack([rng.uniform(-0.5, 0.5, (n, 3)), rng.uniform(-1.0, 1.0, (n, 6))])
    t = np.where(rng.random(n) < 0.5, rng.uniform(0.0, ts, n), rng.uniform(ts, ts + 10.0, n))
    close = rng.random(n) < 0.1
    t[close] = ts + rng.uniform(-1e-3, 1e-3, close.sum())
    return t, x, ref


def _python(law, t, x, ref):
    """τ and memory after each call of the law's compiled entry point, memory carried."""
    made = compiled_law(law)
    entry, row, m = ENTRY_TYPE(made.address), made.layout.row(law), made.memory_size
    memory = np.zeros(max(m, 1))
    xb, rb, tb = np.zeros(6), np.zeros(9), np.zeros(3)
    taus, memories = np.zeros((len(t), 3)), np.zeros((len(t), m))
    pointer = ctypes.c_void_p
    for k in range(len(t)):
        xb[:], rb[:] = x[k], ref[k]
        entry(
            float(t[k]),
            pointer(xb.ctypes.data),
            pointer(rb.ctypes.data),
            pointer(row.ctypes.data),
            pointer(memory.ctypes.data),
            pointer(tb.ctypes.data),
        )
        taus[k], memories[k] = tb, memory[:m]
    return taus, memories


def _c(folder, exported, m, real, t, x, ref):
    (folder / "driver.c").write_text(sample_driver(exported.prefix, m))
    lib = build(
        [folder / f"{exported.prefix}.c", folder / "driver.c"],
        folder / f"samples_{real}.so",
        real=real,
    )
    so = ctypes.CDLL(str(lib))
    so.pr_samples.argtypes = [ctypes.c_long, *(ctypes.c_void_p,) * 5]
    taus, memories = np.zeros((len(t), 3)), np.zeros((len(t), max(m, 1)))
    so.pr_samples(
        len(t),
        *(np.ascontiguousarray(a).ctypes.data for a in (t, x, ref)),
        taus.ctypes.data,
        memories.ctypes.data,
    )
    return taus, memories[:, :m]


def _errors(c, py):
    """(largest absolute error, largest error relative to the sample's largest |entry|), and
    whether every entry is within 1e-12 relative or 1e-14 absolute. Equal non-finite values
    (overflow of the law itself, far from the domain) count as equal."""
    if py.size == 0:
        return 0.0, 0.0, True
    same = (c == py) | (np.isnan(c) & np.isnan(py))
    with np.errstate(invalid="ignore"):
        diff = np.where(same, 0.0, np.abs(c - py))
    scale = np.abs(np.where(np.isfinite(py), py, 0.0)).max(axis=1, keepdims=True)
    ok = (diff <= 1e-14) | (diff <= 1e-12 * scale)
    rel = np.where(diff == 0, 0.0, diff / np.maximum(scale, 1e-300))
    return float(diff.max()), float(rel.max()), bool(ok.all())


@pytest.mark.parametrize("kind", KINDS)
def test_exported_law_equals_the_simulated_law(kind, cc, tmp_path):
    law = law_class(kind)()
    t, x, ref = _samples(law, np.random.default_rng(20260101))
    py_tau, py_memory = _python(law, t, x, ref)
    exported = export_law(law, kind)
    exported.write(tmp_path)
    m = compiled_law(law).memory_size
    c_tau, c_memory = _c(tmp_path, exported, m, "double", t, x, ref)
    tau_abs, tau_rel, tau_ok = _errors(c_tau, py_tau)
    mem_abs, mem_rel, mem_ok = _errors(c_memory, py_memory)
    assert tau_ok, f"{kind}: τ differs by {tau_abs:.3g} ({tau_rel:.3g} relative)"
    assert mem_ok, f"{kind}: memory differs by {mem_abs:.3g} ({mem_rel:.3g} relative)"
    f_tau, _ = _c(tmp_path, exported, m, "float", t, x, ref)
    usable = np.all(np.isfinite(py_tau) & (np.abs(py_tau) < 1e30), axis=1)
    _, float_rel, _ = _errors(f_tau[usable], py_tau[usable])
    print(
        f"{kind}: double τ rel {tau_rel:.2e} (abs {tau_abs:.2e}), memory rel {mem_rel:.2e}; "
        f"float τ worst rel {float_rel:.2e} on {usable.sum()} samples"
    )


def test_exported_paper_law_in_a_c_loop_reproduces_simulate(cc, tmp_path):
    scenario = load_scenario(packaged_scenario("paper-ts6-accel"))
    result = scenario.simulate()
    exported = export_law(scenario.controller, kind_of(scenario.controller))
    exported.write(tmp_path)
    (tmp_path / "loop.c").write_text(loop_source(exported.prefix, scenario))
    so = ctypes.CDLL(
        str(build([tmp_path / f"{exported.prefix}.c", tmp_path / "loop.c"], tmp_path / "loop.so"))
    )
    so.pr_run.restype = ctypes.c_long
    so.pr_run.argtypes = [
        ctypes.c_void_p,
        ctypes.c_void_p,
        ctypes.c_double,
        ctypes.c_long,
        ctypes.c_double,
        ctypes.c_void_p,
        ctypes.c_void_p,
    ]
    steps = 30_000
    record, peak = np.zeros((steps + 1, 9)), ctypes.c_double()
    params = ctypes.addressof(ctypes.c_char.in_dll(so, f"{exported.prefix}_defaults"))
    x0 = np.ascontiguousarray(scenario.initial, dtype=float).ravel()
    done = so.pr_run(
        params, x0.ctypes.data, 1e-3, steps, 6.0, record.ctypes.data, ctypes.byref(peak)
    )
    assert done == steps and result.statuses()[0].label == "ok"
    assert np.abs(record[:, :6] - result.state[0]).max() <= 1e-9
    assert np.abs(record[:, 6:] - result.torque[0]).max() <= 1e-9
    assert peak.value == pytest.approx(result.metrics_of(0)["error_after_ts"], rel=1e-9)


def test_cli_writes_a_library_whose_example_builds_and_runs(cc, tmp_path, capsys):
    out = tmp_path / "lib"
    assert main(["export", "c", str(packaged_scenario("paper-ts6-accel")), "--out", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir() if not p.name.startswith(".")) == [
        "README.md",
        "main.c",
        "paper_ppt.c",
        "paper_ppt.h",
    ]
    header = (out / "paper_ppt.h").read_text()
    assert "} paper_ppt_params;" in header
    assert "extern const paper_ppt_params paper_ppt_defaults;" in header
    for real in ("double", "float"):
        program = build(
            [out / "main.c", out / "paper_ppt.c"],
            tmp_path / f"main_{real}",
            real=real,
            shared=False,
        )
        done = subprocess.run([str(program)], capture_output=True, text=True)
        assert done.returncode == 0 and done.stdout.count("tau = (") == 3


def test_cli_options_override_the_defaults(cc, tmp_path):
    out = tmp_path / "smc"
    assert (
        main(["export", "c", "--controller", "smc", "lam=4.0", "boundary=tanh", "--out", str(out)])
        == 0
    )
    source = (out / "smc.c").read_text()
    assert ".lam = PR_C(4.0)," in source and ".boundary = 1," in source


def test_cli_names_the_field_of_a_bad_option(tmp_path, capsys):
    assert main(["export", "c", "--controller", "smc", "lam=x", "--out", str(tmp_path)]) == 2
    assert "controller.lam: must be a number" in capsys.readouterr().err


def test_a_construct_outside_the_subset_is_named_with_its_file_and_line(
    tmp_path, capsys, monkeypatch
):
    (tmp_path / "export_bad_law.py").write_text(
        textwrap.dedent("""
        from dataclasses import dataclass
        import prescribed as ps

        @ps.law
        @dataclass(frozen=True)
        class Listy:
            kp: float = 2.0

            @staticmethod
            def torque(t, x, ref, p, memory, tau):
                gains = [p.kp, p.kp, p.kp]
                for i in range(3):
                    tau[i] = -gains[i] * (x[i] - ref[i])
        """)
    )
    monkeypatch.chdir(tmp_path)
    code = main(
        ["export", "c", "--controller", "export_bad_law:Listy", "--out", str(tmp_path / "out")]
    )
    err = capsys.readouterr().err.strip()
    assert code == 2 and len(err.splitlines()) == 1
    assert err.endswith(f"cannot export Listy: {tmp_path / 'export_bad_law.py'}:12: a list")
    with pytest.raises(ExportError, match=r"export_bad_law\.py:12"):
        export_law(law_class("export_bad_law:Listy")(), "export_bad_law:Listy")


REBINDING_LAW = """
from dataclasses import dataclass

from numba import njit

import prescribed as ps


@njit
def _one_sided(error, side):
    if side > 0.0:  # the argument is rebound in one branch, read as given in the others
        error = min(error, 0.0)
    elif side < 0.0:
        error = max(error, 0.0)
    return error


@njit
def _lead(pair, swap):
    if swap:
        pair = (pair[1], pair[0])
    return pair[0] - 0.5 * pair[1]


@ps.law(memory_size=1)
@dataclass(frozen=True)
class Rebinding:
    kp: float = 2.0

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -p.kp * _one_sided(x[i] - ref[i], x[3 + i] - ref[3 + i])
        tau[0] += _lead((x[3], x[4]), x[5] > 0.0)
        if t > 3.0:
            t = t - 3.0
        memory[0] = t
"""


def test_a_parameter_rebound_in_one_branch_keeps_its_argument_in_the_others(
    cc, tmp_path, monkeypatch
):
    (tmp_path / "export_rebinding_law.py").write_text(REBINDING_LAW)
    monkeypatch.chdir(tmp_path)
    kind = "export_rebinding_law:Rebinding"
    law = law_class(kind)()
    t, x, ref = _samples(law, np.random.default_rng(7), n=2_000)
    py_tau, py_memory = _python(law, t, x, ref)
    exported = export_law(law, kind)
    exported.write(tmp_path)
    c_tau, c_memory = _c(tmp_path, exported, 1, "double", t, x, ref)
    assert _errors(c_tau, py_tau)[2] and _errors(c_memory, py_memory)[2]


def test_an_array_parameter_rebound_is_refused_with_its_file_and_line(tmp_path, monkeypatch):
    (tmp_path / "export_rebound_array_law.py").write_text(
        textwrap.dedent("""
        from dataclasses import dataclass

        from numba import njit

        import prescribed as ps


        @njit
        def _first(a, b, use_b):
            if use_b:
                a = b
            return a[0]


        @ps.law
        @dataclass(frozen=True)
        class Rebound:
            @staticmethod
            def torque(t, x, ref, p, memory, tau):
                tau[0] = _first(x, ref, t > 1.0)
        """)
    )
    monkeypatch.chdir(tmp_path)
    kind = "export_rebound_array_law:Rebound"
    with pytest.raises(
        ExportError,
        match=r"export_rebound_array_law\.py:12: an assignment to "
        r"the parameter a, a 1-d array$",
    ):
        export_law(law_class(kind)(), kind)
