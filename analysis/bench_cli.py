"""Benchmark: how fast the command line answers, and how well ``verify --samples`` scales.

1. ``mrr-config --help`` against a bare ``python -c pass``, both as fresh processes, paired (one of
   each per round, in alternating order, so that a busy machine slows both alike) over several
   rounds; the ratio is the median of the per-round ratios (target: at most 5). The import time
   of ``import mrr_toolkit`` is measured the same way.
2. The drawn samples of ``verify --samples N`` with 1 and with 2 worker processes, from one
   prepared setup (kernels compiled and loaded first), paired rounds, median ratio:
   ``speedup_samples``, the scaling of the parallel part (target: at least 1.8 on 2 cores);
   ``speedup_total`` adds the serial part (bounds, certificate and nominal run, ``verify_0_s``)
   to both.

Prints a table and, as its last line, JSON: {"help_ratio", "help_s", "python_s",
"import_ratio", "samples", "speedup_samples", "speedup_total", "cores_received_2_workers",
"cpu_count", "load_average_1min", "sched_autogroup", ...}: a load above the core count (other
work on the machine) makes the 2-worker figure meaningless, so it is printed beside it, with
the cores the two workers actually received (CPU seconds per wall second: 2 on an idle
2-core machine; about 1 when other sessions take the rest, where Linux shares the CPU per
session).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path


def _wall(argv: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(argv, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
    return time.perf_counter() - t0


def paired_ratio(command: list[str], baseline: list[str], rounds: int) -> tuple[float, float, float]:
    """(median ratio, median command wall [s], median baseline wall [s]) over ``rounds``."""
    _wall(command), _wall(baseline)  # warm the file cache
    ratios, a, b = [], [], []
    for k in range(rounds):
        if k % 2:
            tb, ta = _wall(baseline), _wall(command)
        else:
            ta, tb = _wall(command), _wall(baseline)
        ratios.append(ta / tb)
        a.append(ta)
        b.append(tb)
    return statistics.median(ratios), statistics.median(a), statistics.median(b)


def mrr_config_command() -> list[str]:
    """The installed console script beside this Python, else the module through this Python."""
    exe = Path(sys.executable).with_name("mrr-config")
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("mrr-config")
    if found:
        return [found]
    return [sys.executable, "-c", "import sys, mrr_config; sys.exit(mrr_config.main())"]


def samples_speedup(samples: int, duration: float | None, rounds: int) -> dict:
    """The drawn samples of ``verify`` on 1 and on 2 worker processes, from one prepared setup
    (what ``verify`` does after its nominal run), paired per round in alternating order; the
    speed-up is the median of the per-round ratios. Also the wall time of a whole ``verify``
    without samples [s] (the serial part)."""
    from mrr_toolkit.scenario import load_scenario  # noqa: PLC0415
    from mrr_toolkit.verify import _run_samples, _samples_in_parallel, prepare, verify  # noqa: PLC0415

    s = load_scenario(None, {"duration": duration})
    t = time.perf_counter()
    verify(s, samples=0)  # also compiles / loads every kernel
    serial = time.perf_counter() - t
    setup = prepare(s)
    seeds = [s.seed * 100003 + k + 1 for k in range(samples)]

    received = []  # cores the 2-worker runs got: CPU seconds of the workers per wall second

    def one() -> float:
        t0 = time.perf_counter()
        _run_samples(setup, seeds)
        return time.perf_counter() - t0

    def two() -> float:
        c0 = os.times()
        t0 = time.perf_counter()
        _samples_in_parallel(setup, seeds, 2, "pinocchio", None)
        wall = time.perf_counter() - t0
        c1 = os.times()
        cpu = (c1.children_user - c0.children_user) + (c1.children_system - c0.children_system)
        received.append(cpu / wall)
        return wall

    ratios, t1s, t2s = [], [], []
    for k in range(rounds):
        if k % 2:
            t2, t1 = two(), one()
        else:
            t1, t2 = one(), two()
        ratios.append(t1 / t2)
        t1s.append(t1)
        t2s.append(t2)
    t1, t2 = statistics.median(t1s), statistics.median(t2s)
    return {"samples": samples, "duration_s": s.duration, "verify_0_s": serial,
            "samples_1_worker_s": t1, "samples_2_workers_s": t2,
            "speedup_samples": statistics.median(ratios),
            "speedup_total": (serial + t1) / (serial + t2),
            "cores_received_2_workers": statistics.median(received)}


def _autogroup() -> bool | None:
    """Whether Linux shares the CPU per session (autogroup): then work of other sessions holds
    this one's workers to this session's share, however many there are."""
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rounds", type=int, default=15, help="paired rounds of --help")
    parser.add_argument("--samples", type=int, default=16,
                        help="drawn samples of verify (16: two workers start and prepare "
                             "their setup once, about 0.15 s, which 8 samples of 0.19 s each "
                             "do not amortise)")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated time of each run [s] (default: the scenario's, 18 s)")
    parser.add_argument("--repeat", type=int, default=3,
                        help="paired rounds of the samples on 1 and on 2 workers")
    args = parser.parse_args(argv)

    python = [sys.executable, "-c", "pass"]
    help_ratio, help_s, python_s = paired_ratio([*mrr_config_command(), "--help"], python,
                                                args.rounds)
    import_ratio, import_s, _ = paired_ratio([sys.executable, "-c", "import mrr_toolkit"],
                                             python, args.rounds)
    scaling = samples_speedup(args.samples, args.duration, args.repeat)
    result = {"help_ratio": help_ratio, "help_s": help_s, "python_s": python_s,
              "import_ratio": import_ratio, "import_s": import_s, **scaling,
              "cpu_count": os.cpu_count(), "load_average_1min": os.getloadavg()[0],
              "sched_autogroup": _autogroup()}
    print(f"mrr-config --help   {help_s * 1e3:7.1f} ms = {help_ratio:.2f} x python -c pass "
          f"({python_s * 1e3:.1f} ms; target <= 5)")
    print(f"import mrr_toolkit  {import_s * 1e3:7.1f} ms = {import_ratio:.2f} x python -c pass")
    print(f"verify, {scaling['duration_s']:g} s: no samples {scaling['verify_0_s']:.2f} s; "
          f"{args.samples} samples on 1 worker {scaling['samples_1_worker_s']:.2f} s, on 2 "
          f"{scaling['samples_2_workers_s']:.2f} s: samples x{scaling['speedup_samples']:.2f} "
          f"(target >= 1.8), whole command x{scaling['speedup_total']:.2f} "
          f"(load average {result['load_average_1min']:.1f} on {os.cpu_count()} cores; the 2 "
          f"workers received {scaling['cores_received_2_workers']:.2f} cores"
          f"{', CPU shared per session (autogroup)' if result['sched_autogroup'] else ''})")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
