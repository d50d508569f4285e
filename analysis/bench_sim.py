"""Benchmark: speed of the closed-loop simulation, against the Pinocchio calls it needs.

For the paper robot and the spatial arm at 1 kHz: the real-time factor (simulated seconds per
wall second) of a full run, and the cost of one control step divided by the cost of the bare
Pinocchio calls that step makes (one RNEA on the expanded model for the sensors, and per plant
step one CRBA and one NLE on the reduced model), timed in a plain loop in the same process.
Kernels are compiled and loaded before timing.

Prints a table and, as its last line, JSON: {"paper_planar3": {...}, "spatial_arm6": {...}}
with "real_time_factor", "us_per_control_step", "us_pinocchio_per_step", "ratio_to_pinocchio".
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pinocchio as pin

from mrr_toolkit.scenario import load_scenario
from mrr_toolkit.verify import prepare


def bare_pinocchio_us(robot, substeps: int, steps: int) -> float:
    """us per control step of exactly the Pinocchio calls a control step makes."""
    model, data = robot.model, robot.model.createData()
    mf, df = robot.model_full, robot.model_full.createData()
    rng = np.random.default_rng(0)
    q, qd = rng.uniform(-1, 1, robot.n), rng.uniform(-1, 1, robot.n)
    qf, vf, af = robot.expand(q, qd, qd)
    crba, nle, rnea = pin.crba, pin.nonLinearEffects, pin.rnea
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(steps):
            rnea(mf, df, qf, vf, af)
            for _ in range(substeps):
                crba(model, data, q)
                nle(model, data, q, qd)
        best = min(best, (time.perf_counter() - t0) / steps)
    return best * 1e6


def bench(robot_name: str, duration: float) -> dict:
    setup = prepare(load_scenario(robot_name, {"duration": 0.2}))
    setup.run()  # compile / load the kernels
    setup = prepare(load_scenario(robot_name, {"duration": duration}))
    walls = [setup.run().wall_time for _ in range(3)]
    wall = min(walls)
    steps = int(round(duration * setup.scenario.rate)) + 1
    us_step = wall / steps * 1e6
    us_pin = bare_pinocchio_us(setup.robot, setup.scenario.substeps, 5000)
    return {"duration_s": duration, "wall_s": wall, "real_time_factor": duration / wall,
            "us_per_control_step": us_step, "us_pinocchio_per_step": us_pin,
            "ratio_to_pinocchio": us_step / us_pin, "substeps": setup.scenario.substeps,
            "control_rate_hz": setup.scenario.rate}


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=18.0)
    args = parser.parse_args(argv)
    out = {}
    for name in ("paper_planar3", "spatial_arm6"):
        r = bench(name, args.duration)
        out[name] = r
        print(f"{name}: {r['real_time_factor']:.1f}x real time at {r['control_rate_hz']:g} Hz "
              f"({r['substeps']} plant steps per sample); {r['us_per_control_step']:.1f} us per "
              f"control step vs {r['us_pinocchio_per_step']:.1f} us of bare Pinocchio calls = "
              f"{r['ratio_to_pinocchio']:.2f}x")
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
