"""Benchmark: coupling terms of the spatial arm at 10^5 configurations, batched vs. a loop.

The batched path (:func:`mrr_toolkit.coupling.coupling_terms`) walks the chain of housing
rotations in numpy for all configurations at once; the reference calls Pinocchio's forward
kinematics once per configuration and forms the products in Python
(:func:`mrr_toolkit.coupling.coupling_loop`). Both run here, in the same process; the loop is
timed on a subset and scaled, and the two results are compared on that subset.

Prints a table and, as its last line, JSON: {"n_configs", "batched_s", "loop_s_per_config",
"loop_s_extrapolated", "speedup", "max_abs_diff"}.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from mrr_toolkit.commands import load_robot
from mrr_toolkit.coupling import chain_constants, coupling_loop, coupling_terms
from mrr_toolkit.model import RobotModel


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="spatial_arm6")
    parser.add_argument("--configs", type=int, default=100_000)
    parser.add_argument("--loop-configs", type=int, default=5_000)
    args = parser.parse_args(argv)

    robot = RobotModel.from_config(load_robot(args.robot))
    rng = np.random.default_rng(0)
    q = rng.uniform(robot.lower, robot.upper, size=(args.configs, robot.n))

    chain = chain_constants(robot)
    coupling_terms(chain, q[:100])  # warm-up
    t0 = time.perf_counter()
    batched = coupling_terms(chain, q)
    t_batched = time.perf_counter() - t0

    m = min(args.loop_configs, args.configs)
    t0 = time.perf_counter()
    loop = coupling_loop(robot, q[:m])
    t_loop = (time.perf_counter() - t0) / m
    diff = max(float(np.abs(batched.dot[:m] - loop.dot).max()),
               float(np.abs(batched.triple[:m] - loop.triple).max()))
    result = {"robot": args.robot, "n_configs": args.configs, "batched_s": t_batched,
              "loop_s_per_config": t_loop, "loop_s_extrapolated": t_loop * args.configs,
              "speedup": t_loop * args.configs / t_batched, "max_abs_diff": diff}
    print(f"{args.robot}: {len(batched.pairs)} pair and {len(batched.triples)} triple terms")
    print(f"batched, {args.configs} configurations: {t_batched:.3f} s")
    print(f"loop over Pinocchio calls: {t_loop * 1e6:.1f} us per configuration "
          f"({t_loop * args.configs:.2f} s for {args.configs}, measured on {m})")
    print(f"speed-up {result['speedup']:.1f}x, max |difference| {diff:.2e}")
    print(json.dumps(result))
    return result


if __name__ == "__main__":
    main()
