"""Study: reconfiguration with unchanged module controllers (the paper's claim of section 1 and 5).

The same module controllers, designed once from each module's datasheet and the bounds of the
modules below it, run on

* ``3 modules``: the paper robot ``paper_planar3`` (the reference),
* ``2 modules``: its top module removed,
* ``4 modules``: a fourth module (another ``paper_joint_3``, id j4) added on top,
* ``3 modules + payload`` and ``4 modules + payload``: a 5 kg payload (centre of mass 0.5 m along
  the last link) added to the last link at t = 9 s, which no controller is told about,

* the two 4-module robots again with 500 N m torque sensors instead of 200 N m (a diagnostic:
  with an ideal sensor its full scale enters no controller parameter, and the added module
  drives j1's and j2's sensors past 200 N m),

each with the paper's controller and, for contrast, its ``no-sensor`` variant (no tau_s feedback).
Checks: the parameters of every module controller (gains, robust and adaptive terms) are
identical in every configuration it appears in (its certified envelope may move: the sensor reads
the modules above one sample late); every joint's max|e| stays within its predicted bound; and
how much
a lower joint's error moves, max|e - e_ref|, against the 3-module run of the same variant.

Writes ``errors.png``, ``change.png``, ``table.csv``, ``table.md`` and ``summary.json`` to
``--out``
(default ``out/reconfiguration``, outside the tracked docs; ``--out docs/reconfiguration`` renews
those); prints the table and, as its last line, the JSON
summary.
"""

from __future__ import annotations

import argparse
import copy
import csv
import io
import json
import math
import os
import sys
import time
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import yaml  # noqa: E402
from PIL import Image  # noqa: E402

from mrr_toolkit.catalog import load_catalog  # noqa: E402
from mrr_toolkit.config import parse_config  # noqa: E402
from mrr_toolkit.progress import StudyProgress as Progress  # noqa: E402
from mrr_toolkit.resources import robots_dir  # noqa: E402
from mrr_toolkit.scenario import parse_scenario  # noqa: E402
from mrr_toolkit.verify import check_run, prepare  # noqa: E402

ROBOT = "paper_planar3"
REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "out" / "reconfiguration"  # outside the tracked docs
PAYLOAD = {"time": 9.0, "mass": 5.0, "com": [0.5, 0.0, 0.0]}
REFERENCE = "3 modules"
VARIANTS = ("paper", "no-sensor")
BIG_SENSOR = 500.0  # [N m] full scale of the diagnostic runs (the modules' sensors have 200)
URAD = 1e6
DPI = 100


def robot_data(name: str) -> dict:
    """A mutable copy of a built-in robot configuration as plain YAML data."""
    return copy.deepcopy(yaml.safe_load((robots_dir() / f"{name}.yaml").read_text("utf-8")))


def configurations(payload_time: float) -> dict:
    """label -> (robot data, scenario overrides)."""
    three = robot_data(ROBOT)
    two = copy.deepcopy(three)
    two["name"] = "paper_planar2"
    two["modules"] = two["modules"][:-1]
    four = copy.deepcopy(three)
    four["name"] = "paper_planar4"
    four["modules"].append({"type": "paper_joint_3", "id": "j4"})
    big = copy.deepcopy(four)
    for m in big["modules"][1:]:
        m["overrides"] = {"sensor": {"full_scale": BIG_SENSOR}}
    pay = {"payload_change": {**PAYLOAD, "time": payload_time}}
    return {REFERENCE: (three, {}), "2 modules": (two, {}), "4 modules": (four, {}),
            "3 modules + payload": (three, pay), "4 modules + payload": (four, pay),
            f"4 modules, {BIG_SENSOR:g} N m sensors": (big, {}),
            f"4 modules + payload, {BIG_SENSOR:g} N m sensors": (big, pay)}


def controller_fingerprint(setup) -> dict:
    """Per joint, everything its controller is made of, as comparable plain values."""
    out = {}
    for mod, jb in zip(setup.controller.modules, setup.bounds.joints):
        p = mod.params
        out[mod.name] = {"scalars": p.scalars.tolist(), "friction": p.friction.tolist(),
                         "channels": p.channels.tolist(), "torque_limit": mod.torque_limit,
                         "gains": repr(jb.gains)}
    return out


