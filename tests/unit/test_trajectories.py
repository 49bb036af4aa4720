"""Trajectories on their protocol: exact derivatives, the circle's formula, the entry point."""

import ctypes

import numpy as np
import pytest

from prescribed.model.trajectories import (
    TRAJECTORY,
    Circle,
    Hover,
    compiled_trajectory,
    evaluate,
    trajectory,
)

TRAJECTORIES = [
    Hover(position=(1.0, -2.0, 3.0), yaw=0.4),
    Circle(center=(0.5, -1.0, 2.0), radius=1.5, frequency=0.3, yaw=0.2),
]

#: (value, derivative) slices of ``out``: each derivative against differences of its value.
CHAINS = [(slice(0, 12), slice(3, 15)), (slice(15, 17), slice(16, 18))]


def _python_twin(traj):
    """The same trajectory with its class registered again as plain Python (compiled=False)."""
    cls = type(traj)
    twin = trajectory(compiled=False)(type(f"Python{cls.__name__}", (cls,), {
        "evaluate": staticmethod(cls.__dict__["evaluate"].__func__)}))
    obj = object.__new__(twin)
    obj.__dict__.update({k: v for k, v in traj.__dict__.items() if not k.startswith("_")})
    return obj


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
@pytest.mark.parametrize("traj", TRAJECTORIES, ids=lambda r: type(r).__name__)
def test_every_derivative_matches_central_differences_of_evaluate(rng, traj, compiled):
    block = traj if compiled else _python_twin(traj)
    assert compiled_trajectory(block).python is not compiled
    h = 1e-5
    for t in rng.uniform(0.0, 8.0, 40):
        plus, minus, here = evaluate(block, t + h), evaluate(block, t - h), evaluate(block, t)
        for value, rate in CHAINS:
            difference = (plus[value] - minus[value]) / (2 * h)
            scale = 1.0 + np.abs(here[rate]).max()
            assert np.abs(difference - here[rate]).max() < 1e-6 * scale


def test_the_circle_is_rotorpys_formula_and_holds_its_height_and_yaw():
    c = Circle(center=(0.5, -1.0, 2.0), radius=1.5, frequency=0.3, yaw=0.2)
    w = 2 * np.pi * 0.3
    t = np.linspace(0.0, 7.0, 50)
    out = c(t)
    np.testing.assert_allclose(out[:, 0], 0.5 + 1.5 * np.cos(w * t), rtol=0, atol=1e-14)
    np.testing.assert_allclose(out[:, 1], -1.0 + 1.5 * np.sin(w * t), rtol=0, atol=1e-14)
    assert np.all(out[:, 2] == 2.0) and not out[:, [5, 8, 11, 14]].any()
    speed = np.linalg.norm(out[:, 3:6], axis=1)
    np.testing.assert_allclose(speed, 1.5 * w, rtol=1e-14)  # constant speed rω
    np.testing.assert_allclose(out[:, 6:8], -w**2 * (out[:, 0:2] - [0.5, -1.0]), atol=1e-13)
    assert np.all(out[:, 15] == 0.2) and not out[:, 16:].any()


def test_the_circle_equals_rotorpy_where_it_is_installed():
    rotorpy = pytest.importorskip("rotorpy.trajectories.circular_traj")
    ours = Circle(center=(0.5, -1.0, 2.0), radius=1.5, frequency=0.3)
    theirs = rotorpy.ThreeDCircularTraj(center=np.array([0.5, -1.0, 2.0]),
                                        radius=np.array([1.5, 1.5, 0.0]),
                                        freq=np.array([0.3, 0.3, 0.0]))  # fmt: skip
    for t in (0.0, 0.7, 3.1, 11.0):
        flat, out = theirs.update(t), evaluate(ours, t)
        for k, key in enumerate(("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")):
            np.testing.assert_allclose(out[3 * k:3 * k + 3], flat[key], rtol=1e-13, atol=1e-13)
        assert (out[15], out[16], out[17]) == (flat["yaw"], flat["yaw_dot"], flat["yaw_ddot"])


@pytest.mark.parametrize("traj", TRAJECTORIES, ids=lambda r: type(r).__name__)
def test_the_blocks_compile_and_run_through_the_protocols_entry_point(traj):
    made = TRAJECTORY.compile(traj)
    row, out = made.layout.row(traj), np.full(18, np.nan)
    TRAJECTORY.entry_type(made.address)(1.25, ctypes.c_void_p(row.ctypes.data),
                                        ctypes.c_void_p(out.ctypes.data))  # fmt: skip
    assert np.all(np.isfinite(out))
    np.testing.assert_array_equal(out, evaluate(traj, 1.25))


def test_a_hover_holds_still():
    out = evaluate(Hover(position=(1.0, 2.0, 3.0), yaw=-0.5), 4.0)
    assert out[:3].tolist() == [1.0, 2.0, 3.0] and out[15] == -0.5
    assert not out[3:15].any() and not out[16:].any()


@pytest.mark.parametrize(("build", "message"), [
    (lambda: Circle(radius=-1.0), "radius must be finite and ≥ 0"),
    (lambda: Circle(frequency=float("nan")), "frequency must be finite"),
    (lambda: Circle(center=(0.0, 0.0)), "center must have 3 entries"),
    (lambda: Hover(position=(0.0, np.inf, 0.0)), "position must be finite"),
    (lambda: Hover(yaw=np.nan), "yaw must be finite"),
])  # fmt: skip
def test_bad_parameters_are_refused_naming_the_field(build, message):
    with pytest.raises(ValueError) as info:
        build()
    assert str(info.value).startswith(message) and "\n" not in str(info.value)
