"""Shared pieces of the lawbook's tests: widely different initial states and a closed loop."""

from __future__ import annotations

import numpy as np
import prescribed as ps
import pytest

#: Initial (Θ, ω), rad and rad/s: large and tiny errors, at rest and spinning, every sign.
WIDE_STATES = np.array(
    [
        [1.2, -1.2, 1.2, 2.0, -2.0, 2.0],
        [-1.0, 0.8, -1.2, -2.0, 2.0, -2.0],
        [1e-3, -1e-3, 0.0, 0.0, 0.0, 0.0],
        [0.3, 0.2, -0.4, 0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 2.0, 2.0, 2.0],
        [0.5, 0.5, 0.5, -2.0, 0.0, 2.0],
        [1.2, 1.2, -1.2, 0.0, 0.0, 0.0],
        [-0.2, 0.1, 0.0, 1.0, -1.0, 1.0],
        [0.9, -0.4, 0.7, -2.0, -2.0, -2.0],
    ]
)


def attitude_error(law, initial, duration, reference=ps.PAPER_REFERENCE, dt=1e-3):
    """(time (R,), max over axes of |Θ − Θd| (N, R), result) on the nominal plant, no disturbance.

    The paper's plant and vehicle, the law's inertia model exact, RK4, control period dt (s).
    """
    result = ps.simulate(
        plant=ps.Plant(),
        controller=law,
        reference=reference,
        initial=initial,
        duration=duration,
        method=ps.FixedStep(dt=dt, record_every=1),
    )
    assert all(s == ps.Status.OK for s in result.status), result.status
    error = np.abs(result.state[:, :, :3] - result.reference).max(axis=2)
    return result.time, error, result


def finite_difference(function, x, h=1e-6):
    """Central difference of a scalar function at x."""
    return (function(x + h) - function(x - h)) / (2.0 * h)


@pytest.fixture(scope="session")
def wide_states():
    return WIDE_STATES.copy()
