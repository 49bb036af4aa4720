"""Lee's SE(3) loops: the geometric attitude law and the position loop's flatness derivatives."""

from dataclasses import dataclass

import numpy as np
import pytest

from prescribed.control.position import SE3Position, command
from prescribed.control.se3_attitude import SE3Attitude
from prescribed.model.attitude import rotation_matrix
from prescribed.model.plant import Plant
from prescribed.model.rotors import GRAVITY
from prescribed.model.trajectories import Circle, evaluate, trajectory
from prescribed.testing import check_law
from prescribed.testing import evaluate as law_torque


@trajectory
@dataclass(frozen=True)
class Wavy:
    """A tilted figure with yaw that turns: every derivative to snap is nonzero."""

    scale: float = 1.0

    @staticmethod
    def evaluate(t, p, out):
        w = (1.1, 0.7, 0.9)
        for i in range(3):
            for k in range(5):
                phase = w[i] * t + 0.3 * i + k * np.pi / 2
                out[3 * k + i] = p.scale * w[i] ** k * np.sin(phase)
        out[15] = 0.8 * np.sin(0.5 * t)
        out[16] = 0.4 * np.cos(0.5 * t)
        out[17] = -0.2 * np.sin(0.5 * t)


def _on_trajectory(traj, t):
    """The state on the trajectory at t (zero position and velocity error), level."""
    out = evaluate(traj, t)
    return np.concatenate([out[0:3], out[3:6], [1, 0, 0, 0], [0, 0, 0]]), out


@pytest.mark.parametrize("traj", [Circle(radius=1.0, frequency=0.2), Wavy()])
def test_flatness_derivatives_match_finite_differences_of_the_desired_attitude(traj):
    pos = SE3Position(mass=0.5)
    h = 1e-4
    for t in (0.3, 1.7, 4.2):
        outs = [command(pos, s, *_on_trajectory(traj, s)) for s in (t - h, t, t + h)]
        theta = np.array([o[1:4] for o in outs])
        np.testing.assert_allclose(outs[1][4:7], (theta[2] - theta[0]) / (2 * h), atol=1e-6)
        np.testing.assert_allclose(
            outs[1][7:10], (theta[2] - 2 * theta[1] + theta[0]) / h**2, atol=1e-4
        )
        rd = [rotation_matrix(o[1:4]) for o in outs]
        skew = rd[1].T @ (rd[2] - rd[0]) / (2 * h)
        np.testing.assert_allclose(outs[1][10:13], [skew[2, 1], skew[0, 2], skew[1, 0]], atol=1e-6)


def test_the_desired_frame_points_the_thrust_along_the_commanded_force():
    pos = SE3Position(mass=0.5)
    traj = Wavy()
    state, out = _on_trajectory(traj, 2.0)
    state[0:3] += (0.1, -0.2, 0.05)
    cmd = command(pos, 2.0, state, out)
    force = 0.5 * (-pos.kp * (0.1, -0.2, 0.05) + out[6:9] + (0, 0, GRAVITY))
    rd = rotation_matrix(cmd[1:4])
    np.testing.assert_allclose(rd[:, 2], force / np.linalg.norm(force), atol=1e-12)
    assert cmd[0] == pytest.approx(force[2])  # level body: u1 = F·e3
    c1 = (np.cos(out[15]), np.sin(out[15]), 0.0)
    assert abs(rd[:, 1] @ c1) < 1e-12  # b2 ⊥ c1: b1 lies in the plane of c1 and b3


def test_hovering_on_target_commands_the_weight_level():
    pos = SE3Position(mass=0.03)
    out = np.zeros(18)
    cmd = command(pos, 0.0, np.array([0, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0.0]), out)
    assert cmd[0] == pytest.approx(0.03 * GRAVITY)
    np.testing.assert_allclose(cmd[1:], 0.0, atol=1e-15)


def _vee(s):
    return np.array([s[2, 1], s[0, 2], s[1, 0]])


@pytest.mark.parametrize("mode", ["yaw-only", "full"])
def test_geometric_law_is_lees_moment(mode):
    inertia = np.diag([1.43e-5, 1.43e-5, 2.89e-5])
    law = SE3Attitude(inertia=inertia, rate_feedforward=mode)
    rng = np.random.default_rng(3)
    for _ in range(20):
        x = np.concatenate([rng.uniform(-1, 1, 3), rng.uniform(-2, 2, 3)])
        ref = rng.uniform(-1, 1, 9)
        r, rd = rotation_matrix(x[:3]), rotation_matrix(ref[:3])
        e_r = _vee(0.5 * (rd.T @ r - r.T @ rd))
        if mode == "yaw-only":
            w_des = np.array([0, 0, ref[5]])
        else:
            phi, theta = ref[0], ref[1]
            s = np.array(
                [
                    [1, np.sin(phi) * np.tan(theta), np.cos(phi) * np.tan(theta)],
                    [0, np.cos(phi), -np.sin(phi)],
                    [0, np.sin(phi) / np.cos(theta), np.cos(phi) / np.cos(theta)],
                ]
            )
            w_des = r.T @ rd @ np.linalg.solve(s, ref[3:6])
        w = x[3:]
        expected = inertia @ (-310.0 * e_r - 57.0 * (w - w_des)) + np.cross(w, inertia @ w)
        np.testing.assert_allclose(law_torque(law, 0.0, x, ref), expected, rtol=1e-10, atol=1e-18)


@pytest.mark.parametrize("mode", ["yaw-only", "full"])
def test_geometric_law_passes_check_law(mode):
    check_law(SE3Attitude(rate_feedforward=mode), plant=Plant())