def run_all(duration: float | None, payload_time: float,
            progress: Progress | None = None) -> dict:
    """Every configuration with every controller variant: (label, variant) -> its record."""
    catalog = load_catalog()
    runs = {}
    for label, (data, overrides) in configurations(payload_time).items():
        config = parse_config(data, f"<{label}>", catalog)
        for variant in VARIANTS:
            ov = {**copy.deepcopy(overrides), "variant": variant}
            if duration is not None:
                ov["duration"] = duration
            t0 = time.perf_counter()
            setup = prepare(parse_scenario(config, ov))
            res = setup.run(progress=None if progress is None else progress.tick)
            checks, reasons = check_run(setup, res)
            runs[(label, variant)] = {
                "label": label, "variant": variant, "setup": setup, "res": res,
                "names": list(res.joint_names), "reasons": reasons,
                "wall": time.perf_counter() - t0, "sim_wall": res.wall_time,
                "max_abs_error": np.abs(res.e).max(axis=0),
                "rms_error": np.sqrt(np.mean(res.e ** 2, axis=0)),
                "predicted_bound": np.array([j.predicted_bound for j in setup.bounds.joints]),
                "max_sensor_torque": np.array([c.max_sensor_torque for c in checks]),
                "sensor_full_scale": np.array([c.sensor_full_scale for c in checks]),
                "fingerprint": controller_fingerprint(setup)}
            if progress is not None:
                progress.finished()
    for (label, variant), rec in runs.items():
        ref = runs[(REFERENCE, variant)]
        n = min(len(ref["res"].t), len(rec["res"].t))
        shared = [nm for nm in rec["names"] if nm in ref["names"]]
        rec["shared"] = shared
        rec["de"] = {nm: rec["res"].e[:n, rec["names"].index(nm)]
                     - ref["res"].e[:n, ref["names"].index(nm)] for nm in shared}
        rec["change_max"] = {nm: float(np.abs(d).max()) for nm, d in rec["de"].items()}
        rec["change_rel"] = {nm: rec["change_max"][nm]
                             / float(ref["max_abs_error"][ref["names"].index(nm)])
                             for nm in shared}
        rec["identical"] = {nm: rec["fingerprint"][nm] == ref["fingerprint"][nm]
                            for nm in shared}
        rec["within_bound"] = [bool(e <= b) for e, b in zip(rec["max_abs_error"],
                                                              rec["predicted_bound"])]
    return runs


# ------------------------------------------------------------------------------------ plots
def _save(fig, path: Path) -> None:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    buf.seek(0)
    Image.open(buf).convert("RGB").quantize(colors=256, method=Image.Quantize.FASTOCTREE).save(
        path, optimize=True)


def _legend_right(ax) -> None:
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _style(label: str) -> str:
    return ("--" if "payload" in label else "-") if "sensors" not in label else \
        ("-." if "payload" in label else ":")


def plot_errors(runs: dict, labels: list, path: Path, payload_time: float) -> None:
    names = max((runs[(lab, "paper")]["names"] for lab in labels), key=len)
    fig, axes = plt.subplots(len(names), 1, layout="constrained", sharex=True,
                             figsize=(11, 2.3 * len(names) + 0.8))
    for i, (ax, nm) in enumerate(zip(axes, names)):
        bounds = []
        for k, lab in enumerate(labels):
            rec = runs[(lab, "paper")]
            if nm not in rec["names"]:
                continue
            j = rec["names"].index(nm)
            bounds.append(rec["predicted_bound"][j])
            # the curves lie within a few µrad of each other: the first drawn wide and pale
            # beneath the others, so that none hides another
            wide = len(bounds) == 1  # the first curve of this joint
            ax.plot(rec["res"].t, rec["res"].e[:, j] * URAD, color=f"C{k}", ls=_style(lab),
                    lw=3.2 if wide else 0.9, alpha=0.45 if wide else 1.0, zorder=2 + k,
                    label=f"{lab}: max|e| = {rec['max_abs_error'][j] * URAD:.3f} µrad")
        ax.axvline(payload_time, color="0.5", lw=0.6, ls=":")
        ax.set_ylabel(f"{nm} error e [µrad]")
        finite = [b for b in bounds if math.isfinite(b)]
        lo, hi = min(finite, default=math.inf) * URAD, max(finite, default=math.inf) * URAD
        none = "; no certificate where a sensor is past its range" if len(finite) < len(
            bounds) else ""
        ax.set_title(f"joint {i + 1} ({nm}): certified bound "
                     + (f"±{lo:.1f} µrad in every certified configuration" if np.isclose(lo, hi)
                        else f"±{lo:.1f} to ±{hi:.1f} µrad over the configurations (its "
                        "envelope moves with what is above it; its controller does not)")
                     + none, fontsize=9, loc="left")
        ax.grid(alpha=0.3)
        _legend_right(ax)
    fig.suptitle("Reconfiguration with unchanged module controllers (paper's controller, eq. "
                 "26): position errors per joint;\ndashed: a 5 kg payload added to the last link "
                 f"at t = {payload_time:g} s (grey line); dotted, dash-dot: the 4-module robots "
                 f"with {BIG_SENSOR:g} N m sensors", fontsize=10)
    axes[-1].set_xlabel("time t [s]")
    _save(fig, path)


