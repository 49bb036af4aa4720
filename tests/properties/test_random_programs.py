"""Random programs inside the translated subset: the exported C and the lanes compute what
Numba does.

Each example is a law whose ``torque`` is a short random sequence of statements
(assignments, augmented assignments, ``if``/``else``, ``for`` loops over ranges that may
start below zero, writes into ``tau``) over random expressions (arithmetic on integers,
reals and booleans mixed, comparisons, ``and``/``or``, conditional expressions,
``min``/``max``/``abs``, negative indices), all inside the translated subset: the exported
C, and the lanes' profile of the same translation, compute in double what the law's numba
entry computes on random states.
"""

import importlib
import itertools
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, reject, settings
from hypothesis import strategies as st

from prescribed.control.law import compiled_law
from prescribed.export.agreement import check_inputs, describe_difference, numba_steps
from prescribed.export.build import compiler
from tests.conformance.test_c_translation import exported_steps, lanes_steps
from tests.requirements import require


@pytest.fixture(autouse=True)
def _needs_a_compiler():
    require(compiler() is not None, "no C compiler (cc or $CC) is installed: apt-get install gcc")


LOCALS = ("a", "b", "c")
_COUNTER = itertools.count()


def _leaf(loop: bool):
    options = [
        st.integers(-6, 5).map(lambda k: f"x[{k}]"),
        st.integers(-9, 8).map(lambda k: f"ref[{k}]"),
        st.sampled_from(["p.kp", "p.n", "p.kd", "t"]),
        st.integers(-3, 3).map(str),
        st.sampled_from(["0.5", "-1.25", "2.0", "0.0"]),
        st.sampled_from(LOCALS),
    ]
    if loop:
        options += [
            st.just("i"),
            st.integers(-3, 3).map(lambda k: f"x[i + {k}]"),
            st.integers(0, 5).map(lambda k: f"ref[i - {k}]"),
        ]
    return st.one_of(options)


def _expression(loop: bool, depth: int = 3):
    if depth == 0:
        return _leaf(loop)
    sub = _expression(loop, depth - 1)

    def joined(ops):
        return st.tuples(sub, st.sampled_from(ops), sub).map(lambda e: f"({e[0]} {e[1]} {e[2]})")

    return st.one_of(
        _leaf(loop),
        joined(["+", "-", "*"]),
        joined(["<", ">=", "=="]),
        joined(["and", "or"]),
        st.tuples(sub, sub, sub).map(lambda e: f"({e[0]} if {e[1]} > 0 else {e[2]})"),
        st.tuples(st.sampled_from(["min", "max"]), sub, sub).map(
            lambda e: f"{e[0]}({e[1]}, {e[2]})"
        ),
        sub.map(lambda e: f"abs({e})"),
        sub.map(lambda e: f"(-{e})"),
        sub.map(lambda e: f"np.tanh(1.0 * {e})"),  # of a real: a boolean is refused
    )


def _statements(loop: bool, depth: int = 2):
    """Lists of source lines; a ``for`` loop only outside any other (it is the ``i`` loop)."""
    expr = _expression(loop)
    simple = st.one_of(
        st.tuples(st.sampled_from(LOCALS), expr).map(lambda s: [f"{s[0]} = {s[1]}"]),
        st.tuples(st.sampled_from(LOCALS), st.sampled_from(["+=", "-="]), expr).map(
            lambda s: [f"{s[0]} {s[1]} {s[2]}"]
        ),
        st.tuples(st.integers(-3, 2) if not loop else st.just("i"), expr).map(
            lambda s: [f"tau[{s[0]}] = {s[1]}"]
        ),
    )
    if depth == 0:
        return st.lists(simple, min_size=1, max_size=3).map(_concatenated)
    inner = _statements(loop, depth - 1)
    branches = st.tuples(expr, inner, inner).map(
        lambda s: [f"if {s[0]}:", *_indent(s[1]), "else:", *_indent(s[2])]
    )
    loops = st.tuples(st.integers(-3, 0), st.integers(1, 3), _statements(True, depth - 1)).map(
        lambda s: [f"for i in range({s[0]}, {s[0] + s[1]}):", *_indent(s[2]), "tau[1] += 0.5 * i"]
    )  # the variable read after its loop
    compound = st.one_of(simple, branches) if loop else st.one_of(simple, branches, loops)
    return st.lists(compound, min_size=1, max_size=4).map(_concatenated)


def _concatenated(blocks):
    return [line for block in blocks for line in block]


def _indent(lines):
    return [f"    {line}" for line in lines]


@st.composite
def programs(draw):
    starts = [draw(st.sampled_from(["0", "1", "0.0", "-0.5", "False"])) for _ in LOCALS]
    body = [f"{name} = {value}" for name, value in zip(LOCALS, starts, strict=True)]
    body += ["for k in range(3):", "    tau[k] = 0.0", *draw(_statements(False))]
    body += ["tau[2] += a + b + c"]
    return body


def _law(tmp_path, body):
    name = f"random_program_{next(_COUNTER)}"
    lines = [
        "from dataclasses import dataclass",
        "import numpy as np",
        "import prescribed as ps",
        "",
        "",
        "@ps.law",
        "@dataclass(frozen=True)",
        "class Random:",
        "    kp: float = 2.0",
        "    kd: float = 0.0",
        "    n: int = 2",
        "",
        "    @staticmethod",
        "    def torque(t, x, ref, p, memory, tau):",
        *(f"        {line}" for line in body),
        "",
    ]
    (tmp_path / f"{name}.py").write_text("\n".join(lines))
    if str(tmp_path) not in sys.path:
        sys.path.insert(0, str(tmp_path))
    return importlib.import_module(name).Random()


@settings(
    max_examples=15,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)
@given(body=programs())
def test_a_random_program_computes_in_c_what_numba_computes(body, tmp_path):
    law = _law(tmp_path, body)
    try:
        made = compiled_law(law)
        made.address  # noqa: B018 -- Numba compiles it now; a program it refuses is no example
    except Exception:
        reject()
    t, x, ref = check_inputs(np.random.default_rng(1), segments=10, steps=2, deadline=6.0)
    expected = numba_steps(made, made.layout.row(law), t, x, ref, len(t))
    folder = tmp_path / type(law).__module__
    folder.mkdir()
    got = exported_steps(law, t, x, ref, folder)  # every construct here is in the subset
    why = describe_difference(got, expected, t)
    assert why is None, "\n".join([why, *body])
    # the lanes' profile of the same translation (branch-free and / or, powers squared out)
    why = describe_difference(lanes_steps(law, t, x, ref, len(t)), expected, t)
    assert why is None, "\n".join([f"lanes: {why}", *body])
