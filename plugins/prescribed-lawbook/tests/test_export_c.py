"""Each law leaves as C99 that computes what the simulator computes (``prescribed export``).

Needs a C compiler (``cc`` or ``$CC``): skipped without one, failed under CI (env ``CI``).
"""

from __future__ import annotations

import ctypes
import os

import numpy as np
import pytest
from prescribed.control.law import ENTRY_TYPE, compiled_law, deadline_of
from prescribed.export import export_law
from prescribed.export.build import build, compiler
from prescribed.testing import sample_driver

from prescribed_lawbook import ArctanPredefined, GammaPredefined, TimeScaledFiniteTime

LAWS = {
    "lawbook-gamma": GammaPredefined(),
    "lawbook-arctan": ArctanPredefined(),
    "lawbook-time-scaled": TimeScaledFiniteTime(),
}


@pytest.fixture(scope="module")
def cc():
    found = compiler()
    if found is None:
        message = "no C compiler (cc or $CC): apt-get install gcc"
        if os.environ.get("CI"):
            pytest.fail(message)
        pytest.skip(message)
    return found


def _samples(law, rng, n=5000):
    """Random states and references, times on both sides of the law's deadline (6 s if none)."""
    ts = deadline_of(law) or 6.0
    x = np.column_stack(
        [rng.uniform([-1.0, -1.2, -1.0], [1.0, 1.2, 1.0], (n, 3)), rng.uniform(-2.0, 2.0, (n, 3))]
    )
    ref = np.column_stack([rng.uniform(-0.5, 0.5, (n, 3)), rng.uniform(-1.0, 1.0, (n, 6))])
    t = np.where(rng.random(n) < 0.5, rng.uniform(0.0, ts, n), rng.uniform(ts, ts + 10.0, n))
    return t, x, ref


def _numba_torques(law, t, x, ref):
    made = compiled_law(law)
    entry, row = ENTRY_TYPE(made.address), made.layout.row(law)
    memory, xb, rb, tau = np.zeros(1), np.zeros(6), np.zeros(9), np.zeros(3)
    out = np.zeros((len(t), 3))
    for k in range(len(t)):
        xb[:], rb[:] = x[k], ref[k]
        entry(float(t[k]), *(ctypes.c_void_p(a.ctypes.data) for a in (xb, rb, row, memory, tau)))
        out[k] = tau
    return out


def _c_torques(folder, exported, t, x, ref):
    (folder / "driver.c").write_text(sample_driver(exported.prefix, 0))
    library = build(
        [folder / f"{exported.prefix}.c", folder / "driver.c"], folder / "samples.so", real="double"
    )
    so = ctypes.CDLL(str(library))
    so.pr_samples.argtypes = [ctypes.c_long, *(ctypes.c_void_p,) * 5]
    taus, memories = np.zeros((len(t), 3)), np.zeros((len(t), 1))
    so.pr_samples(
        len(t),
        *(np.ascontiguousarray(a).ctypes.data for a in (t, x, ref)),
        taus.ctypes.data,
        memories.ctypes.data,
    )
    return taus


@pytest.mark.parametrize("kind", list(LAWS))
def test_exported_law_equals_the_simulated_law(kind, cc, tmp_path):
    law = LAWS[kind]
    t, x, ref = _samples(law, np.random.default_rng(7))
    expected = _numba_torques(law, t, x, ref)
    exported = export_law(law, kind)
    exported.write(tmp_path)
    got = _c_torques(tmp_path, exported, t, x, ref)
    assert np.all(np.isfinite(expected))
    scale = np.maximum(np.abs(expected).max(axis=1, keepdims=True), 1.0)
    worst = (np.abs(got - expected) / scale).max()
    assert worst <= 1e-12, f"{kind}: C and numba torques differ by {worst:.3g} (relative)"