def plot_change(runs: dict, labels: list, path: Path, payload_time: float) -> None:
    ref = runs[(REFERENCE, "paper")]["names"]
    fig, axes = plt.subplots(len(ref), 2, layout="constrained", sharex=True, sharey="row",
                             figsize=(13, 2.4 * len(ref) + 0.9))
    for c, variant in enumerate(VARIANTS):
        for i, nm in enumerate(ref):
            ax = axes[i, c]
            for k, lab in enumerate(labels):
                if lab == REFERENCE:
                    continue
                rec = runs[(lab, variant)]
                if nm not in rec["de"]:
                    continue
                d = rec["de"][nm]
                # each curve thinner than the one before, on top of it: where two coincide
                # (the 500 N m sensors' runs and the 200 N m ones in range) both still show
                ax.plot(rec["res"].t[:len(d)], d * URAD, lw=max(0.8, 2.6 - 0.35 * k),
                        color=f"C{k}", ls=_style(lab), zorder=2 + k, label=lab)
            ax.axvline(payload_time, color="0.5", lw=0.6, ls=":")
            ax.grid(alpha=0.3)
            if c == 0:
                ax.set_ylabel(f"{nm}: e - e(3 modules)\n[µrad]")
            if i == 0:
                ax.set_title(f"{variant} controller" + (" (tau_s feedback, eq. 26)"
                                                        if variant == "paper" else
                                                        " (no tau_s feedback)"), fontsize=10)
        axes[-1, c].set_xlabel("time t [s]")
    handles, names = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=3, fontsize=8)
    fig.suptitle("How far each lower joint's error moves when the robot is reconfigured: error "
                 "minus the 3-module run of the same controller\n(same scale left and right; "
                 f"grey line: payload added at t = {payload_time:g} s; max values in table.md)",
                 fontsize=10)
    _save(fig, path)


# ------------------------------------------------------------------------------------ tables
COLUMNS = ("configuration", "variant", "joint", "max_abs_error_rad", "rms_error_rad",
           "predicted_bound_rad", "within_bound", "change_vs_3_modules_max_rad",
           "change_vs_3_modules_relative", "controller_identical_to_3_modules",
           "max_sensor_torque_Nm", "sensor_full_scale_Nm")


def table_rows(runs: dict) -> list[dict]:
    rows = []
    for rec in runs.values():
        for j, nm in enumerate(rec["names"]):
            shared = nm in rec["shared"]
            rows.append({
                "configuration": rec["label"], "variant": rec["variant"], "joint": nm,
                "max_abs_error_rad": f"{rec['max_abs_error'][j]:.4e}",
                "rms_error_rad": f"{rec['rms_error'][j]:.4e}",
                "predicted_bound_rad": f"{rec['predicted_bound'][j]:.4e}",
                "within_bound": rec["within_bound"][j],
                "change_vs_3_modules_max_rad": f"{rec['change_max'][nm]:.4e}" if shared else "",
                "change_vs_3_modules_relative": f"{rec['change_rel'][nm]:.4g}" if shared else "",
                "controller_identical_to_3_modules": rec["identical"][nm] if shared else "",
                "max_sensor_torque_Nm": f"{rec['max_sensor_torque'][j]:.4g}",
                "sensor_full_scale_Nm": f"{rec['sensor_full_scale'][j]:g}"})
    return rows


