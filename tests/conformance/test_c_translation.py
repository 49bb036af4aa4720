"""The C of the export and of the lanes computes what the law's Python (its numba entry)
computes, construct by construct, or the translation refuses in one line naming the file,
the line and the construct."""

import importlib
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import prescribed as ps
from prescribed.control.law import compiled_law
from prescribed.export import ExportError, export_law
from prescribed.export.agreement import check_inputs, describe_difference, numba_steps
from prescribed.export.build import build, compiler
from prescribed.scenario import load_scenario, packaged_scenario
from prescribed.sim.backends.lanes import _key, _library, lane_steps, lane_support
from prescribed.sim.simulate import pack
from prescribed.testing import sample_driver
from tests.requirements import require
from tests.support import semantics_laws


@pytest.fixture(autouse=True)
def _needs_a_compiler():
    require(compiler() is not None, "no C compiler (cc or $CC) is installed: apt-get install gcc")


LAWS = [
    "IntWidened",
    "OrOperand",
    "NegativeIndex",
    "LoopVariable",
    "GeneratedName",
    "NegativeRange",
    "CNames",
    "KnownBranches",
]
LANES = ps.FixedStep(record_every=0, backend="lanes")


def _inputs(seed=3):
    return check_inputs(np.random.default_rng(seed), segments=12, steps=5, deadline=6.0)


def exported_steps(law, t, x, ref, folder: Path, real="double"):
    """τ and memory after each call of the exported C of ``law``, memory carried."""
    import ctypes

    exported = export_law(law, type(law).__name__)
    exported.write(folder)
    m = compiled_law(law).memory_size
    (folder / "driver.c").write_text(sample_driver(exported.prefix, m))
    lib = ctypes.CDLL(
        str(
            build(
                [folder / f"{exported.prefix}.c", folder / "driver.c"],
                folder / f"samples_{real}.so",
                real=real,
            )
        )
    )
    tau, memory = np.zeros((len(t), 3)), np.zeros((len(t), max(m, 1)))
    lib.pr_samples.argtypes = [ctypes.c_long, *(ctypes.c_void_p,) * 5]
    lib.pr_samples(
        len(t),
        *(np.ascontiguousarray(a).ctypes.data for a in (t, x, ref)),
        tau.ctypes.data,
        memory.ctypes.data,
    )
    return np.column_stack([tau, memory[:, :m]])


def lanes_batch(law, runs=3):
    sc = load_scenario(packaged_scenario("paper-ts6-accel"))
    return pack(
        sc.plant,
        law,
        sc.reference,
        sc.disturbance,
        np.tile(sc.initial, (runs, 1)),
        ps.MetricSpec(deadline=6.0),
    )


def lanes_steps(law, t, x, ref, every):
    batch = lanes_batch(law)
    return lane_steps(
        _library(*_key(batch, LANES)), batch.law, batch.inputs.law[0], t, x, ref, every
    )


@pytest.mark.parametrize("name", LAWS)
def test_the_exported_c_computes_what_python_computes(name, tmp_path):
    law = getattr(semantics_laws, name)()
    t, x, ref = _inputs()
    expected = numba_steps(compiled_law(law), compiled_law(law).layout.row(law), t, x, ref, len(t))
    for real in ("double", "float"):
        got = exported_steps(law, t, x, ref, tmp_path, real)
        if real == "double":
            assert describe_difference(got, expected, t) is None, name
    program = build(
        [tmp_path / "main.c", tmp_path / f"{name.lower()}.c"], tmp_path / "main", shared=False
    )  # the example includes <stdio.h> (EOF, NULL, stdin)
    assert program.exists()


@pytest.mark.parametrize("name", LAWS)
def test_the_lanes_compute_what_python_computes(name):
    law = getattr(semantics_laws, name)()
    t, x, ref = _inputs()
    made = compiled_law(law)
    expected = numba_steps(made, made.layout.row(law), t, x, ref, 5)
    assert describe_difference(lanes_steps(law, t, x, ref, 5), expected, t) is None, name
    assert lane_support(lanes_batch(law), LANES) is None


def _module(tmp_path, monkeypatch, name, body):
    (tmp_path / f"{name}.py").write_text(textwrap.dedent(body))
    monkeypatch.syspath_prepend(str(tmp_path))
    sys.modules.pop(name, None)
    return importlib.import_module(name)


def test_a_power_python_makes_complex_is_refused_in_one_line(tmp_path, monkeypatch):
    module = _module(
        tmp_path,
        monkeypatch,
        "semantics_complex_power",
        """
        from dataclasses import dataclass
        import prescribed as ps

        @ps.law
        @dataclass(frozen=True)
        class CubeRoot:
            @staticmethod
            def torque(t, x, ref, p, memory, tau):
                c = (-8.0) ** (1.0 / 3.0)
                for i in range(3):
                    tau[i] = -c * (x[i] - ref[i])
        """,
    )
    with pytest.raises(ExportError) as info:
        export_law(module.CubeRoot(), "semantics_complex_power:CubeRoot")
    message = str(info.value)
    assert len(message.splitlines()) == 1
    assert message.startswith("cannot export CubeRoot: ")
    assert "semantics_complex_power.py:10: " in message and "complex" in message


