"""Trajectories on their protocol: exact derivatives, the circle's formula, the entry point."""

import ctypes
import itertools
import os
import re

import numba
import numpy as np
import pytest

from prescribed.model.min_snap import CsvTrajectory, MinimumSnap
from prescribed.model.trajectories import (
    TRAJECTORY,
    Circle,
    Hover,
    Lissajous,
    compiled_trajectory,
    evaluate,
    trajectory,
)
from tests.requirements import require_extra

CSV_TIMES = np.linspace(0.0, 6.0, 25)


def _write_csv(folder, rows, header="t,x,y,z,yaw"):
    path = folder / "path.csv"
    path.write_text(header + "\n" + "\n".join(",".join(repr(float(v)) for v in r) for r in rows))
    return path


def _figure_rows():
    t = CSV_TIMES
    return np.column_stack([t, np.sin(t), np.sin(2 * t) / 2, 1 + 0.1 * t, 0.3 * np.cos(t)])


BUILDERS = {
    "Hover": lambda folder: Hover(position=(1.0, -2.0, 3.0), yaw=0.4),
    "Circle": lambda folder: Circle(center=(0.5, -1.0, 2.0), radius=1.5, frequency=0.3, yaw=0.2),
    "Lissajous": lambda folder: Lissajous(
        amplitude=(1.0, 0.6, 0.2),
        frequency=(0.1, 0.2, 0.3),
        phase=(0.0, 0.5, 1.0),
        height=1.5,
        yaw=-0.3,
    ),
    "MinimumSnap": lambda folder: MinimumSnap(
        waypoints=[[0, 0, 1], [1, 0, 1], [1, 1, 2], [0, 1, 1.5], [0, 0, 1]],
        speed=0.9,
        yaw=[0.0, 0.5, 1.0, 0.2, 0.0],
    ),
    "CsvTrajectory": lambda folder: CsvTrajectory(_write_csv(folder, _figure_rows())),
}


@pytest.fixture(params=list(BUILDERS))
def traj(request, tmp_path):
    return BUILDERS[request.param](tmp_path)


def _span(traj):
    """Times where the derivatives are smooth: the pieces' span, or [0, 8] s for the periodic."""
    knots = getattr(traj, "knots", None)
    return (0.0, 8.0) if knots is None else (knots[0] + 1e-3, knots[-1] - 1e-3)


#: (value, derivative) slices of ``out``: each derivative against differences of its value.
CHAINS = [(slice(0, 12), slice(3, 15)), (slice(15, 17), slice(16, 18))]


def _python_twin(traj):
    """The same trajectory with its class registered again as plain Python (compiled=False)."""
    cls = type(traj)
    twin = trajectory(compiled=False)(
        type(
            f"Python{cls.__name__}",
            (cls,),
            {"evaluate": staticmethod(cls.__dict__["evaluate"].__func__)},
        )
    )
    obj = object.__new__(twin)
    obj.__dict__.update({k: v for k, v in traj.__dict__.items() if not k.startswith("_")})
    return obj


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_every_derivative_matches_central_differences_of_evaluate(rng, traj, compiled):
    block = traj if compiled else _python_twin(traj)
    assert compiled_trajectory(block).python is (not compiled or bool(numba.config.DISABLE_JIT))
    h = 1e-5
    for t in rng.uniform(*_span(traj), 40):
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
    np.testing.assert_allclose(out[:, 6:8], -(w**2) * (out[:, 0:2] - [0.5, -1.0]), atol=1e-13)
    assert np.all(out[:, 15] == 0.2) and not out[:, 16:].any()


def test_the_circle_equals_rotorpy_where_it_is_installed():
    require_extra("peer", "rotorpy")
    from rotorpy.trajectories import circular_traj as rotorpy

    ours = Circle(center=(0.5, -1.0, 2.0), radius=1.5, frequency=0.3)
    theirs = rotorpy.ThreeDCircularTraj(
        center=np.array([0.5, -1.0, 2.0]),
        radius=np.array([1.5, 1.5, 0.0]),
        freq=np.array([0.3, 0.3, 0.0]),
    )
    for t in (0.0, 0.7, 3.1, 11.0):
        flat, out = theirs.update(t), evaluate(ours, t)
        for k, key in enumerate(("x", "x_dot", "x_ddot", "x_dddot", "x_ddddot")):
            np.testing.assert_allclose(out[3 * k : 3 * k + 3], flat[key], rtol=1e-13, atol=1e-13)
        assert (out[15], out[16], out[17]) == (flat["yaw"], flat["yaw_dot"], flat["yaw_ddot"])


