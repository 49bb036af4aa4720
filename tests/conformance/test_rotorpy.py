"""The flight loop against RotorPy (``pip install -e ".[peer]"``): the same vehicle, the same
controller, the same circle, flown by both.

RotorPy's case: ``Multirotor(quad_params)`` of its Crazyflie, ``SE3Control(quad_params)``,
``ThreeDCircularTraj(radius=[1, 1, 0], freq=[0.2, 0.2, 0])``, controller and simulation at
1 kHz for 10 s, stepped as ``rotorpy.simulate.simulate`` steps it (the controller on the
true state, then ``Multirotor.step`` over one period, which integrates with
``scipy.integrate.solve_ivp``, RK45, holding the commanded rotor speeds). Ours:
``src/prescribed/scenarios/flight-circle-crazyflie.toml`` (RK4 at 1 kHz).

Drag off (RotorPy's ``aero=False``, and its parasitic and rotor drag coefficients set to
zero in a copy of its parameters) the shipped scenario agrees within 5 mm over the flight
(0.35 mm when this was written). The difference is the desired yaw rate: RotorPy damps
towards ω_des = (0, 0, ψ̇) with ψ̇ the trajectory's yaw rate (0 here), the shipped
scenario towards the yaw rate of Lee's desired frame, which is not quite 0 when the frame
tilts (the ZYX yaw of R_d moves with the tilt, a few mrad here). With ``[position]
yaw_rate = "trajectory"`` the law sees RotorPy's ω_des and the two agree to rounding and
integration error (8e-12 m when this was written).

Drag on (RotorPy's default ``aero=True`` with its Crazyflie parameters) RotorPy adds its
rotor drag H = −η_i K v_i (K = diag(k_d, k_d, k_z), k_d = 1.025e-6, k_z = 7.553e-7 kg/rad;
the Crazyflie's parasitic c_D is 0), which this project does not model: RotorPy's vehicle
flies slower round the circle (12.65 m of path against 13.00 m in 10 s) and the two part by
up to 6.3 cm, at t ≈ 1.3 s, when this was written.
"""

import copy

import numpy as np
import pytest

from tests.requirements import require_extra_here

require_extra_here("peer", "rotorpy")

from rotorpy.controllers.quadrotor_control import SE3Control  # noqa: E402
from rotorpy.trajectories.circular_traj import ThreeDCircularTraj  # noqa: E402
from rotorpy.vehicles import crazyflie_params, hummingbird_params  # noqa: E402
from rotorpy.vehicles.multirotor import Multirotor  # noqa: E402

from prescribed.control.position import SE3Position, command  # noqa: E402
from prescribed.model.trajectories import Circle, evaluate  # noqa: E402
from prescribed.model.vehicle import Vehicle  # noqa: E402
from prescribed.scenario import load_scenario, packaged_scenario, read_document  # noqa: E402
from prescribed.scenario.schema import parse_scenario  # noqa: E402

DURATION, DT = 10.0, 1e-3
AERO_KEYS = ("c_Dx", "c_Dy", "c_Dz", "k_d", "k_z", "k_h", "k_flap")