def test_a_lane_translation_that_disagrees_runs_the_batch_on_numba_and_says_why(monkeypatch):
    """The check before a batch: were ``p.kp or 1.0`` written ``p->kp || 1.0`` again, the
    batch would run on the numba kernel, with one line naming the law and the difference."""
    from prescribed.export.c_types import BOOL_T, Val
    from prescribed.export.expressions import ExpressionMixin
    from prescribed.sim.backends import lanes as lane_backend
    from prescribed.sim.simulate import backend_for, run_packed

    def as_c(self, node, values):  # C's || and &&: 1 or 0, not an operand
        joiner = " || " if type(node.op).__name__ == "Or" else " && "
        return Val(BOOL_T, f"({joiner.join(v.c for v in values)})")

    monkeypatch.setattr(ExpressionMixin, "operand_boolop", as_c)
    monkeypatch.setattr(lane_backend, "_VERDICTS", {})
    lane_backend._library.cache_clear()
    try:
        batch = lanes_batch(semantics_laws.OrOperand())
        with pytest.warns(lane_backend.LaneFallbackWarning) as caught:
            assert backend_for(batch, ps.FixedStep(record_every=0))[0] == "numba"
        message = str(caught[0].message)
        assert len(message.splitlines()) == 1
        assert "translation of OrOperand disagrees with its numba entry" in message
        assert "worst difference" in message and "numba kernel" in message
        with pytest.raises(ValueError, match="OrOperand"):
            backend_for(batch, LANES)
        auto = run_packed(batch, 0.2, ps.FixedStep(record_every=0))
        numba = run_packed(batch, 0.2, ps.FixedStep(record_every=0, backend="numba"))
        np.testing.assert_array_equal(auto.metrics, numba.metrics)
    finally:
        lane_backend._library.cache_clear()


def test_check_law_holds_the_lane_translation_against_numba(monkeypatch):
    from prescribed.export.c_types import BOOL_T, Val
    from prescribed.export.expressions import ExpressionMixin
    from prescribed.sim.backends import lanes as lane_backend
    from prescribed.testing import LawCheckError, check_law

    law = semantics_laws.OrGain()
    check_law(law, samples=8, duration=0.5)

    def as_c(self, node, values):
        return Val(BOOL_T, f"({' || '.join(v.c for v in values)})")

    monkeypatch.setattr(ExpressionMixin, "operand_boolop", as_c)
    lane_backend._library.cache_clear()
    try:
        with pytest.raises(
            LawCheckError,
            match="lanes agree with numba: the lanes' translation of OrGain disagrees",
        ) as info:
            with pytest.warns(lane_backend.LaneFallbackWarning):  # its closed-loop run
                check_law(law, samples=8, duration=0.5)
        assert info.value.prop == "lanes agree with numba"
    finally:
        lane_backend._library.cache_clear()


REFUSED = """
from dataclasses import dataclass

from numba import njit

import prescribed as ps


@njit
def bump(memory):
    memory[0] += 1.0
    return memory[0]


@ps.law(memory_size=1)
@dataclass(frozen=True)
class TwiceOr:
    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        g = bump(memory) or 1.0
        for i in range(3):
            tau[i] = -g * (x[i] - ref[i])


@ps.law(memory_size=1)
@dataclass(frozen=True)
class TwiceChain:
    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -(x[i] - ref[i]) if 0.0 < bump(memory) < 5.0 else 0.0


@ps.law
@dataclass(frozen=True)
class PastTheEnd:
    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = -(x[i + 6] - ref[i])


import numpy as np


@ps.law
@dataclass(frozen=True)
class BoolTanh:
    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = np.tanh(x[i] > 0.0) - x[i]


@ps.law
@dataclass(frozen=True)
class IntegerFmod:
    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(3):
            tau[i] = np.fmod(i - 7, 3) - x[i]
"""


@pytest.mark.parametrize(
    ("name", "line", "what"),
    [
        ("TwiceOr", 20, "a call of a function as an operand of and / or"),
        ("TwiceChain", 31, "a call of a function inside a chained comparison"),
        ("PastTheEnd", 40, "an index from 6 to 8 into an axis of length 6"),
        ("BoolTanh", 52, "numpy.tanh of a boolean (NumPy computes it in reduced precision"),
        ("IntegerFmod", 61, "numpy.fmod of an integer (write it with reals"),
    ],
)
def test_what_c_would_evaluate_otherwise_is_refused_in_one_line(
    name, line, what, tmp_path, monkeypatch
):
    module = _module(tmp_path, monkeypatch, "semantics_refused", REFUSED)
    with pytest.raises(ExportError) as info:
        export_law(getattr(module, name)(), f"semantics_refused:{name}")
    message = str(info.value)
    assert len(message.splitlines()) == 1
    assert message.startswith(f"cannot export {name}: ")
    assert f"semantics_refused.py:{line}: {what}" in message
