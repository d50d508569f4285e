"""Study: is the certified envelope sound? Monte Carlo over robots, datasheets and draws.

For the built-in robots and for randomly generated configurations from the catalog (random
number of modules, mountings, gear ratios and rotor inertias, friction datasheets with the
nominal anywhere in its range and a spatial frequency of 2-60 per rad, sensor imperfections,
controller variant and control rate), the
certificate is derived once per configuration; then the closed loop runs with the nominal true
friction, with true friction at four corners of the datasheet box (the stickiest first), and
with true friction drawn within the datasheet (seeded, and the sensor noise with it). Every run of a certified configuration is checked against the envelope at every plant
step: a run that leaves it is a *violation*, the one thing that must never happen. Configurations
without a certificate are counted as such (their runs prove nothing either way).

Prints, per configuration, the runs, violations and bound / max|e| (median and range over joints
and runs; the median over joints for the nominal run; and against the largest max|e| any run
reached, the worst the datasheet showed), and as its last line the JSON summary; writes
``summary.json`` and ``table.md`` to ``--out`` (default ``out/soundness``, outside the tracked
docs; a file there that the study did not write is refused before any run). The JSON is strict:
a statistic without runs (a configuration with no certificate) is null.

    python analysis/soundness.py --configs 24 --runs 45      # >= 1000 runs, about 3 minutes
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np

MODULES = ("paper_joint_1", "paper_joint_2", "paper_joint_3")
ANGLES = (0.0, math.pi / 2, -math.pi / 2)
BUILT_IN = ("paper_planar3", "spatial_arm6", "spatial_arm7")


def _range(rng, low, width):
    a = float(rng.uniform(*low))
    return [round(a, 6), round(a + float(rng.uniform(*width)), 6)]


def random_config(seed: int) -> dict:
    """A random robot of the paper's module family, with its scenario (a YAML-ready dict)."""
    rng = np.random.default_rng([seed, 20261215])
    n = int(rng.integers(2, 5))
    modules = [{"type": "paper_base"}]
    for k in range(n):
        gear = round(float(rng.uniform(60.0, 200.0)), 3)
        M = float(rng.uniform(8.0, 50.0))
        fr = {"b": _range(rng, (0.5, 2.0), (0.05, 0.8)),
              "f_c": _range(rng, (0.5, 4.0), (0.1, 1.5)),
              "f_s": _range(rng, (0.5, 5.0), (0.1, 2.0)),
              "f_tau": _range(rng, (20.0, 150.0), (5.0, 60.0))}
        nominal = {p: round(float(rng.uniform(*r)), 6) for p, r in fr.items()}
        rpy = [float(rng.choice(ANGLES)) if rng.random() < 0.4 else 0.0 for _ in range(3)]
        modules.append({
            "type": str(rng.choice(MODULES)), "id": f"j{k + 1}",
            "mount": {"xyz": [0.0, 0.0, round(float(rng.uniform(0.0, 0.1)), 4)], "rpy": rpy},
            "overrides": {
                "gear_ratio": gear,
                "rotor": {"inertia": round(M / gear, 8),
                          "inertia_transverse": round(0.6 * M / gear, 8),
                          "misalignment": round(float(rng.uniform(0.0, 0.02)), 6)},
                "friction": {"nominal": nominal, "range": fr,
                             "rho_f": round(float(rng.uniform(0.05, 0.6)), 4),
                             # how fast friction may vary with position [1/rad]
                             "spatial_frequency": round(float(rng.uniform(2.0, 60.0)), 3)},
                "sensor": {"full_scale": 5000.0}}})
    scenario = {
        "duration": 3.0, "rate": float(rng.choice([500.0, 1000.0, 2000.0])),
        "variant": str(rng.choice(["paper", "paper", "paper", "no-sensor", "pd"])),
        "gains": {"preset": "paper"},
        "trajectory": {"type": "cosine", "amplitude": round(float(rng.uniform(0.3, 1.0)), 4),
                       "omega": round(float(rng.uniform(0.5, 1.5)), 4), "offset": 0.0},
        "sensor": {"noise": round(float(rng.uniform(0.0, 0.3)), 4),
                   "ripple": round(float(rng.uniform(0.0, 0.02)), 5),
                   "nonlinearity": round(float(rng.uniform(0.0, 0.01)), 5),
                   "delay": float(rng.choice([0.0, 0.001, 0.005])),
                   "resolution": float(rng.choice([0.0, 0.01]))},
        "seed": int(seed)}
    return {"name": f"random_{seed}", "gravity": [0.0, 0.0, float(rng.choice([0.0, -9.81]))],
            "modules": modules, "scenario": scenario}


#: Runs 1-4 of every configuration put the true friction at corners of its datasheet box (the
#: stickiest, the smoothest, and the two mixed ones) instead of a random draw.
CORNERS = ((1, 1, 1, 0), (0, 0, 0, 1), (1, 0, 1, 0), (0, 1, 1, 1))