def markdown(runs: dict, duration: float, payload_time: float) -> str:
    names = max((r["names"] for r in runs.values()), key=len)
    head = (["configuration", "controller"] + [f"max\\|e\\| {nm}" for nm in names]
            + [f"change {nm}" for nm in names[:3]] + ["same controllers", "max tau_s j1 [N m]",
                                                        "verification"])
    # per joint, its largest certified bound over the configurations (one that has no
    # certificate, a sensor past its range, is said so in its row)
    bounds = [max((float(r["predicted_bound"][r["names"].index(nm)]) for r in runs.values()
                   if nm in r["names"]
                   and math.isfinite(r["predicted_bound"][r["names"].index(nm)])),
                  default=math.inf) for nm in names]
    lines = [f"{duration:g} s at 1 kHz, q_d = 1 - cos(πt/3) on every joint; payload: "
             f"{PAYLOAD['mass']:g} kg at {PAYLOAD['com']} m in the last link frame from t = "
             f"{payload_time:g} s. Errors in µrad (1e-6 rad); `change` = "
             "max\\|e - e(3 modules)\\| of the same controller variant; `same controllers` = "
             "every module controller's parameters identical to the 3-module robot's; torque "
             f"sensors have a 200 N m full scale ({BIG_SENSOR:g} N m in the diagnostic rows that "
             "say so). Largest certified bounds (µrad): "
             + ", ".join(f"{nm} {b * URAD:.2f}" for nm, b in zip(names, bounds)) + ".",
             "", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for rec in runs.values():
        cells = [rec["label"], rec["variant"]]
        for nm in names:
            if nm in rec["names"]:
                j = rec["names"].index(nm)
                flag = "" if rec["within_bound"][j] else " (above bound)"
                cells.append(f"{rec['max_abs_error'][j] * URAD:.4g}{flag}")
            else:
                cells.append("-")
        for nm in names[:3]:
            cells.append(f"{rec['change_max'][nm] * URAD:.3g}" if nm in rec["shared"] else "-")
        cells.append("yes" if all(rec["identical"].values()) else "NO")
        cells.append(f"{rec['max_sensor_torque'][0]:.4g}")
        cells.append("pass" if not rec["reasons"] else "fail: " + "; ".join(rec["reasons"]))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _l(a) -> list:
    """Rounded, with a value that is not finite (no certificate) as null: valid JSON."""
    return [float(f"{v:.5g}") if math.isfinite(v) else None
            for v in np.asarray(a, float).ravel()]


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated time [s] (default: the scenario's 18 s); the payload "
                             "arrives at half of it when shorter than 18 s")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="no progress bar (it shows only on a terminal anyway)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    payload_time = PAYLOAD["time"] if args.duration is None or args.duration >= 18.0 \
        else args.duration / 2
    labels = list(configurations(payload_time))
    progress = Progress("reconfiguration", len(labels) * len(VARIANTS), args.quiet)
    try:
        runs = run_all(args.duration, payload_time, progress)
    finally:
        progress.close()
    duration = float(runs[(REFERENCE, "paper")]["res"].t[-1])

    files = ["errors.png", "change.png", "table.csv", "table.md", "summary.json"]
    plot_errors(runs, labels, out / "errors.png", payload_time)
    plot_change(runs, labels, out / "change.png", payload_time)
    rows = table_rows(runs)
    with (out / "table.csv").open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)
    md = markdown(runs, duration, payload_time)
    (out / "table.md").write_text("# Reconfiguration: max\\|e\\| per joint per configuration\n\n"
                                  + md, encoding="utf-8")
    print(md)

    paper = {lab: runs[(lab, "paper")] for lab in labels}
    lower_change = {lab: max(r["change_rel"].values()) for lab, r in paper.items()
                    if lab != REFERENCE}
    claims = {
        "lower_controllers_identical": bool(all(all(r["identical"].values())
                                                for r in runs.values())),
        "all_within_predicted_bound": bool(all(all(r["within_bound"]) for r in runs.values())),
        "paper_all_within_predicted_bound": bool(all(all(r["within_bound"])
                                                     for r in paper.values())),
        "lower_joint_change_below_5pct_paper": bool(all(v < 0.05 for v in lower_change.values())),
        "lower_joint_change_below_5pct_paper_sensors_in_range": bool(all(
            v < 0.05 for lab, v in lower_change.items()
            if np.all(paper[lab]["max_sensor_torque"] <= paper[lab]["sensor_full_scale"]))),
        "sensor_full_scale_exceeded": {lab: [nm for nm, m, fs in zip(
            r["names"], r["max_sensor_torque"], r["sensor_full_scale"]) if m > fs]
            for lab, r in paper.items()},
    }
    wall = time.perf_counter() - start
    summary = {
        "study": "reconfiguration", "duration_s": duration, "payload": {**PAYLOAD,
                                                                       "time": payload_time},
        "configurations": labels, "variants": list(VARIANTS), "runs": len(runs),
        "wall_time_s": round(wall, 2),
        "sim_wall_time_s": round(sum(r["sim_wall"] for r in runs.values()), 2),
        "cpu_count": os.cpu_count(),
        "joints": {lab: r["names"] for lab, r in paper.items()},
        "predicted_bound": {lab: _l(r["predicted_bound"]) for lab, r in paper.items()},
        "max_abs_error": {v: {lab: _l(runs[(lab, v)]["max_abs_error"]) for lab in labels}
                          for v in VARIANTS},
        "change_vs_reference_max": {v: {lab: {nm: float(f"{x:.5g}") for nm, x in
                                              runs[(lab, v)]["change_max"].items()}
                                        for lab in labels} for v in VARIANTS},
        "change_vs_reference_relative_max": {
            v: {lab: float(f"{max(runs[(lab, v)]['change_rel'].values()):.4g}")
                for lab in labels} for v in VARIANTS},
        "controllers_identical": {lab: r["identical"] for lab, r in paper.items()},
        "max_sensor_torque": {lab: _l(r["max_sensor_torque"]) for lab, r in paper.items()},
        "verification_reasons": {f"{lab} / {v}": runs[(lab, v)]["reasons"]
                                 for lab in labels for v in VARIANTS},
        "claims": claims, "files": files,
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    print(json.dumps(summary))
    return summary


if __name__ == "__main__":
    main()