def test_the_blocks_compile_and_run_through_the_protocols_entry_point(traj):
    made = TRAJECTORY.compile(traj)
    row, out = made.layout.row(traj), np.full(18, np.nan)
    TRAJECTORY.entry_type(made.address)(
        1.25, ctypes.c_void_p(row.ctypes.data), ctypes.c_void_p(out.ctypes.data)
    )
    assert np.all(np.isfinite(out))
    np.testing.assert_array_equal(out, evaluate(traj, 1.25))


def test_a_hover_holds_still():
    out = evaluate(Hover(position=(1.0, 2.0, 3.0), yaw=-0.5), 4.0)
    assert out[:3].tolist() == [1.0, 2.0, 3.0] and out[15] == -0.5
    assert not out[3:15].any() and not out[16:].any()


WAYPOINTS = np.array([[0, 0, 1], [1, 0, 1], [1, 1, 2], [0, 1, 1.5], [0, 0, 1]], dtype=float)
YAWS = np.array([0.0, 0.5, 1.0, 0.2, 0.0])


def _derivative_at(coefficients, piece, axis, order, h):
    """The ``order``-th derivative of one piece at local time ``h`` (numpy's polyder)."""
    return np.polyval(np.polyder(coefficients[:, piece, axis], order), h)


def test_minimum_snap_passes_through_its_waypoints_at_the_allocated_times():
    m = MinimumSnap(waypoints=WAYPOINTS, speed=0.9, yaw=YAWS)
    steps = np.linalg.norm(np.diff(WAYPOINTS, axis=0), axis=1)
    np.testing.assert_allclose(np.diff(m.knots), steps / 0.9, rtol=1e-15)
    for t, point, yaw in zip(m.knots, WAYPOINTS, YAWS, strict=True):
        out = evaluate(m, t)
        np.testing.assert_allclose(out[:3], point, rtol=0, atol=1e-12)
        assert abs(out[15] - yaw) < 1e-12


def test_minimum_snap_is_continuous_to_snap_and_beyond_at_every_interior_waypoint():
    m = MinimumSnap(waypoints=WAYPOINTS, speed=0.9, yaw=YAWS)
    durations = np.diff(m.knots)
    for i in range(1, len(durations)):
        for axis in range(4):
            for order in range(7):  # the constraints hold to 4; the optimum is C⁶ (Euler-Lagrange)
                left = _derivative_at(m.coefficients, i - 1, axis, order, durations[i - 1])
                right = _derivative_at(m.coefficients, i, axis, order, 0.0)
                assert abs(left - right) < 1e-8 * (1 + abs(right)), (i, axis, order)
    jumps = [
        abs(
            _derivative_at(m.coefficients, i - 1, 0, 7, 0.0)
            - _derivative_at(m.coefficients, i, 0, 7, 0.0)
        )
        for i in range(1, 4)
    ]
    assert max(jumps) > 1e-3  # degree 7 pieces: only the 7th derivative jumps


def test_minimum_snap_rests_at_both_ends_and_holds_the_end_points_outside():
    m = MinimumSnap(waypoints=WAYPOINTS, speed=0.9, yaw=YAWS)
    for t in (m.knots[0], m.knots[-1]):
        out = evaluate(m, t)
        assert np.abs(out[3:12]).max() < 1e-10 and np.abs(out[16:]).max() < 1e-10
    before, after = evaluate(m, -1.0), evaluate(m, m.duration + 1.0)
    np.testing.assert_allclose(before[:3], WAYPOINTS[0], atol=1e-12)
    np.testing.assert_allclose(after[:3], WAYPOINTS[-1], atol=1e-12)
    assert not before[3:15].any() and not after[3:15].any()


def test_minimum_snap_between_two_waypoints_is_the_rest_to_rest_septic():
    m = MinimumSnap(waypoints=[[0, 0, 0], [2, -1, 0.5]], speed=0.5, yaw=[0.0, 1.0])
    duration = np.sqrt(5.25) / 0.5
    assert abs(m.duration - duration) < 1e-12
    for tau in np.linspace(0, 1, 11):
        s = 35 * tau**4 - 84 * tau**5 + 70 * tau**6 - 20 * tau**7  # the unique rest-to-rest septic
        out = evaluate(m, tau * duration)
        np.testing.assert_allclose(out[:3], s * np.array([2, -1, 0.5]), rtol=0, atol=1e-12)
        assert abs(out[15] - s) < 1e-12


