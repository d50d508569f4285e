"""Benchmark: how many candidates per second ``mrr-config explore`` screens, and the bounds time.

1. The screening of an exploration spec (default ``urdf/explore/arm5_2kg.yaml``, ``--samples``
   candidates sampled from it; certification and verification left out) on local worker
   processes, one per core, into a temporary folder: ``candidates_per_s`` (candidates screened
   per second of wall time), and the same on one worker for the parallel speed-up (on a
   quarter of the candidates, ``--no-single`` skips it).
2. When ``analysis/bench_bounds.py`` has ``bounds_scaling`` (the bounds' own benchmark), the
   screening-bound time at n = 3, 6, 12, 18 joint modules and its ratio to the reference
   algorithm, measured in this run.

Prints a table and, as its last line, JSON: {"spec", "candidates", "workers",
"candidates_per_s", "wall_s", "feasible", "cores_received" (CPU seconds of the workers per
wall second: below the workers when other work shares the machine),
"single_worker_candidates_per_s",
"parallel_speedup", "bounds": {...} or null, "cpu_count", "load_average_1min"}.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent


def _spec(path: Path, samples: int, seed: int):
    from mrr_toolkit.explore.spec import parse_spec
    from mrr_toolkit.schema import load_yaml

    data = dict(load_yaml(path))
    data["search"] = {**dict(data.get("search", {})), "method": "sample", "samples": samples,
                      "seed": seed}
    data["verify"] = {"certify": 0, "best": 0, "samples": 0}
    return parse_spec(data, str(path), path.parent)


def screening_rate(path: Path, samples: int, workers: int, seed: int = 1) -> dict:
    """Screen ``samples`` candidates of the spec on ``workers`` processes (a fresh folder)."""
    from mrr_toolkit.executor import LocalExecutor
    from mrr_toolkit.explore.run import explore

    spec = _spec(path, samples, seed)
    with tempfile.TemporaryDirectory(prefix="mrr-bench-explore-") as tmp, \
            LocalExecutor(workers) as ex:
        c0 = os.times()
        t0 = time.perf_counter()
        result = explore(spec, Path(tmp), ex)
        wall = time.perf_counter() - t0
    c1 = os.times()  # the pool has ended: its workers' CPU time is counted
    cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
    n = result.tally.count
    return {"candidates": n, "workers": workers, "wall_s": wall,
            "candidates_per_s": n / wall, "feasible": result.tally.feasible,
            "cores_received": cpu / wall}


def bounds_times() -> dict | None:
    """``bench_bounds.bounds_scaling()`` when it exists (n = 3, 6, 12, 18), else None."""
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    try:
        from bench_bounds import bounds_scaling  # noqa: PLC0415
    except ImportError:
        return None
    return bounds_scaling((3, 6, 12, 18))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--spec", default=str(REPO / "urdf" / "explore" / "arm5_2kg.yaml"))
    parser.add_argument("--samples", type=int, default=2000,
                        help="candidates to screen on all cores")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--no-single", action="store_true",
                        help="skip the one-worker run (no parallel speed-up)")
    parser.add_argument("--no-bounds", action="store_true", help="skip the bounds' times")
    args = parser.parse_args(argv)

    path = Path(args.spec)
    many = screening_rate(path, args.samples, args.workers)
    single = None
    if not args.no_single and args.workers > 1:
        single = screening_rate(path, max(32, args.samples // 4), 1)
    bounds = None if args.no_bounds else bounds_times()
    result = {"spec": path.name, **many,
              "single_worker_candidates_per_s": single["candidates_per_s"] if single else None,
              "parallel_speedup": (many["candidates_per_s"] / single["candidates_per_s"]
                                   if single else None),
              "bounds": bounds, "cpu_count": os.cpu_count(),
              "load_average_1min": os.getloadavg()[0]}
    print(f"explore {path.name}: {many['candidates']} candidates in {many['wall_s']:.1f} s on "
          f"{many['workers']} workers = {many['candidates_per_s']:.1f} candidates/s "
          f"({many['feasible']} feasible; the workers received {many['cores_received']:.2f} "
          "cores)")
    if single:
        print(f"  one worker: {single['candidates_per_s']:.1f} candidates/s; parallel speed-up "
              f"x{result['parallel_speedup']:.2f}")
    if bounds:
        times = bounds.get("bounds_s", {})
        ref = bounds.get("reference_s", {})
        for n in ("3", "6", "12", "18"):
            if n in times:
                extra = f", reference {ref[n] * 1e3:.1f} ms (x{ref[n] / times[n]:.1f})" \
                    if n in ref else ""
                print(f"  bounds n = {n:>2}: {times[n] * 1e3:8.1f} ms{extra}")
    print(f"  load average {result['load_average_1min']:.1f} on {os.cpu_count()} cores")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