def corner_friction(setup, corner) -> tuple:
    """True friction at a corner of every joint's datasheet box (``corner``: per parameter b,
    f_c, f_s, f_tau, 1 = the range's top), constant in position, with f_q at +rho_f (varying
    with position at 3 per rad, or the datasheet's spatial frequency if that is lower)."""
    from mrr_toolkit.plant import TrueFriction

    out = []
    for sheet in setup.robot.modules:
        fs = sheet.friction
        mean = np.where(np.array(corner) == 1, fs.high.as_array(), fs.low.as_array())
        out.append(TrueFriction(tuple(float(m) for m in mean), (0.0,) * 4, (1.0,) * 4,
                                (0.0,) * 4, float(fs.rho_f), min(3.0, fs.spatial_frequency),
                                0.0))
    return tuple(out)


def study_one(job) -> dict:
    """Certificate and runs of one configuration (built-in name or dict): its record."""
    from mrr_toolkit.catalog import load_catalog
    from mrr_toolkit.config import parse_config
    from mrr_toolkit.scenario import load_scenario, parse_scenario
    from mrr_toolkit.verify import check_run, draw_friction, prepare

    label, data, runs, duration = job
    start = time.perf_counter()
    try:
        if isinstance(data, str):
            s = load_scenario(data, {"duration": duration})
        else:
            s = parse_scenario(parse_config(data, f"<{label}>", load_catalog()))
        setup = prepare(s)
    except Exception as exc:  # noqa: BLE001 - a design the toolkit refuses is a result too
        return {"robot": label, "certified": False, "designed": False, "error": str(exc),
                "runs": 0, "violations": 0, "failures": 0, "ratios": [],
                "wall_s": time.perf_counter() - start}
    certified = setup.bounds.certified
    ratios, violations, failures = [], 0, 0
    nominal, worst = [], np.zeros(setup.robot.n)
    for k in range(runs):
        if k == 0:
            friction = None
        elif k <= len(CORNERS):
            friction = corner_friction(setup, CORNERS[k - 1])
        else:
            friction = draw_friction(setup, np.random.default_rng([k, 7]))
        run = setup.run(friction=friction, seed=s.seed * 1000 + k)
        checks, reasons = check_run(setup, run, friction)
        left = [r for r in reasons if "certified envelope" in r]
        violations += bool(left) and certified
        failures += bool(reasons) and not left
        if certified:
            ratios += [c.predicted_bound / c.max_abs_error for c in checks
                       if c.max_abs_error > 0]
            if k == 0:
                nominal = [c.predicted_bound / c.max_abs_error for c in checks
                           if c.max_abs_error > 0]
            if not reasons:
                worst = np.maximum(worst, [c.max_abs_error for c in checks])
    bound = [j.predicted_bound for j in setup.bounds.joints]
    worst_ratio = [b / w for b, w in zip(bound, worst) if w > 0] if certified else []
    return {"robot": label, "certified": bool(certified), "designed": True, "error": None,
            "variant": s.variant, "rate": s.rate, "joints": setup.robot.n, "runs": runs,
            "violations": int(violations), "failures": int(failures),
            "reasons": list(setup.bounds.certificate.reasons)[:1] if not certified else [],
            "interconnection_gain": _gain(setup.bounds.certificate),
            "ratios": ratios, "nominal_ratios": nominal, "worst_ratios": worst_ratio,
            "wall_s": time.perf_counter() - start}


def _gain(certificate):
    """The certificate's sensor interconnection gain, or None where it has none."""
    net = None if certificate is None else certificate.interconnection
    return None if net is None else float(net.gain)


def _median(values) -> float:
    return float(np.median(values)) if values else math.nan


def summarize(records: list[dict]) -> dict:
    per = []
    for r in records:
        q = np.array(r["ratios"], float)
        q = q[np.isfinite(q)]
        stat = (lambda f: float(f(q))) if q.size else (lambda f: math.nan)
        per.append({"robot": r["robot"], "certified": r["certified"], "runs": r["runs"],
                    "violations": r["violations"], "failures": r["failures"],
                    "ratio_median": stat(np.median), "ratio_min": stat(np.min),
                    "ratio_max": stat(np.max),
                    "nominal_median": _median(r.get("nominal_ratios")),
                    "worst_median": _median(r.get("worst_ratios")), "variant": r.get("variant"),
                    "rate": r.get("rate"), "interconnection_gain": r.get("interconnection_gain"),
                    "note": r["error"] or "; ".join(r.get("reasons", []))})
    certified = [p for p in per if p["certified"]]
    gains = [p["interconnection_gain"] for p in certified if p["interconnection_gain"] is not None]
    return {"study": "soundness", "configurations": len(per),
            "certified_configurations": len(certified),
            "runs": int(sum(p["runs"] for p in per)),
            "certified_runs": int(sum(p["runs"] for p in certified)),
            "violations": int(sum(p["violations"] for p in per)),
            "median_ratio_over_certified": float(np.median([p["ratio_median"]
                                                            for p in certified]))
            if certified else None,
            # Per configuration the median over joints of bound / max|e| of its nominal run, and
            # of bound / the largest max|e| any of its runs reached (the datasheet's worst seen).
            "median_nominal_ratio": float(np.nanmedian([p["nominal_median"] for p in certified]))
            if certified else None,
            "median_worst_ratio": float(np.nanmedian([p["worst_median"] for p in certified]))
            if certified else None,
            # The sensor interconnection's gain (mrr_toolkit.interconnection): the largest any
            # certified configuration had (from 1 up an envelope of this kind does not close).
            "largest_certified_gain": max(gains) if gains else None, "robots": per}