def _snap_cost(snap, knots):
    """∫ ‖snap(t)‖² dt over the pieces, by 8-point Gauss-Legendre (exact to degree 15)."""
    nodes, weights = np.polynomial.legendre.leggauss(8)
    total = 0.0
    for start, end in itertools.pairwise(knots):
        h = (nodes + 1) * (end - start) / 2
        total += ((weights * (end - start) / 2)[:, None] * snap(start, h) ** 2).sum()
    return total


def test_minimum_snap_has_less_snap_than_other_paths_through_the_waypoints(rng):
    from scipy.interpolate import make_interp_spline

    m = MinimumSnap(waypoints=WAYPOINTS, speed=0.9)
    pieces = {start: i for i, start in enumerate(m.knots[:-1])}

    def ours(start, h):
        return np.column_stack(
            [_derivative_at(m.coefficients, pieces[start], axis, 4, h) for axis in range(3)]
        )

    best = _snap_cost(ours, m.knots)
    # SciPy's septic spline at rest at the ends is the same optimum, built another way
    rest = ([(k, np.zeros(3)) for k in (1, 2, 3)],) * 2
    spline = make_interp_spline(m.knots, WAYPOINTS, k=7, bc_type=rest)
    assert abs(_snap_cost(lambda start, h: spline(start + h, nu=4), m.knots) - best) < 1e-8 * best
    # a bump τ⁵(τ − 1)⁵ on a piece keeps every constraint (positions, continuity to snap, rest)
    bump = np.polyder(np.poly([0.0] * 5 + [1.0] * 5), 4)  # snap of τ⁵(τ − 1)⁵
    for _ in range(5):
        piece, axis, size = rng.integers(4), rng.integers(3), rng.normal(scale=0.05)
        duration = m.knots[piece + 1] - m.knots[piece]

        def bumped(start, h, piece=piece, axis=axis, size=size, duration=duration):
            snap = ours(start, h)
            if pieces[start] == piece:
                snap[:, axis] += size * np.polyval(bump, h / duration) / duration**4
            return snap

        assert _snap_cost(bumped, m.knots) > best


def test_a_csv_trajectory_passes_through_its_samples_and_is_exact_for_a_cubic(tmp_path):
    t = CSV_TIMES
    cubic = np.column_stack([1 + 2 * t - 0.5 * t**2 + 0.1 * t**3, -(t**2), 3 + 0 * t])
    traj = CsvTrajectory(_write_csv(tmp_path, np.column_stack([t, cubic]), header="t,x,y,z"))
    for s in np.linspace(0.0, 6.0, 37):
        out = evaluate(traj, s)
        exact = [
            1 + 2 * s - 0.5 * s**2 + 0.1 * s**3,
            -(s**2),
            3.0,
            2 - s + 0.3 * s**2,
            -2 * s,
            0.0,
            -1 + 0.6 * s,
            -2.0,
            0.0,
            0.6,
            0.0,
            0.0,
        ]
        np.testing.assert_allclose(out[:12], exact, rtol=0, atol=1e-8)
        assert abs(out[12:15]).max() < 1e-6 and not out[15:].any()  # no yaw column: ψ = 0
    rows = _figure_rows()
    traj = CsvTrajectory(_write_csv(tmp_path, rows))
    for row in rows:
        out = evaluate(traj, row[0])
        np.testing.assert_allclose(out[[0, 1, 2, 15]], row[1:], rtol=0, atol=1e-12)
    assert np.abs(evaluate(traj, 0.0)[12:15]).max() < 1e-9  # natural ends: no snap
    assert np.abs(evaluate(traj, 6.0)[12:15]).max() < 1e-9


def _expect_one_line(build, message):
    with pytest.raises(ValueError) as info:
        build()
    text = str(info.value)
    assert text.startswith(message) and "\n" not in text, text


