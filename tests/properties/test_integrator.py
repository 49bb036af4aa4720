"""Integrator order on a problem with a known solution, and conservation laws."""

import numpy as np
import pytest

import prescribed as ps
from prescribed.model.attitude import rotation_matrix
from prescribed.sim.integrators import TABLEAUS

AXIAL, SPIN = 0.039, 0.071  # diag(a, a, c): an axisymmetric body, the paper's J
P0, Q0, R0 = 0.2, -0.1, 5.0


def _rates_exact(t):
    """Torque-free axisymmetric body: r is constant and (p, q) rotate at λ = (c − a) r / a.

    The rate equations are then the linear system ṗ = −λ q, q̇ = λ p.
    """
    lam = (SPIN - AXIAL) * R0 / AXIAL
    c, s = np.cos(lam * t), np.sin(lam * t)
    return np.array([P0 * c - Q0 * s, P0 * s + Q0 * c, R0])


def _rate_error(tableau, dt, duration=4.0):
    res = ps.simulate(
        plant=ps.Plant(inertia=(AXIAL, AXIAL, SPIN)),
        controller=ps.ZeroTorque(),
        reference=ps.PAPER_REFERENCE,
        initial=[0, 0, 0, P0, Q0, R0],
        duration=duration,
        method=ps.FixedStep(dt=dt, tableau=tableau),
    )
    assert res.statuses() == [ps.Status.OK]
    return np.abs(res.state[0, -1, 3:] - _rates_exact(duration)).max()


@pytest.mark.parametrize("name", ["euler", "midpoint", "rk3", "rk4"])
def test_observed_order(name):
    tableau = TABLEAUS[name]
    steps = [0.02, 0.01, 0.005, 0.0025] if tableau.order > 1 else [0.002, 0.001, 0.0005, 0.00025]
    errors = np.array([_rate_error(tableau, dt) for dt in steps])
    orders = np.log2(errors[:-1] / errors[1:])
    assert np.all(np.abs(orders - tableau.order) < 0.2), orders


FULL_INERTIA = np.array([[0.05, 0.004, -0.002], [0.004, 0.04, 0.001], [-0.002, 0.001, 0.07]])


def test_torque_free_body_conserves_energy_and_inertial_momentum():
    plant = ps.Plant(inertia=FULL_INERTIA)
    x0 = [0.05, -0.03, 0.2, 0.3, -0.2, 1.0]
    res = ps.simulate(
        plant=plant,
        controller=ps.ZeroTorque(),
        reference=ps.PAPER_REFERENCE,
        initial=x0,
        duration=100.0,
        method=ps.FixedStep(dt=1e-3, record_every=1000),
    )
    assert res.statuses() == [ps.Status.OK]
    w = res.state[0, :, 3:]
    energy = plant.kinetic_energy(w)
    assert np.abs(energy / energy[0] - 1).max() < 1e-9
    momentum = np.array([rotation_matrix(x[:3]) @ FULL_INERTIA @ x[3:] for x in res.state[0]])
    drift = np.linalg.norm(momentum - momentum[0], axis=1).max() / np.linalg.norm(momentum[0])
    assert drift < 1e-9
    # The body really tumbles: the body-frame momentum direction changes.
    body = w @ FULL_INERTIA
    assert np.linalg.norm(body - body[0], axis=1).max() > 1e-2 * np.linalg.norm(body[0])