def _rotorpy_flight(params, aero):
    """Positions (N + 1, 3) of RotorPy flying its circle from (1, 0, 0) at hover."""
    hover = np.sqrt(params["mass"] * 9.81 / (4 * params["k_eta"]))
    state = {
        "x": np.array([1.0, 0.0, 0.0]),
        "v": np.zeros(3),
        "q": np.array([0, 0, 0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, hover),
    }
    vehicle = Multirotor(params, initial_state=copy.deepcopy(state), aero=aero)
    controller = SE3Control(params)
    circle = ThreeDCircularTraj(
        center=np.zeros(3), radius=np.array([1, 1, 0]), freq=np.array([0.2, 0.2, 0])
    )
    positions = [state["x"].copy()]
    for k in range(round(DURATION / DT)):
        t = k * DT
        state = vehicle.step(state, controller.update(t, state, circle.update(t)), DT)
        positions.append(state["x"].copy())
    return np.array(positions)


@pytest.fixture(scope="module")
def ours():
    result = load_scenario(packaged_scenario("flight-circle-crazyflie")).simulate()
    assert result.status == "ok" and result.metrics["saturation_time"] == 0.0
    return result


@pytest.mark.parametrize(
    ("name", "module"), [("crazyflie", crazyflie_params), ("hummingbird", hummingbird_params)]
)
def test_presets_are_rotorpys_parameters(name, module):
    params = module.quad_params
    v = Vehicle.preset(name)
    assert v.mass == params["mass"]
    np.testing.assert_array_equal(np.diag(v.inertia), [params["Ixx"], params["Iyy"], params["Izz"]])
    np.testing.assert_allclose(
        v.rotor_positions, np.array(list(params["rotor_pos"].values())), rtol=1e-10
    )
    np.testing.assert_array_equal(v.rotor_directions, params["rotor_directions"])
    assert (v.thrust_coefficient, v.moment_coefficient) == (params["k_eta"], params["k_m"])
    assert v.motor_time_constant == params["tau_m"]
    assert (v.speed_min, v.speed_max) == (params["rotor_speed_min"], params["rotor_speed_max"])
    np.testing.assert_array_equal(v.drag, [params["c_Dx"], params["c_Dy"], params["c_Dz"]])
    np.testing.assert_allclose(v.allocation, SE3Control(params).f_to_TM, rtol=1e-10)


def test_position_loop_is_rotorpys_se3control():
    params = crazyflie_params.quad_params
    controller, pos = SE3Control(params), SE3Position(mass=params["mass"])
    circle = ThreeDCircularTraj(
        center=np.zeros(3), radius=np.array([1, 1, 0]), freq=np.array([0.2, 0.2, 0])
    )
    rng = np.random.default_rng(0)
    for t in (0.0, 1.3, 3.7):
        q = rng.normal(size=4)
        q = 0.2 * q / np.linalg.norm(q) + np.array([1.0, 0, 0, 0])
        q /= np.linalg.norm(q)
        state = {
            "x": rng.normal(size=3),
            "v": rng.normal(size=3),
            "q": np.array([q[1], q[2], q[3], q[0]]),
            "w": rng.normal(size=3),
        }
        theirs = controller.update(t, state, circle.update(t))
        out = command(
            pos,
            t,
            np.concatenate([state["x"], state["v"], q, state["w"]]),
            evaluate(Circle(radius=1.0, frequency=0.2), t),
        )
        assert out[0] == pytest.approx(theirs["cmd_thrust"], rel=1e-12)
        from scipy.spatial.transform import Rotation

        rd = Rotation.from_quat(theirs["cmd_q"]).as_euler("ZYX")[::-1]
        np.testing.assert_allclose(out[1:4], rd, atol=1e-12)


@pytest.fixture(scope="module")
def drag_off():
    params = copy.deepcopy(crazyflie_params.quad_params)
    for key in AERO_KEYS:
        params[key] = 0.0
    return _rotorpy_flight(params, aero=False)


def test_drag_off_the_circle_is_rotorpys_within_5_mm(ours, drag_off):
    assert ours.position.shape == drag_off.shape
    np.testing.assert_allclose(ours.time, np.arange(drag_off.shape[0]) * DT, atol=1e-12)
    gap = np.linalg.norm(ours.position - drag_off, axis=1)
    assert gap.max() <= 5e-3, gap.max()


def test_with_rotorpys_desired_yaw_rate_the_flights_are_the_same(drag_off):
    path = packaged_scenario("flight-circle-crazyflie")
    document = read_document(path)
    document["position"]["yaw_rate"] = "trajectory"
    result = parse_scenario(document, path.parent).simulate()
    gap = np.linalg.norm(result.position - drag_off, axis=1)
    assert gap.max() <= 1e-9, gap.max()


def test_rotor_drag_is_the_difference_when_rotorpy_has_it(ours):
    """RotorPy's rotor drag opposes the rotors' airspeed: with it on, RotorPy's vehicle is
    slower along the circle than ours (which has none), and the two part by more than the
    drag-off gap, by centimetres."""
    theirs = _rotorpy_flight(copy.deepcopy(crazyflie_params.quad_params), aero=True)
    gap = np.linalg.norm(ours.position - theirs, axis=1)
    assert 5e-3 < gap.max() < 0.2, gap.max()
    path = np.sum(np.linalg.norm(np.diff(ours.position, axis=0), axis=1))
    path_theirs = np.sum(np.linalg.norm(np.diff(theirs, axis=0), axis=1))
    assert path_theirs < path