@pytest.mark.parametrize(
    ("build", "message"),
    [
        (lambda: Circle(radius=-1.0), "radius must be finite and ≥ 0"),
        (lambda: Circle(frequency=float("nan")), "frequency must be finite"),
        (lambda: Circle(center=(0.0, 0.0)), "center must have 3 entries"),
        (lambda: Hover(position=(0.0, np.inf, 0.0)), "position must be finite"),
        (lambda: Hover(yaw=np.nan), "yaw must be finite"),
        (lambda: Circle(yaw="north"), "yaw must be a number, got 'north'"),
        (lambda: Lissajous(amplitude=(1.0, 2.0)), "amplitude must have 3 entries"),
        (lambda: Lissajous(height=np.inf), "height must be finite"),
        (
            lambda: MinimumSnap(waypoints=[[0, 0, 0], [1, 0, 0], [1, 0, 0]]),
            "waypoints must not repeat one after another: rows 1 and 2 are both [1.0, 0.0, 0.0]",
        ),
        (lambda: MinimumSnap(waypoints=[[0, 0, 0]]), "waypoints must have at least 2 rows, got 1"),
        (lambda: MinimumSnap(waypoints=[[0, 0], [1, 0]]), "waypoints must be rows of 3 numbers"),
        (lambda: MinimumSnap(waypoints=[[0, 0, 0], [1, np.nan, 0]]), "waypoints must be finite"),
        (
            lambda: MinimumSnap(waypoints=[[0, 0, 0], [1, 0, 0]], speed=0.0),
            "speed must be finite and > 0, got 0.0",
        ),
        (
            lambda: MinimumSnap(waypoints=[[0, 0, 0], [1, 0, 0]], speed=-2.0),
            "speed must be finite and > 0",
        ),
        (
            lambda: MinimumSnap(waypoints=[[0, 0, 0], [1, 0, 0]], yaw=[0, 1, 2]),
            "yaw must be one number or one per waypoint (2), got shape (3,)",
        ),
    ],
)
def test_bad_parameters_are_refused_naming_the_field(build, message):
    _expect_one_line(build, message)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        (
            "t,x,y,z\n0,0,0,0\n1,1,0,0\n1,2,0,0\n",
            "line 4: t must be strictly increasing, got 1 s after 1 s",
        ),
        (
            "t,x,y,z\n0,0,0,0\n2,1,0,0\n1,2,0,0\n",
            "line 4: t must be strictly increasing, got 1 s after 2 s",
        ),
        ("t,x,y,z\n0,0,0,0\n", "must have at least 2 rows of samples, got 1"),
        ("t,x,y\n0,0,0\n1,1,0\n", "must start with the header t,x,y,z or t,x,y,z,yaw"),
        ("", "must start with the header"),
        ("t,x,y,z\n0,0,0,0\n1,1,0\n", "line 3: expected 4 columns, got 3"),
        (
            "t,x,y,z,yaw\n0,0,0,0,0\n1,1,0,zero,0\n",
            "line 3: ['1', '1', '0', 'zero', '0'] holds a value that is not a number",
        ),
        ("t,x,y,z\n0,0,0,0\n1,inf,0,0\n", "line 3: values must be finite"),
    ],
)
def test_bad_csv_files_are_refused_naming_the_line_and_column(tmp_path, text, message):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    _expect_one_line(lambda: CsvTrajectory(path), f"path: {path}")
    with pytest.raises(ValueError, match=re.escape(message)):
        CsvTrajectory(path)


def test_only_a_regular_csv_file_of_bounded_size_is_read(tmp_path):
    path = _write_csv(tmp_path, _figure_rows())
    size = path.stat().st_size
    _expect_one_line(
        lambda: CsvTrajectory(path, max_bytes=size - 1),
        f"path: {path} is larger than the {size - 1} byte limit on input files "
        "(CsvTrajectory(max_bytes=…) raises it)",
    )
    assert CsvTrajectory(path, max_bytes=size).samples.shape == (25, 5)
    _expect_one_line(lambda: CsvTrajectory(tmp_path), f"path: cannot read {tmp_path}: a directory")
    _expect_one_line(lambda: CsvTrajectory(tmp_path / "none.csv"), "path: no such file")
    fifo = tmp_path / "pipe.csv"
    os.mkfifo(fifo)
    _expect_one_line(lambda: CsvTrajectory(fifo), f"path: cannot read {fifo}: a FIFO")
    _expect_one_line(lambda: CsvTrajectory(path, max_bytes=0), "max_bytes must be an integer ≥ 1")


def test_a_compiled_loop_calls_a_trajectory_by_address(tmp_path):
    from prescribed.model.trajectories import call_trajectory

    @numba.njit
    def sample(address, times, record, out):
        for k in range(times.shape[0]):
            call_trajectory(address, times[k], record, out[k])

    for name in ("Circle", "MinimumSnap"):
        traj = BUILDERS[name](tmp_path)
        made = compiled_trajectory(traj)
        times, out = np.linspace(0.0, 5.0, 11), np.zeros((11, 18))
        sample(made.address, times, made.layout.row(traj), out)
        np.testing.assert_array_equal(out, traj(times))