def table(summary: dict) -> str:
    lines = ["| robot | variant | rate [Hz] | certified | runs | violations | other failures "
             "| bound/max\\|e\\| all runs, median (min-max) | nominal run | worst run |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for p in summary["robots"]:
        ratio = (f"{p['ratio_median']:.2f} ({p['ratio_min']:.2f}-{p['ratio_max']:.2f})"
                 if p["certified"] else "-")
        nominal = f"{p['nominal_median']:.2f}" if p["certified"] else "-"
        worst = f"{p['worst_median']:.2f}" if p["certified"] else "-"
        lines.append(f"| {p['robot']} | {p['variant'] or '-'} | {p['rate'] or '-'} | "
                     f"{'yes' if p['certified'] else 'no'} | {p['runs']} | {p['violations']} | "
                     f"{p['failures']} | {ratio} | {nominal} | {worst} |")
    return "\n".join(lines) + "\n"


#: The files soundness.py writes into its ``--out`` folder.
OUTPUT_FILES = ("summary.json", "table.md")


def written_by_soundness(name: str, head: bytes) -> bool:
    """Whether an existing member of the ``--out`` folder is one this study wrote."""
    if name == "summary.json":
        return head.lstrip().startswith(b'{\n  "study": "soundness"')
    return head.startswith(b"| robot | variant | rate [Hz] | certified |")


def _json_safe(value):
    """``value`` with every non-finite float as None (strict JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def _count(low: int, text: str) -> int:
    """An argparse type: a whole number >= ``low``."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"{value} must be >= {low}")
    return value


def _seconds(text: str) -> float:
    """An argparse type: a finite duration > 0 [s]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"{value:g} must be a finite number of seconds > 0")
    return value


def main(argv=None) -> int:
    from mrr_toolkit.errors import MRRError
    from mrr_toolkit.files import Outputs

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--configs", type=lambda t: _count(0, t), default=24,
                    help="random configurations")
    ap.add_argument("--runs", type=lambda t: _count(1, t), default=45,
                    help="runs per configuration")
    ap.add_argument("--builtin-duration", type=_seconds, default=3.0,
                    help="simulated time of the built-in robots' runs [s]")
    ap.add_argument("--workers", type=lambda t: _count(1, t), default=2)
    ap.add_argument("--out", default="out/soundness", help="folder for summary.json, table.md")
    args = ap.parse_args(argv)
    out_dir = Path(args.out)
    outputs = Outputs()
    try:  # the folder is checked before the work: a user's file there is never replaced
        if not out_dir.parent.exists():  # the default out/: its parent folders, not it
            out_dir.parent.mkdir(parents=True)
        slot = outputs.folder("--out", str(out_dir), "study", OUTPUT_FILES,
                              written_by_soundness)
    except MRRError as exc:
        print(f"soundness.py: {exc}", file=sys.stderr)
        return 2
    jobs = [(name, name, args.runs, args.builtin_duration) for name in BUILT_IN]
    jobs += [(f"random_{k}", random_config(k), args.runs, None) for k in range(args.configs)]
    from tqdm import tqdm

    records = []
    with ProcessPoolExecutor(max_workers=args.workers) as pool:
        futures = [pool.submit(study_one, job) for job in jobs]
        with tqdm(total=len(futures), unit="config", file=sys.stderr) as bar:
            for f in as_completed(futures):
                records.append(f.result())
                bar.update()
    order = {job[0]: k for k, job in enumerate(jobs)}
    records.sort(key=lambda r: order[r["robot"]])
    summary = summarize(records)
    try:
        with outputs:
            outputs.put(slot, {"summary.json": json.dumps(_json_safe(summary), indent=2,
                                                          allow_nan=False) + "\n",
                               "table.md": table(summary)})
            outputs.commit()
    except MRRError as exc:
        print(f"soundness.py: {exc}", file=sys.stderr)
        return 2
    sys.stdout.write(table(summary))
    brief = {k: v for k, v in summary.items() if k != "robots"}
    brief["per_robot"] = {p["robot"]: [p["runs"], p["violations"], round(p["ratio_median"], 3),
                                       round(p["ratio_min"], 3)] for p in summary["robots"]}
    print(json.dumps(_json_safe(brief), allow_nan=False))
    return 1 if summary["violations"] else 0


if __name__ == "__main__":
    sys.exit(main())
