"""Compiled entry points: a user's block compiles at once, a built-in one on first use."""

import ctypes
import subprocess
import sys
from dataclasses import dataclass

import numpy as np
import pytest

import prescribed as ps
from prescribed._compile import CompiledBlock
from prescribed.control.law import ENTRY_TYPE, compiled_law
from prescribed.control.layout import layout_of


@ps.law
@dataclass(frozen=True)
class PastTau:
    """Writes one torque too many."""

    @staticmethod
    def torque(t, x, ref, p, memory, tau):
        for i in range(4):
            tau[i] = 1.0


def test_a_law_writing_past_tau_is_refused_before_any_run():
    with pytest.raises(TypeError, match=r"PastTau.torque writes outside tau\[0:3\]"):
        compiled_law(PastTau())


def test_a_law_writing_past_its_memory_is_told_to_declare_it():
    @ps.law(memory_size=1)
    @dataclass(frozen=True)
    class PastMemory:
        @staticmethod
        def torque(t, x, ref, p, memory, tau):
            memory[1] = 2.0
            tau[0] = 0.0

    with pytest.raises(TypeError, match="outside its memory of 1 floats: declare memory_size"):
        compiled_law(PastMemory())


class _Entry:
    address = 1234


def test_a_failed_check_leaves_the_block_unloaded_and_the_next_use_checks_again():
    verdicts = [ValueError("bad"), None]

    def check(block):
        assert block.address == 1234  # the entry point is readable inside the check
        verdict = verdicts.pop(0)
        if verdict is not None:
            raise verdict

    obj = ps.Backstepping()
    block = CompiledBlock(type(obj), "torque", layout_of(obj), False, loader=_Entry, check=check)
    assert not block.loaded
    with pytest.raises(ValueError, match="bad"):
        block.address  # noqa: B018
    assert not block.loaded and block.keep is None
    assert block.address == 1234 and block.loaded and isinstance(block.keep, _Entry)
    assert verdicts == []


_LAZY = """
import numpy as np
import prescribed as ps
from prescribed.control.law import compiled_law
from prescribed.scenario import load_scenario
from prescribed.sim.metrics import MetricSpec
from prescribed.sim.simulate import backend_for, pack
from prescribed.scenario import packaged_scenario

sc = load_scenario(packaged_scenario("paper-ts6-accel"))
block = compiled_law(sc.controller)
assert not block.loaded, "parsing loaded the built-in law"
method = ps.FixedStep(record_every=0)
initial = np.tile(sc.initial, (3, 1))
batch = pack(sc.plant, sc.controller, sc.reference, sc.disturbance, initial, MetricSpec())
backend = backend_for(batch, method)[0]
# choosing the lanes holds the law's translation against its numba entry, which loads it
assert block.loaded == (backend == "lanes"), backend
res = sc.simulate(initial=initial, method=method)
assert block.loaded, backend
kernel = sc.simulate(initial=initial, method=ps.FixedStep(record_every=0, backend="numba"))
assert block.loaded and block.address != 0
assert np.allclose(res.metrics_frame()["error_at_ts"], kernel.metrics_frame()["error_at_ts"],
                   rtol=1e-9)
print(backend)
"""


def test_a_built_in_law_loads_only_when_the_kernel_or_the_lanes_check_needs_it():
    done = subprocess.run([sys.executable, "-c", _LAZY], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr[-2000:]
    assert done.stdout.strip() in ("lanes", "numba")


def test_a_loaded_law_gives_the_torque_of_its_python_function():
    law = ps.Backstepping()
    block = compiled_law(law)
    x = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2])
    ref = np.zeros(9)
    tau = np.zeros(3)
    record = block.layout.record(law)
    ENTRY_TYPE(block.address)(
        0.0, *(ctypes.c_void_p(a.ctypes.data) for a in (x, ref, record, np.zeros(1), tau))
    )
    expected = np.zeros(3)
    type(law).torque(0.0, x, ref, record.view(np.recarray)[0], np.zeros(1), expected)
    assert np.allclose(tau, expected, rtol=1e-12, atol=1e-12) and np.any(tau != 0)


def test_a_user_law_with_an_observer_attached_is_checked_at_once():
    observed = ps.with_observer(PastTau)
    assert observed.__module__.startswith("prescribed.")  # made by the package, from a user's law
    with pytest.raises(TypeError, match="writes outside tau"):
        compiled_law(observed())


def test_the_check_reads_the_address_it_checks_and_is_run_once():
    calls = []
    obj = ps.Backstepping()
    block = CompiledBlock(
        type(obj),
        "torque",
        layout_of(obj),
        False,
        loader=_Entry,
        check=lambda b: calls.append(b.address),
    )
    assert [block.address, block.address] == [1234, 1234]
    assert calls == [1234]
