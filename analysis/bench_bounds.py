"""Benchmarks: coupling terms batched vs. a loop; the screening bound's scaling with n.

``python analysis/bench_bounds.py [coupling]``: coupling terms of the spatial arm at 10^5
configurations. The batched path (:func:`mrr_toolkit.coupling.coupling_terms`) walks the chain
of housing rotations in numpy for all configurations at once; the reference calls Pinocchio's
forward kinematics once per configuration and forms the products in Python
(:func:`mrr_toolkit.coupling.coupling_loop`). Both run here, in the same process; the loop is
timed on a subset and scaled, and the two results are compared on that subset.

Prints a table and, as its last line, JSON: {"n_configs", "batched_s", "loop_s_per_config",
"loop_s_extrapolated", "speedup", "max_abs_diff"}.

``python analysis/bench_bounds.py scaling [--sizes 3 6 12 18]``: the screening bound (model
built: Property 1, then ``derive_bounds`` with ``auto`` gains for 1 mrad, no duration) of arms of
n joint modules that repeat spatial_arm6's modules and mountings, against a plain loop of the
previous algorithm (:func:`mrr_toolkit.property1.property1_loop`: one enclosure per term and
rotor vector, one walk per sub-box, the full sample arrays), in one run. Also times the assembly
(config to model) through xacro and directly (:func:`mrr_toolkit.assemble.robot_model_fast`).
Times are the best of a few repeats after a warm-up (compiled kernels loaded, friction bounds
cached: what a process exploring many candidates sees); the reference runs once per size.
Last line, JSON: {"bounds_s": {n: s}, "reference_s": {n: s}, "speedup": {n: x},
"growth_exponent", "bounds_cpu_s", "reference_growth_exponent", "assembly_s",
"assembly_xacro_s", "max_abs_diff", "load_average"}: wall-clock times (the best of the
repeats; ``bounds_cpu_s`` the CPU time of this process, which other load on the machine does not
inflate); the growth exponent is the least-squares slope of log time against log n.

Growth: the enclosures cost one interval product per sub-box of each triple (i, k, j), on the
grid of the span d = i - k - 1 (at most ``budget`` = 4096 cells, 2^d for d = 8..12, 1 beyond),
the walks along the chain a fraction of that, the samples 20000 x n^3 / 6 products: at most
O(n^3), and less while n is small (sum over spans of (n - d - 1) d cells(d): n^2.7 from 6 to 18).
"""

from __future__ import annotations

import argparse
import copy
import json
import math
import os
import time

import numpy as np

from mrr_toolkit.assemble import robot_model_fast
from mrr_toolkit.bounds import derive_bounds
from mrr_toolkit.catalog import load_catalog
from mrr_toolkit.commands import load_robot
from mrr_toolkit.config import RobotConfig, parse_config
from mrr_toolkit.coupling import chain_constants, coupling_loop, coupling_terms
from mrr_toolkit.schema import load_yaml
from mrr_toolkit.model import RobotModel
from mrr_toolkit.property1 import property1, property1_loop
from mrr_toolkit.resources import resolve_config


def chain_config(n: int) -> RobotConfig:
    """An arm of n joint modules: spatial_arm6's base, its six joint modules and mountings
    repeated (ids j1..jn), its gripper and payload."""
    data = copy.deepcopy(dict(load_yaml(resolve_config("spatial_arm6"))))
    modules = list(data["modules"])
    joints = modules[1:7]
    data["modules"] = ([modules[0]] + [{**joints[k % 6], "id": f"j{k + 1}"} for k in range(n)]
                       + [modules[-1]])
    data["name"] = f"chain{n}"
    return parse_config(data, f"chain{n}", load_catalog())


def _best(fn, repeats: int) -> tuple[float, float, object]:
    """(best wall time [s], best CPU time of this process [s], result) over ``repeats`` calls,
    and more while they take under 0.5 s in all (so that a short call on a loaded machine gets
    a few chances at an uncontended slice)."""
    wall = cpu = math.inf
    out, spent, k = None, 0.0, 0
    while k < repeats or (spent < 0.5 and k < 50):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        dt = time.perf_counter() - t0
        wall, cpu = min(wall, dt), min(cpu, time.process_time() - c0)
        spent += dt
        k += 1
    return wall, cpu, out


