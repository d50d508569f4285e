"""Benchmark: the certified envelope of an auto design, far rows of the pulses chained vs. selected.

``python analysis/bench_envelope.py [--robot paper_planar3] [--target 0.05] [--repeats 1]``: designs the gains
for ``--target`` [rad] on the envelope (``mrr-config bounds --preset auto --target-error``) twice
in one process: as shipped, where :func:`mrr_toolkit.loop_kernels.worst_pulses` bounds each row
far from a reversal window from the row before by the kernel's decay, and with that chain off
(every row's worst placement selected anew, ``DECAY_TOLERANCE = -1``). A loose target asks for a
small lambda, whose kernels are long: that is where the selection costs most. Both runs come
after a warm-up (the robot built, the compiled kernels loaded), in alternating order, best of
``--repeats``.

Prints a line per run and, as its last line, JSON: {"robot", "target", "chained_s",
"selected_s", "speedup", "lambda", "max_error_ratio", "envelope_ratio_max",
"envelope_ratio_min", "load_average"}: the envelope ratios compare the two designs' envelopes
at every plant step, chained over selected (the chain is an upper bound on the selection, so
above 1 by what it gives away; each design iterates its own fixed point, so a step may also
differ by the last digits either way).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import numpy as np

from mrr_toolkit import loop_kernels
from mrr_toolkit.api import robot_model, scenario_for
from mrr_toolkit.errors import MRRError
from mrr_toolkit.verify import scenario_bounds


def design(robot: str, target: float, tolerance: float):
    """(seconds, bounds) of one auto design with the chain's tolerance set to ``tolerance``."""
    scenario = scenario_for(robot, preset="auto", target_error=target)
    model = robot_model(scenario.config)
    saved = loop_kernels.DECAY_TOLERANCE
    loop_kernels.DECAY_TOLERANCE = tolerance
    try:
        start = time.perf_counter()
        bounds = scenario_bounds(scenario, model)
        return time.perf_counter() - start, bounds
    finally:
        loop_kernels.DECAY_TOLERANCE = saved


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="paper_planar3")
    parser.add_argument("--target", type=float, default=0.05, help="target error [rad]")
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args(argv)
    if not 0.0 < args.target <= 1.0:  # nan fails too
        parser.error(f"--target = {args.target!r}: must be a number > 0 and <= 1 rad")
    if args.repeats < 1:
        parser.error(f"--repeats = {args.repeats}: must be >= 1")
    try:
        return _bench(args)
    except MRRError as exc:
        parser.error(str(exc))


def _bench(args) -> dict:
    shipped = loop_kernels.DECAY_TOLERANCE
    scenario = scenario_for(args.robot)  # warm-up: the model, the compiled kernels, caches
    scenario_bounds(scenario, robot_model(scenario.config))
    times = {"chained": [], "selected": []}
    result = {}
    for r in range(args.repeats):
        order = (("chained", shipped), ("selected", -1.0))
        for name, tolerance in (order if r % 2 == 0 else order[::-1]):
            seconds, bounds = design(args.robot, args.target, tolerance)
            times[name].append(seconds)
            result[name] = bounds
            print(f"{name:>8}: {seconds:6.2f} s, lambda "
                  f"{[round(j.gains.lam, 3) for j in bounds.joints]}, envelope max "
                  f"{[f'{j.max_error:.4g}' for j in bounds.certificate.joints]} rad")
    chained = np.concatenate([j.e_plant for j in result["chained"].certificate.joints])
    selected = np.concatenate([j.e_plant for j in result["selected"].certificate.joints])
    same = chained.shape == selected.shape
    out = {"robot": args.robot, "target": args.target,
           "chained_s": min(times["chained"]), "selected_s": min(times["selected"]),
           "speedup": min(times["selected"]) / min(times["chained"]),
           "lambda": [j.gains.lam for j in result["chained"].joints],
           "max_error_ratio": [a.max_error / b.max_error for a, b in zip(
               result["chained"].certificate.joints, result["selected"].certificate.joints)],
           "envelope_ratio_max": float(np.max(chained / selected)) if same else None,
           "envelope_ratio_min": float(np.min(chained / selected)) if same else None,
           "load_average": os.getloadavg()[0]}
    print(json.dumps(out))
    return out


if __name__ == "__main__":
    main()
