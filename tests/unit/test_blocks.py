"""The block protocol: a new kind of block is a declaration; the cache key is the code reached."""

import ctypes
import os
import time
from dataclasses import dataclass

import numba
import numpy as np
import pytest

from prescribed.blocks import cache
from prescribed.blocks.digest import code_digest
from prescribed.blocks.entry import MEMORY, RECORD
from prescribed.blocks.spec import BlockSpec, Protocol
from prescribed.control.law import ENTRY_TYPE, LAW, call_law
from prescribed.model.reference_protocol import REFERENCE, call_reference

#: A kind of block the package does not have: a wind field w(t, x) with a gust memory.
WIND = Protocol(
    "wind",
    "velocity",
    (("x", 6), ("p", RECORD), ("memory", MEMORY), ("out", 3)),
    outputs=("out",),
    status=True,
    boundscheck=True,
)


def wind(cls=None, *, compiled=True):
    def register(target):
        return WIND.register(target, BlockSpec(memory_size=1, compiled=compiled))

    return register if cls is None else register(cls)


def _shear(t, x, p, memory, out):
    """A linear shear, out = (gain·x₀ + memory₀·t, 0, −gain·x₁) m/s; memory counts calls."""
    memory[0] += 1.0
    out[0] = p.gain * x[0] + memory[0] * t
    out[1] = 0.0
    out[2] = -p.gain * x[1]


@wind
@dataclass(frozen=True)
class Shear:
    gain: float = 2.0
    velocity = staticmethod(_shear)


@wind(compiled=False)
@dataclass(frozen=True)
class PythonShear:
    gain: float = 2.0
    velocity = staticmethod(_shear)


def _expected(gain, t, x, calls):
    return np.array([gain * x[0] + calls * t, 0.0, -gain * x[1]])


@pytest.mark.parametrize("cls", [Shear, PythonShear])
def test_a_new_kind_of_block_is_called_through_its_entry_point(cls):
    block = cls(gain=1.5)
    made = WIND.compile(block)
    assert made.python == (cls is PythonShear)
    x, memory, out = np.array([0.4, -0.2, 0.0, 0.0, 0.0, 0.0]), np.zeros(1), np.zeros(3)
    row = made.layout.row(block)
    for calls in (1, 2):
        status = WIND.entry_type(made.address)(
            0.5, *(ctypes.c_void_p(a.ctypes.data) for a in (x, row, memory, out))
        )
        assert status == 0
        np.testing.assert_allclose(out, _expected(1.5, 0.5, x, calls), rtol=0, atol=1e-15)


def test_a_new_kind_of_block_is_called_from_compiled_code_by_address():
    block = Shear(gain=3.0)
    made = WIND.compile(block)
    call = WIND.call

    @numba.njit
    def twice(address, t, x, p, memory, out):
        first = call(address, t, x, p, memory, out)
        return first + call(address, t, x, p, memory, out)

    x, memory, out = np.array([0.1, 0.3, 0.0, 0.0, 0.0, 0.0]), np.zeros(1), np.zeros(3)
    assert twice(made.address, 0.25, x, made.layout.row(block), memory, out) == 0
    assert memory[0] == 2.0
    np.testing.assert_allclose(out, _expected(3.0, 0.25, x, 2), rtol=0, atol=1e-15)


def test_the_kinds_are_declarations_on_one_protocol():
    assert LAW.entry_type is ENTRY_TYPE and LAW.call is call_law
    assert REFERENCE.call is call_reference
    assert [n for n, _ in LAW.arguments] == ["x", "ref", "p", "memory", "tau"]
    assert not REFERENCE.status and LAW.status


def test_a_class_off_the_protocol_is_refused_with_its_signature():
    with pytest.raises(TypeError, match="needs a frozen dataclass"):

        @wind
        @dataclass
        class Loose:
            velocity = staticmethod(_shear)

    with pytest.raises(TypeError, match=r"must take \(t, x, p, memory, out\), got 2"):

        @wind
        @dataclass(frozen=True)
        class Short:
            @staticmethod
            def velocity(t, x):
                pass


def _functions(helper_body: str, extra: str = ""):
    """``outer`` calling ``helper`` (and a constant) from a namespace of their own."""
    namespace: dict = {"numba": numba}
    exec(
        f"GAIN = 2.0\n{extra}\n@numba.njit\ndef helper(k):\n    {helper_body}\n\n"
        "def outer(x):\n    return helper(x) * GAIN\n",
        namespace,
    )
    return namespace


def test_the_code_digest_follows_the_calls_and_constants_and_nothing_else():
    base = code_digest(_functions("return 2.0 * k")["outer"])
    assert code_digest(_functions("return 2.0 * k")["outer"]) == base
    assert code_digest(_functions("return 3.0 * k")["outer"]) != base  # an edited helper
    changed = _functions("return 2.0 * k")
    changed["GAIN"] = 2.5  # a constant frozen into the machine code
    assert code_digest(changed["outer"]) != base
    unrelated = _functions("return 2.0 * k", extra="def other():\n    return 1\n")
    assert code_digest(unrelated["outer"]) == base  # a function it does not call


def test_the_code_digest_follows_a_closure():
    def make(scale):
        def inner(x):
            return scale * x

        return inner

    assert code_digest(make(2.0)) == code_digest(make(2.0)) != code_digest(make(3.0))


def _fake_entries(folder, count, now):
    """``count`` entry points with Numba files, used one minute apart (the last most recently)."""
    entries, numba_files = folder / "entries", folder / "entries_0123"
    entries.mkdir(parents=True)
    numba_files.mkdir()
    names = []
    for i in range(count):
        name = cache.entry_name(f"{i:024x}")
        names.append(name)
        (entries / f"{name}.py").write_text("")
        used = entries / f"{name}.used"
        used.write_text("")
        os.utime(used, (now - 60 * (count - i), now - 60 * (count - i)))
        (numba_files / f"{name}.entry-12.py311.nbi").write_text("")
        (numba_files / f"{name}.entry-12.py311.nbc").write_text("")
    return names


def test_eviction_keeps_the_most_recently_used_entries_under_the_cap(tmp_path, monkeypatch):
    monkeypatch.setattr(cache, "cache_folder", lambda: tmp_path)
    monkeypatch.setattr(cache, "MAX_ENTRIES", 3)
    now = time.time()
    names = _fake_entries(tmp_path, 8, now)
    dropped = cache.evict(now)
    assert sorted(dropped) == sorted(names[:5])
    kept = sorted(p.stem for p in (tmp_path / "entries").glob("*.py"))
    assert kept == sorted(names[5:])
    left = {p.name.split(".")[0] for p in (tmp_path / "entries_0123").iterdir()}
    assert left == set(names[5:])


def test_eviction_drops_entries_unused_for_longer_than_the_age_cap(tmp_path, monkeypatch):
    monkeypatch.setattr(cache, "cache_folder", lambda: tmp_path)
    monkeypatch.setattr(cache, "MAX_AGE_DAYS", 1.0)
    now = time.time()
    names = _fake_entries(tmp_path, 4, now)
    assert sorted(cache.evict(now + 86400 - 150)) == names[:2]  # used more than a day before
    assert len(list((tmp_path / "entries").glob("*.py"))) == 2
