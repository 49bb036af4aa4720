"""Speed of the flight loop against RotorPy on the same case, timed in the same run.

The case is ``flight-circle-crazyflie`` stretched to 30 s: RotorPy's Crazyflie on its
1 m, 0.2 Hz circle, Lee's SE(3) position loop and geometric attitude law, 1 kHz, drag off.
Ours is one ``FlightScenario.simulate()`` after compilation (the best of ``--repeat``);
RotorPy's is its own loop (``SE3Control.update``, ``ThreeDCircularTraj.update`` and
``Multirotor.step``, which calls ``scipy.integrate.solve_ivp`` once per period), timed on
``--peer-seconds`` of flight and scaled to 30 s. The figure is the ratio of the two times
(RotorPy needs ``pip install -e ".[peer]"``).

The batch figure flies ``--batch`` copies of the same 30 s flight from starts spread
within 0.3 m of the circle through :func:`prescribed.sim.flight_batch.simulate_flights`
on every core Numba has, and reports vehicle-steps per second (attitude periods of all
runs over the wall time). Targets: a single 30 s flight ≤ 30 ms; a batch ≥ 5 M
vehicle-steps/s on 2 cores. The CPU's SIMD flags are printed beside the figures.

Run: ``python benchmarks/bench_flight.py`` (``--json FILE`` to save the figures).
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import json
import time

import numpy as np

DURATION = 30.0


def ours(repeat: int) -> tuple[float, float]:
    """(first call incl. compile or cache load, best of ``repeat``) in s for the 30 s flight."""
    from prescribed.scenario import load_scenario, packaged_scenario

    scenario = load_scenario(packaged_scenario("flight-circle-crazyflie"))
    scenario = dataclasses.replace(scenario, duration=DURATION)
    start = time.perf_counter()
    result = scenario.simulate()
    first = time.perf_counter() - start
    assert result.status == "ok", result.metrics
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        scenario.simulate()
        best = min(best, time.perf_counter() - start)
    return first, best


def batch(runs: int, repeat: int) -> float:
    """Best wall time (s) of ``runs`` 30 s flights from spread starts, flown as one batch."""
    from prescribed.scenario import load_scenario, packaged_scenario
    from prescribed.sim.flight_batch import simulate_flights

    scenario = load_scenario(packaged_scenario("flight-circle-crazyflie"))
    rng = np.random.default_rng(0)
    flights = []
    for _ in range(runs):
        initial = scenario.initial.copy()
        initial[:3] += rng.uniform(-0.3, 0.3, 3)
        flights.append(dataclasses.replace(scenario, duration=DURATION, initial=initial))
    simulate_flights(flights[:2])  # compile or load
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        result = simulate_flights(flights)
        best = min(best, time.perf_counter() - start)
    assert result.status == ["ok"] * runs, result.status
    return best


def rotorpy(seconds: float) -> float | None:
    """RotorPy's time for ``seconds`` of the same flight, scaled to 30 s (None: not installed)."""
    try:
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
        from rotorpy.vehicles.crazyflie_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError:
        return None
    params = copy.deepcopy(quad_params)
    for key in ("c_Dx", "c_Dy", "c_Dz", "k_d", "k_z", "k_h", "k_flap"):
        params[key] = 0.0
    hover = np.sqrt(params["mass"] * 9.81 / (4 * params["k_eta"]))
    state = {
        "x": np.array([1.0, 0, 0]),
        "v": np.zeros(3),
        "q": np.array([0, 0, 0, 1.0]),
        "w": np.zeros(3),
        "wind": np.zeros(3),
        "rotor_speeds": np.full(4, hover),
    }
    vehicle = Multirotor(params, initial_state=copy.deepcopy(state), aero=False)
    controller = SE3Control(params)
    circle = ThreeDCircularTraj(
        center=np.zeros(3), radius=np.array([1, 1, 0]), freq=np.array([0.2, 0.2, 0])
    )
    steps = round(seconds / 1e-3)
    start = time.perf_counter()
    for k in range(steps):
        t = k * 1e-3
        state = vehicle.step(state, controller.update(t, state, circle.update(t)), 1e-3)
    return (time.perf_counter() - start) * DURATION / seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument(
        "--peer-seconds",
        type=float,
        default=3.0,
        help="seconds of flight RotorPy is timed on (scaled to 30 s)",
    )
    parser.add_argument("--batch", type=int, default=64, help="flights in the batch")
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args()
    first, best = ours(args.repeat)
    import numba

    from prescribed.bench.run import cpu

    wall = batch(args.batch, args.repeat)
    steps = args.batch * round(DURATION / 1e-3) / wall
    peer = rotorpy(args.peer_seconds)
    figures = {
        "ours_first_s": first,
        "ours_s": best,
        "rotorpy_s": peer,
        "speedup": None if peer is None else peer / best,
        "batch_runs": args.batch,
        "batch_s": wall,
        "vehicle_steps_per_s": steps,
        "threads": numba.get_num_threads(),
        "cpu": cpu(),
    }
    machine = figures["cpu"]
    print(
        f"CPU: {machine['model']}, {machine['cores']} cores, {' '.join(machine['simd'])}; "
        f"{figures['threads']} Numba threads"
    )
    print(
        f"30 s flight at 1 kHz: prescribed {best * 1e3:.1f} ms (first call {first:.2f} s; "
        f"target ≤ 30 ms)"
    )
    print(
        f"batch of {args.batch} such flights: {wall:.2f} s, {steps / 1e6:.2f} M vehicle-steps/s "
        f"(target ≥ 5 M on 2 cores)"
    )
    if peer is None:
        print('RotorPy: not installed (pip install -e ".[peer]")')
    else:
        print(
            f"RotorPy: {peer:.1f} s (timed on {args.peer_seconds:g} s, scaled); "
            f"prescribed is {peer / best:.0f}x faster"
        )
    if args.json:
        with open(args.json, "w") as handle:
            json.dump(figures, handle, indent=2)


if __name__ == "__main__":
    main()