def _screening(robot, p1_fn):
    p1 = p1_fn(robot)
    return p1, derive_bounds(robot, preset="auto", target_error=1e-3, p1=p1)


def _slope(sizes, times) -> float:
    return float(np.polyfit(np.log(np.asarray(sizes, float)), np.log(np.asarray(times)), 1)[0])


def bounds_scaling(sizes=(3, 6, 12, 18), repeats: int = 5, reference: bool = True) -> dict:
    """Screening-bound times [s] at each size, compiled and (``reference``) the previous
    algorithm, measured in this process (see the module docstring for what is timed)."""
    sizes = tuple(int(n) for n in sizes)
    _screening(robot_model_fast(chain_config(6)), property1)  # warm-up: kernels, caches
    fast, fast_cpu, ref, speedup, asm, asm_xacro = {}, {}, {}, {}, {}, {}
    diff = 0.0
    for n in sizes:
        config = chain_config(n)
        asm[str(n)], _, robot = _best(lambda config=config: robot_model_fast(config), repeats)
        asm_xacro[str(n)], _, _ = _best(lambda config=config: RobotModel.from_config(config), 1)
        fast[str(n)], fast_cpu[str(n)], (p1, _) = _best(
            lambda robot=robot: _screening(robot, property1), repeats)
        if reference:
            ref[str(n)], _, (p1_ref, _) = _best(
                lambda robot=robot: _screening(robot, property1_loop), 1)
            speedup[str(n)] = ref[str(n)] / fast[str(n)]
            for name in ("actual", "nominal", "error", "sampled"):
                for got, want in zip(getattr(p1, name), getattr(p1_ref, name)):
                    if got.size:
                        diff = max(diff, float(np.abs(got - want).max()))
    out = {"bounds_s": fast, "reference_s": ref, "speedup": speedup, "bounds_cpu_s": fast_cpu,
           "growth_exponent": _slope(sizes, [fast[str(n)] for n in sizes]) if len(sizes) > 1
           else math.nan,
           "reference_growth_exponent": (_slope(sizes, [ref[str(n)] for n in sizes])
                                         if reference and len(sizes) > 1 else math.nan),
           "assembly_s": asm, "assembly_xacro_s": asm_xacro, "max_abs_diff": diff,
           "load_average": os.getloadavg()[0] if hasattr(os, "getloadavg") else None}
    return out


def scaling_main(args) -> dict:
    result = bounds_scaling(tuple(args.sizes), args.repeats, not args.no_reference)
    print(f"{'n':>4} {'bounds [s]':>11} {'reference [s]':>14} {'speed-up':>9} "
          f"{'model direct [s]':>17} {'model xacro [s]':>16}")
    for n in map(str, args.sizes):
        ref = result["reference_s"].get(n, math.nan)
        print(f"{n:>4} {result['bounds_s'][n]:>11.4f} {ref:>14.3f} "
              f"{result['speedup'].get(n, math.nan):>8.1f}x {result['assembly_s'][n]:>17.4f} "
              f"{result['assembly_xacro_s'][n]:>16.4f}")
    print("CPU time of the bounds [s]: " + ", ".join(f"n = {n}: {t:.4f}" for n, t in
                                                      result["bounds_cpu_s"].items()))
    print(f"growth exponent {result['growth_exponent']:.2f} (reference "
          f"{result['reference_growth_exponent']:.2f}); max |difference| of Property 1 "
          f"{result['max_abs_diff']:.1e}; load average {result['load_average']}")
    print(json.dumps(result))
    return result


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", nargs="?", choices=("coupling", "scaling"), default="coupling")
    parser.add_argument("--robot", default="spatial_arm6")
    parser.add_argument("--configs", type=int, default=100_000)
    parser.add_argument("--loop-configs", type=int, default=5_000)
    parser.add_argument("--sizes", type=int, nargs="+", default=[3, 6, 12, 18],
                        help="scaling: numbers of joint modules (the project allows 24 modules)")
    parser.add_argument("--repeats", type=int, default=5, help="scaling: best of this many")
    parser.add_argument("--no-reference", action="store_true",
                        help="scaling: skip the previous algorithm")
    args = parser.parse_args(argv)
    if args.mode == "scaling":
        return scaling_main(args)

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
