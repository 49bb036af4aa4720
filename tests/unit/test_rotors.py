"""Mixer eq. (3): round trip, saturation and achieved torque."""

import numpy as np
import pytest

from prescribed.model.rotors import RotorParams


def test_mixer_matches_eq3_by_hand():
    r = RotorParams(arm_length=0.2, lift_coefficient=2.0, drag_coefficient=0.5)
    f, tau = r.forward([1.0, 2.0, 3.0, 4.0])
    assert f == pytest.approx(2.0 * 10)
    assert tau == pytest.approx([2.0 * 0.2 * (4 - 2), 2.0 * 0.2 * (1 - 3), 0.5 * (1 - 2 + 3 - 4)])


def test_allocation_round_trip_below_1e_12(rng):
    r = RotorParams()
    w2 = rng.uniform(1e4, 5e5, size=(200, 4))
    f, tau = r.forward(w2)
    back = r.allocate(f, tau)
    assert np.abs(back - w2).max() / w2.max() < 1e-12
    _, tau2 = r.forward(r.allocate(f, tau))
    assert np.abs(tau2 - tau).max() < 1e-12 * np.abs(tau).max() * 10


def test_saturation_reports_achieved_torque():
    r = RotorParams()
    hover = r.hover_thrust
    speed, f, tau, sat = r.achieved(hover, [0.1, -0.05, 0.02])
    assert not sat and np.allclose(tau, [0.1, -0.05, 0.02])
    big = [50.0, 0.0, 0.0]  # far beyond c_v l W_max²
    speed, f, tau, sat = r.achieved(hover, big)
    assert sat
    assert np.all(speed <= r.speed_max + 1e-9) and np.all(speed >= r.speed_min)
    limit = r.lift_coefficient * r.arm_length * r.speed_max**2
    assert 0 < tau[0] <= limit * (1 + 1e-12)
    f_check, tau_check = r.forward(speed**2)
    assert np.allclose(tau_check, tau) and np.isclose(f_check, f)


def test_bad_rotor_parameters_are_named():
    with pytest.raises(ValueError, match="speed_min must be < speed_max"):
        RotorParams(speed_min=800.0, speed_max=700.0)
    with pytest.raises(ValueError, match="arm_length"):
        RotorParams(arm_length=-1.0)
