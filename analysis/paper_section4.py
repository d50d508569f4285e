"""Study: the paper's section 4 (Fig. 2-5) on the default robot, plus a gear-ratio study and the
controller variants.

The default robot ``paper_planar3`` and its default scenario are section 4: the gains of eq. (38),
the friction b = 1.5 + 0.3 sin(10 q), ..., f_q = 0.5 sin(3 q), q_d = 1 - cos(pi t / 3) on every
joint, 18 s, a 1 kHz controller. Runs:

* Fig. 2: position errors of the three joints, ideal sensors.
* Fig. 3: joint 3 with 0, 1, 2, 5 % torque-sensor ripple (fraction of the reading, the library's
  default), and 5 % of full scale (200 N m) for comparison.
* Fig. 4: joint 1 with sensor nonlinearity 0, 1, 2, 5 % of full scale (200 N m).
* Fig. 5: joint 1 with sensor delays 0, 1, 2, 5, 10, 20, 50 ms.
* Gear ratio 50, 100, 200 with 5 % nonlinearity against an ideal sensor at the same gear ratio,
  two ways: rotor inertia I_m kept (M_i = I_m gamma grows with gamma) and M_i kept
  (I_m = M_i / gamma, so the controller's M_i and gains and the friction-induced error stay).
* The controller variants ``paper``, ``no-sensor`` and ``pd`` on Fig. 2's scenario.

The sensor-induced part of an error is ``e - e_ideal``: the run minus the run of the same robot
and scenario with an ideal sensor. Writes PNGs, ``table.csv``, ``table.md`` and ``summary.json``
to ``--out``
(default ``out/paper_section4``, outside the tracked docs; ``--out docs/paper_section4`` renews
those); prints the table and, as its last line, the JSON
summary.
"""

from __future__ import annotations

import argparse
import copy
import csv
import dataclasses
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
DEFAULT_OUT = REPO / "out" / "paper_section4"  # outside the tracked docs
FULL_SCALE = 200.0  # [N m], the paper's full scale; the scenario's sensor replaces the datasheet's
RIPPLES = (0.0, 0.01, 0.02, 0.05)
NONLINEARITIES = (0.0, 0.01, 0.02, 0.05)
DELAYS_MS = (0.0, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0)
FIG5_DELAYS_MS = (0.0, 1.0, 2.0, 5.0)
GEARS = (50.0, 100.0, 200.0)
GEAR_NL = 0.05
IDEAL = "Fig. 2: ideal sensor"
MOVING = {"type": "cosine", "amplitude": 1.0, "omega": math.pi / 3, "offset": 0.0}  # section 4
LATE_S = 1.0  # [s] "after the start": sensor-induced error from this time on
VARIANTS = ("paper", "no-sensor", "pd")
URAD = 1e6  # rad -> µrad for plots and the Markdown table
DPI = 100


def robot_data(name: str) -> dict:
    """A mutable copy of a built-in robot configuration as plain YAML data."""
    return copy.deepcopy(yaml.safe_load((robots_dir() / f"{name}.yaml").read_text("utf-8")))


def planned_runs() -> int:
    """How many runs :func:`main` makes: Fig. 2 and the variants, the joints moving alone, the
    ripple (of the reading, and of full scale), nonlinearity and delay levels, and the gear
    ratios (ideal and nonlinear sensor, two ways)."""
    return (len(VARIANTS) + 3 + (len(RIPPLES) - 1) + 1 + (len(NONLINEARITIES) - 1)
            + (len(DELAYS_MS) - 1) + 2 * 2 * len(GEARS))


class Runner:
    """Runs scenarios (robot data + scenario overrides) and keeps every result by label."""

    def __init__(self, duration: float | None, progress: Progress | None = None):
        self.duration = duration
        self.catalog = load_catalog()
        self.runs: dict[str, dict] = {}
        self.progress = progress

    def config(self, data: dict, label: str):
        return parse_config(data, f"<{label}>", self.catalog)

    def run(self, label: str, data: dict, overrides: dict, ideal: str | None = None,
            group: str = "", param=None, reference: list | None = None) -> dict:
        """Run one scenario; ``ideal`` names the run of the same robot with an ideal sensor.
        ``reference`` (per joint trajectories) replaces the reference after the controllers were
        designed for the scenario's own, so that the controllers stay the same."""
        ov = copy.deepcopy(overrides)
        if self.duration is not None:
            ov["duration"] = self.duration
        config = self.config(data, label)
        scenario = parse_scenario(config, ov)
        t0 = time.perf_counter()
        setup = prepare(scenario)
        if reference is not None:
            trajs = parse_scenario(config, {**ov, "trajectory": reference}).trajectories
            setup.scenario = dataclasses.replace(scenario, trajectories=trajs)
        res = setup.run(progress=None if self.progress is None else self.progress.tick)
        checks, reasons = check_run(setup, res)
        wall = time.perf_counter() - t0
        rec = {"label": label, "group": group, "param": param, "setup": setup, "res": res,
               "reasons": reasons, "wall": wall, "sim_wall": res.wall_time,
               "names": list(res.joint_names),
               "max_abs_error": np.abs(res.e).max(axis=0),
               "rms_error": np.sqrt(np.mean(res.e ** 2, axis=0)),
               "predicted_bound": np.array([j.predicted_bound for j in setup.bounds.joints]),
               "max_sensor_torque": np.array([c.max_sensor_torque for c in checks]),
               "ideal": ideal}
        sensor = {k: v for k, v in ov.get("sensor", {}).items() if k in ("ripple", "nonlinearity")}
        rec["predicted_bound_with_sensor"] = (self._bound_with_sensor(data, sensor, label)
                                              if any(sensor.values()) else rec["predicted_bound"])
        if ideal is not None:
            base = self.runs[ideal]["res"]
            n = min(len(base.t), len(res.t))
            de = res.e[:n] - base.e[:n]
            rec["de"] = de
            rec["sensor_induced_max"] = np.abs(de).max(axis=0)
            rec["sensor_induced_rms"] = np.sqrt(np.mean(de ** 2, axis=0))
            late = res.t[:n] >= min(LATE_S, res.t[n - 1] / 2)
            rec["sensor_induced_max_late"] = np.abs(de[late]).max(axis=0)
        else:
            rec["de"] = np.zeros_like(res.e)
            rec["sensor_induced_max"] = np.zeros(res.e.shape[1])
            rec["sensor_induced_rms"] = np.zeros(res.e.shape[1])
            rec["sensor_induced_max_late"] = np.zeros(res.e.shape[1])
        self.runs[label] = rec
        if self.progress is not None:
            self.progress.finished()
        return rec

    def _bound_with_sensor(self, data: dict, sensor: dict, label: str) -> np.ndarray:
        """The predicted bound with the scenario's sensor written into every module's datasheet
        (``prepare`` derives the bound from the datasheet only; the bound covers nonlinearity and
        ripple as fractions of full scale, not delay)."""
        d = copy.deepcopy(data)
        for m in d["modules"]:
            if self.catalog.raw(m["type"]).get("kind") == "joint":
                m.setdefault("overrides", {}).setdefault("sensor", {}).update(sensor)
        s = parse_scenario(self.config(d, label + " (sensor in datasheet)"),
                           {"duration": self.duration} if self.duration else {})
        return np.array([j.predicted_bound for j in prepare(s).bounds.joints])


def gear_label(gear: float, keep: str) -> str:
    return f"gear {gear:g}, {keep} kept, nonlinearity {GEAR_NL:.0%}"


def gear_data(gear: float, keep: str) -> dict:
    """The paper robot with every joint module's gear ratio set to ``gear``; ``keep`` = "I_m"
    (rotor inertia unchanged, M_i = I_m gamma scales) or "M" (M_i unchanged, I_m = M_i / gamma)."""
    data = robot_data(ROBOT)
    cat = load_catalog()
    for m in data["modules"]:
        sheet = cat.datasheet(m["type"])
        if getattr(sheet, "kind", None) is None or sheet.kind.value != "joint":
            continue
        ov = {"gear_ratio": gear}
        if keep == "M":
            im = sheet.M / gear
            ratio = sheet.rotor.inertia_transverse / sheet.rotor.inertia
            ov["rotor"] = {"inertia": im, "inertia_transverse": im * ratio}
        m["overrides"] = ov
    return data


# ------------------------------------------------------------------------------------ plots
def _save(fig, path: Path) -> None:
    """Save as a palette PNG (256 colours): line plots lose nothing visible and shrink 3-4x."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    buf.seek(0)
    Image.open(buf).convert("RGB").quantize(colors=256, method=Image.Quantize.FASTOCTREE).save(
        path, optimize=True)


def _legend_right(ax, **kw) -> None:
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def plot_fig2(rec: dict, alone: list, path: Path) -> None:
    """Fig. 2, and below it the part of each joint's error that comes from the lower joints'
    motion: the error minus the error of a run in which only that joint moves."""
    res = rec["res"]
    fig, (ax, a2) = plt.subplots(2, 1, layout="constrained", figsize=(11, 7), sharex=True,
                                 height_ratios=(3, 2))
    for i, name in enumerate(rec["names"]):
        ax.plot(res.t, res.e[:, i] * URAD, lw=0.9,
                label=f"joint {i + 1} ({name})\nmax|e| = {rec['max_abs_error'][i] * URAD:.2f} "
                      f"µrad\npredicted bound {rec['predicted_bound'][i] * URAD:.1f} µrad")
        other = alone[i]["res"]
        n = min(len(other.t), len(res.t))
        d = res.e[:n, i] - other.e[:n, i]
        a2.plot(res.t[:n], d * URAD, lw=0.8,
                label=f"joint {i + 1}: max {np.abs(d).max() * URAD:.3g} µrad; alone\nmax|e| = "
                      f"{alone[i]['max_abs_error'][i] * URAD:.2f} µrad")
    ax.set_ylabel("position error e = q - q_d [µrad]")
    ax.set_title("Fig. 2 (reproduced): position tracking errors of the three joints\n"
                 "paper_planar3, gains of eq. (38), q_d = 1 - cos(πt/3) on every joint, ideal "
                 "torque sensors", fontsize=10)
    _legend_right(ax, labelspacing=1.2)
    a2.set_title("Part due to the other joints' motion: e minus e of a run with the same "
                 "controllers in which only this joint moves (the others hold q_d = 0)",
                 fontsize=9, loc="left")
    a2.set_ylabel("e - e_alone [µrad]")
    a2.set_xlabel("time t [s]")
    _legend_right(a2)
    for x in (ax, a2):
        x.grid(alpha=0.3)
    _save(fig, path)


def plot_sensor_fig(recs: list, joint: int, title: str, path: Path, legend_fmt,
                    lower_groups: list, zoom: float | None = None) -> None:
    """Panels: the joint's error for every run; per group of runs their sensor-induced part
    e - e_ideal; optionally the first group again over the first ``zoom`` seconds."""
    color = {rec["label"]: f"C{k}" for k, rec in enumerate(recs)}
    panels = 1 + len(lower_groups) + (zoom is not None)
    fig, axes = plt.subplots(panels, 1, layout="constrained", figsize=(11, 2.5 * panels + 0.7))
    top = axes[0]
    # The curves of e lie within max|e - e_ideal| of each other, far less than a line's width:
    # the first (the ideal sensor) is drawn wide and pale beneath the others, dashed, so that
    # each can be seen; their differences are the panels below.
    styles = [dict(lw=3.2, alpha=0.45)] + [dict(lw=0.9, ls=ls) for ls in
                                           ("-", "--", "-.", ":", (0, (5, 1, 1, 1)))]
    for k, rec in enumerate(recs):
        res = rec["res"]
        top.plot(res.t, res.e[:, joint] * URAD, color=color[rec["label"]],
                 **styles[min(k, len(styles) - 1)], zorder=2 + k,
                 label=legend_fmt(rec) + f": max|e| = {rec['max_abs_error'][joint] * URAD:.3f} "
                                         "µrad")
    spread = max(rec["sensor_induced_max"][joint] for rec in recs) * URAD
    top.set_ylabel(f"joint {joint + 1} error e [µrad]")
    top.set_title(title, fontsize=10)
    top.set_xlabel("time t [s]")
    _legend_right(top, title=f"each within {spread:.3g} µrad of the first\n(the differences: "
                             "panels below)", title_fontsize=8, alignment="left")
    groups = [(g, None) for g in lower_groups]
    if zoom is not None:
        groups.append((lower_groups[0], zoom))
    for ax, (group, limit) in zip(axes[1:], groups):
        for k, rec in enumerate(group):  # the first (smallest) on top
            n = len(rec["de"])
            t = rec["res"].t[:n]
            keep = slice(None) if limit is None else t <= limit
            ax.plot(t[keep] * (1 if limit is None else 1e3), rec["de"][keep, joint] * URAD,
                    lw=0.8, color=color[rec["label"]], zorder=3 - 0.01 * k,
                    label=f"{legend_fmt(rec)}: max|e - e_ideal| = "
                          f"{rec['sensor_induced_max'][joint] * URAD:.3g} µrad")
        ax.set_ylabel("sensor-induced part\ne - e_ideal [µrad]")
        if limit is None:
            ax.set_xlabel("time t [s]")
        else:
            ax.set_xlabel("time t [ms] (start of the run, zoomed)")
        _legend_right(ax)
    for ax in axes:
        ax.grid(alpha=0.3)
    _save(fig, path)


def plot_gear(study: dict, runs: dict, path: Path) -> None:
    fig, (a1, a2) = plt.subplots(1, 2, layout="constrained", figsize=(12, 5.2))
    styles = {"M": ("-", "o", "M_i kept (I_m = M_i / γ)"),
              "I_m": ("--", "s", "I_m kept (M_i = I_m γ)")}
    g = np.array(GEARS)
    for keep, (ls, mk, what) in styles.items():
        for i in range(3):
            y = np.array(study[keep]["sensor_induced_max"])[:, i] * URAD
            a1.plot(g, y, ls=ls, marker=mk, color=f"C{i}", label=f"joint {i + 1}, {what}")
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xticks(g, [f"{x:g}" for x in g])
    a1.minorticks_off()
    a1.set_xlabel("gear ratio γ [-]")
    a1.set_ylabel("max |e - e_ideal| [µrad]")
    slope = {k: np.mean([np.polyfit(np.log(g), np.log(np.array(study[k]["sensor_induced_max"])
                                                      [:, i]), 1)[0] for i in range(3)])
             for k in styles}
    a1.set_title(f"Sensor nonlinearity {GEAR_NL:.0%} of 200 N m: sensor-induced error vs gear "
                 f"ratio\n(e_ideal: same robot, ideal sensor); log-log slope {slope['M']:.2f} "
                 f"(M_i kept), {slope['I_m']:.2f} (I_m kept)", fontsize=10)
    a1.grid(alpha=0.3, which="both")
    a1.legend(fontsize=7, ncol=2, loc="upper center", bbox_to_anchor=(0.5, -0.16),
              frameon=False)
    for gear in GEARS:
        rec = runs[gear_label(gear, "M")]
        a2.plot(rec["res"].t[:len(rec["de"])], rec["de"][:, 0] * URAD, lw=0.8,
                label=f"γ = {gear:g}: max {rec['sensor_induced_max'][0] * URAD:.3g} µrad")
    a2.set_xlabel("time t [s]")
    a2.set_ylabel("joint 1: e - e_ideal [µrad]")
    a2.set_title("Joint 1, M_i kept: sensor-induced error over time", fontsize=10)
    a2.grid(alpha=0.3)
    a2.legend(fontsize=8, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.16),
              frameon=False)
    _save(fig, path)


def plot_variants(recs: dict, path: Path) -> None:
    fig, axes = plt.subplots(3, 1, layout="constrained", figsize=(11, 7.5), sharex=True)
    for i, ax in enumerate(axes):
        for v in VARIANTS:
            rec = recs[v]
            ax.plot(rec["res"].t, rec["res"].e[:, i] * URAD, lw=0.8,
                    label=f"{v}: max|e| = {rec['max_abs_error'][i] * URAD:.2f} µrad,\n"
                          f"RMS {rec['rms_error'][i] * URAD:.2f} µrad")
        ax.set_ylabel(f"joint {i + 1} error e [µrad]")
        ax.grid(alpha=0.3)
        _legend_right(ax)
    axes[0].set_title("Controller variants on Fig. 2's scenario: paper (eq. 26, with tau_s "
                      "feedback), no-sensor (eq. 26 without\ntau_s feedback), pd (M_i a + nominal "
                      "friction only: no sensor, adaptive or robust terms)", fontsize=10)
    axes[-1].set_xlabel("time t [s]")
    _save(fig, path)


# ------------------------------------------------------------------------------------ tables
COLUMNS = ("scenario", "group", "param", "joint", "max_abs_error_rad", "rms_error_rad",
           "sensor_induced_max_rad", "sensor_induced_max_after_1s_rad", "sensor_induced_rms_rad",
           "predicted_bound_rad",
           "predicted_bound_with_sensor_rad", "within_bound", "max_sensor_torque_Nm")


def table_rows(runs: dict) -> list[dict]:
    rows = []
    for rec in runs.values():
        for i, name in enumerate(rec["names"]):
            bound = rec["predicted_bound_with_sensor"][i]
            rows.append({
                "scenario": rec["label"], "group": rec["group"],
                "param": "" if rec["param"] is None else rec["param"], "joint": name,
                "max_abs_error_rad": f"{rec['max_abs_error'][i]:.4e}",
                "rms_error_rad": f"{rec['rms_error'][i]:.4e}",
                "sensor_induced_max_rad": f"{rec['sensor_induced_max'][i]:.4e}",
                "sensor_induced_max_after_1s_rad": f"{rec['sensor_induced_max_late'][i]:.4e}",
                "sensor_induced_rms_rad": f"{rec['sensor_induced_rms'][i]:.4e}",
                "predicted_bound_rad": f"{rec['predicted_bound'][i]:.4e}",
                "predicted_bound_with_sensor_rad": f"{bound:.4e}",
                "within_bound": bool(rec["max_abs_error"][i] <= bound),
                "max_sensor_torque_Nm": f"{rec['max_sensor_torque'][i]:.4g}"})
    return rows


def write_csv(rows: list[dict], path: Path) -> None:
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=COLUMNS, lineterminator="\n")
        w.writeheader()
        w.writerows(rows)


def markdown(runs: dict, duration: float) -> str:
    head = ["scenario", "max\\|e\\| j1", "j2", "j3", "RMS e j1", "j2", "j3",
            "max\\|e - e_ideal\\| j1", "j2", "j3", "bound j1", "j2", "j3", "ideal run"]
    lines = [f"Paper robot, {duration:g} s at 1 kHz. All values in µrad (1e-6 rad). "
             "`bound` = the certified bound on \\|e\\| (the maximum of the envelope derived "
             "for the run's sensor: nonlinearity, ripple and delay included). "
             "`e - e_ideal` = this run minus the named ideal-sensor run.", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for rec in runs.values():
        cells = [rec["label"]]
        for key in ("max_abs_error", "rms_error", "sensor_induced_max",
                    "predicted_bound_with_sensor"):
            cells += [f"{x * URAD:.4g}" for x in rec[key]]
        cells.append(rec["ideal"] or "-")
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"Sensor delay, joint 1 (µrad): the sensor-induced part over the whole run and "
              f"from t = {LATE_S:g} s on (after the start-up transient).", "",
              "| delay [ms] | max\\|e\\| j1 | max\\|e - e_ideal\\| j1, whole run | "
              f"from {LATE_S:g} s | RMS (e - e_ideal) j1 |", "|---|---|---|---|---|"]
    for rec in runs.values():
        if rec["group"] in ("fig2", "delay"):
            d = 0.0 if rec["group"] == "fig2" else rec["param"]
            lines.append(f"| {d:g} | {rec['max_abs_error'][0] * URAD:.4g} | "
                         f"{rec['sensor_induced_max'][0] * URAD:.4g} | "
                         f"{rec['sensor_induced_max_late'][0] * URAD:.4g} | "
                         f"{rec['sensor_induced_rms'][0] * URAD:.4g} |")
    return "\n".join(lines) + "\n"


def _u(values, digits: int = 3) -> str:
    return ", ".join(f"{v * URAD:.{digits}g}" for v in values)


def _holds(flag: bool) -> str:
    return "**holds**" if flag else "**does not hold**"


def claims_markdown(sm: dict) -> str:
    """The claims of section 4 against the numbers of this run."""
    c, f2, rp, nl, dl, gr = (sm["claims"], sm["fig2"], sm["ripple"], sm["nonlinearity"],
                             sm["delay"], sm["gear"])
    gm, gi = gr["keep_M"], gr["keep_I_m"]
    me = f2["max_abs_error"]
    rip_share = rp["j3_sensor_induced_max"][-1] / rp["j3_max_abs_error"][0]
    nl_rise = nl["j1_max_abs_error"][-1] / nl["j1_max_abs_error"][0] - 1
    e = "max\\|e\\|"
    de = "max\\|e - e_ideal\\|"
    lines = [
        "## The claims of section 4, against these runs", "",
        f"- *A small increase in tracking errors at the upper joints* (Fig. 2): "
        f"{_holds(c['upper_joints_larger_error'])} in direction: {e} = {_u(me)} µrad for j1, "
        f"j2, j3 (x{me[1] / me[0]:.2g}, x{me[2] / me[1]:.2g}). The paper puts it down to the "
        "disturbance from the lower joints; here most of it comes from M_i = "
        f"{', '.join(f'{m:g}' for m in f2['M_i'])} kg m^2 with the same friction on every "
        "joint: each joint moving alone (same controllers) gives "
        f"{_u(f2['alone_max_abs_error'])} µrad, and the other joints' motion moves the error by "
        f"at most {_u(f2['from_lower_joints_max'])} µrad.",
        f"- *Lower ripple gives lower error* (Fig. 3, joint 3, ripple {rp['levels']} of the "
        f"reading): the sensor-induced part {de} = {_u(rp['j3_sensor_induced_max'])} µrad "
        f"{_holds(c['ripple_lower_gives_lower_sensor_error_j3'])}, but at 5 % it is "
        f"{rip_share:.1%} of the error, and {e} itself = {_u(rp['j3_max_abs_error'], 5)} µrad "
        f"{_holds(c['ripple_lower_gives_lower_max_error_j3'])} (it does not grow with ripple). "
        f"With 5 % of full scale: {de} = {_u(rp['full_scale_5pct_j3_sensor_induced_max'])} µrad, "
        f"{e} = {_u(rp['full_scale_5pct_j3_max_abs_error'], 4)} µrad.",
        f"- *Lower nonlinearity gives lower error* (Fig. 4, joint 1, {nl['levels']} of 200 N m): "
        f"{de} = {_u(nl['j1_sensor_induced_max'])} µrad "
        f"{_holds(c['nonlinearity_lower_gives_lower_sensor_error_j1'])}; {e} = "
        f"{_u(nl['j1_max_abs_error'], 4)} µrad "
        f"{_holds(c['nonlinearity_lower_gives_lower_max_error_j1'])} ({nl_rise:+.1%} at 5 %).",
        f"- *Larger delay gives larger error* (Fig. 5, joint 1, delays {dl['delays_ms']} ms): "
        f"{de} = {_u(dl['j1_sensor_induced_max'])} µrad "
        f"{_holds(c['delay_larger_gives_larger_sensor_error_j1'])}; {e} grows by at most "
        f"{max(dl['j1_relative_increase_of_max_abs_error']):.2g} (relative) "
        f"{_holds(c['delay_larger_gives_larger_max_error_j1'])}.",
        f"- *The controller compensates the errors due to sensor delay*: "
        f"{_holds(c['delay_compensated'])}: no run diverged and every one stayed within its "
        "predicted bound; most of the delay's effect is a start-up transient (Fig. 5, bottom): "
        f"from {LATE_S:g} s on {de} = {_u(dl['j1_sensor_induced_max_after_1s'])} µrad.",
        f"- *Higher gear ratio reduces the effect of sensor nonlinearity* "
        f"({gr['nonlinearity']:.0%} of 200 N m, gear {gr['ratios']}): "
        f"{_holds(c['higher_gear_reduces_nonlinearity_effect_M_kept'])}. Joint 1's {de} = "
        f"{_u([x[0] for x in gm['sensor_induced_max']])} µrad with M_i kept (the fair "
        "comparison: same controller and friction-induced error; log-log slope "
        f"{gm['loglog_slope_per_joint'][0]:.2f}; 1/gamma is -1), "
        f"{_u([x[0] for x in gi['sensor_induced_max']])} µrad with I_m kept (slope "
        f"{gi['loglog_slope_per_joint'][0]:.2f}: M_i grows with gamma as well).",
        f"- Every run within its predicted bound: {_holds(c['all_runs_within_bound'])}.",
    ]
    return "\n".join(lines) + "\n"


def _mono_increasing(x) -> bool:
    return bool(np.all(np.diff(np.asarray(x)) > 0))


def _mono_decreasing(x) -> bool:
    return bool(np.all(np.diff(np.asarray(x)) < 0))


def _l(a) -> list:
    return [float(f"{v:.5g}") for v in np.asarray(a, float).ravel()]


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=DEFAULT_OUT, help="output folder")
    parser.add_argument("--duration", type=float, default=None,
                        help="simulated time [s] (default: the scenario's 18 s)")
    parser.add_argument("-q", "--quiet", action="store_true",
                        help="no progress bar (it shows only on a terminal anyway)")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    out: Path = args.out
    out.mkdir(parents=True, exist_ok=True)
    progress = Progress("paper_section4", planned_runs(), args.quiet)
    try:
        summary, md = _study(Runner(args.duration, progress), out, start)
    finally:
        progress.close()
    print(md)
    print(json.dumps(summary))
    return summary


def _study(R: Runner, out: Path, start: float) -> tuple[dict, str]:
    """Every run, figure and table of the study into ``out``; returns the summary and the
    Markdown table."""
    base = robot_data(ROBOT)

    # Fig. 2 and the variants
    fig2 = R.run(IDEAL, base, {}, group="fig2")
    for v in VARIANTS[1:]:
        R.run(f"variant {v}", base, {"variant": v}, ideal=IDEAL, group="variant", param=v)
    variants = {"paper": fig2, **{v: R.runs[f"variant {v}"] for v in VARIANTS[1:]}}
    # Fig. 2's attribution: each joint moving alone, the others holding q_d = 0
    alone = []
    for k in range(3):
        traj = [dict(MOVING) if i == k else {"type": "cosine", "amplitude": 0.0}
                for i in range(3)]
        alone.append(R.run(f"only joint {k + 1} moving", base, {}, group="alone",
                           param=k + 1, reference=traj))
    # Fig. 3: ripple (fraction of the reading; and of full scale)
    for r in RIPPLES[1:]:
        R.run(f"ripple {r:.0%} of reading", base, {"sensor": {"ripple": r}}, ideal=IDEAL,
              group="ripple", param=r)
    R.run("ripple 5% of full scale", base,
          {"sensor": {"ripple": 0.05, "ripple_mode": "full_scale"}}, ideal=IDEAL,
          group="ripple_full_scale", param=0.05)
    # Fig. 4: nonlinearity (fraction of full scale)
    for nl in NONLINEARITIES[1:]:
        R.run(f"nonlinearity {nl:.0%} of FS", base, {"sensor": {"nonlinearity": nl}},
              ideal=IDEAL, group="nonlinearity", param=nl)
    # Fig. 5: delay
    for d in DELAYS_MS[1:]:
        R.run(f"delay {d:g} ms", base, {"sensor": {"delay": d * 1e-3}}, ideal=IDEAL,
              group="delay", param=d)
    # Gear ratio, two ways
    gear = {}
    for keep in ("M", "I_m"):
        gear[keep] = {"sensor_induced_max": [], "max_abs_error": [], "M": []}
        for g in GEARS:
            data = gear_data(g, keep)
            ideal = f"gear {g:g}, {keep} kept, ideal"
            R.run(ideal, data, {}, group=f"gear_keep_{keep}", param=g)
            rec = R.run(gear_label(g, keep), data, {"sensor": {"nonlinearity": GEAR_NL}},
                        ideal=ideal, group=f"gear_keep_{keep}", param=g)
            gear[keep]["sensor_induced_max"].append(rec["sensor_induced_max"])
            gear[keep]["max_abs_error"].append(rec["max_abs_error"])
            gear[keep]["M"].append([j.M for j in rec["setup"].bounds.joints])

    # ---- figures
    files = []

    def fname(name):
        files.append(name)
        return out / name

    plot_fig2(fig2, alone, fname("fig2_errors.png"))
    reading = [R.runs[f"ripple {r:.0%} of reading"] for r in RIPPLES[1:]]
    full = R.runs["ripple 5% of full scale"]
    plot_sensor_fig(
        [fig2, *reading, full], 2, "Fig. 3 (reproduced): position error of the third joint with "
        "torque sensor ripple (ripple locked to the rotor angle,\none period per rotor "
        "revolution; amplitude a fraction of the reading, and 5 % of the 200 N m full scale)",
        fname("fig3_ripple_joint3.png"),
        lambda r: ("0% (ideal)" if r["group"] == "fig2" else
                   f"{r['param']:.0%} of {'full scale' if 'full' in r['group'] else 'reading'}"),
        [reading, [full]])
    nl_recs = [fig2] + [R.runs[f"nonlinearity {nl:.0%} of FS"] for nl in NONLINEARITIES[1:]]
    plot_sensor_fig(
        nl_recs, 0, "Fig. 4 (reproduced): position error of the first joint with torque sensor "
        "nonlinearity (cubic end-point bow,\nlargest deviation a fraction of the 200 N m full "
        "scale)", fname("fig4_nonlinearity_joint1.png"),
        lambda r: "0% (ideal)" if r["group"] == "fig2" else f"{r['param']:.0%} of 200 N m",
        [nl_recs[1:]])
    delay_recs = [fig2] + [R.runs[f"delay {d:g} ms"] for d in FIG5_DELAYS_MS[1:]]
    plot_sensor_fig(
        delay_recs, 0, "Fig. 5 (reproduced): position error of the first joint with torque "
        "sensor delay", fname("fig5_delay_joint1.png"),
        lambda r: "no delay" if r["group"] == "fig2" else f"delay {r['param']:g} ms",
        [delay_recs[1:]], zoom=0.1)
    plot_gear(gear, R.runs, fname("gear_ratio_nonlinearity.png"))
    plot_variants(variants, fname("variants.png"))

    # ---- tables
    duration = float(fig2["res"].t[-1])
    rows = table_rows(R.runs)
    write_csv(rows, fname("table.csv"))
    md = markdown(R.runs, duration)
    files.append("table.md")

    # ---- claims
    alone_max = [alone[i]["max_abs_error"][i] for i in range(3)]
    from_lower = [float(np.abs(fig2["res"].e[:, i] - alone[i]["res"].e[:, i]).max())
                  for i in range(3)]
    rip = [fig2] + [R.runs[f"ripple {r:.0%} of reading"] for r in RIPPLES[1:]]
    nls = nl_recs
    dls = [fig2] + [R.runs[f"delay {d:g} ms"] for d in DELAYS_MS[1:]]
    delay_rel = [float(r["max_abs_error"][0] / fig2["max_abs_error"][0] - 1) for r in dls]
    claims = {
        "upper_joints_larger_error": bool(_mono_increasing(fig2["max_abs_error"])),
        "upper_joints_larger_error_when_moving_alone": bool(_mono_increasing(alone_max)),
        "ripple_lower_gives_lower_sensor_error_j3": _mono_increasing(
            [r["sensor_induced_max"][2] for r in rip]),
        "ripple_lower_gives_lower_max_error_j3": _mono_increasing(
            [r["max_abs_error"][2] for r in rip]),
        "nonlinearity_lower_gives_lower_sensor_error_j1": _mono_increasing(
            [r["sensor_induced_max"][0] for r in nls]),
        "nonlinearity_lower_gives_lower_max_error_j1": _mono_increasing(
            [r["max_abs_error"][0] for r in nls]),
        "delay_larger_gives_larger_sensor_error_j1": _mono_increasing(
            [r["sensor_induced_max"][0] for r in dls]),
        "delay_larger_gives_larger_max_error_j1": _mono_increasing(
            [r["max_abs_error"][0] for r in dls]),
        "delay_compensated": bool(all(r["res"].diverged is None and
                                      np.all(r["max_abs_error"] <= r["predicted_bound"])
                                      for r in dls)),
        "higher_gear_reduces_nonlinearity_effect_M_kept": _mono_decreasing(
            np.array(gear["M"]["sensor_induced_max"])[:, 0]),
        "higher_gear_reduces_nonlinearity_effect_I_m_kept": _mono_decreasing(
            np.array(gear["I_m"]["sensor_induced_max"])[:, 0]),
        "all_runs_within_bound": bool(all(r["within_bound"] for r in rows)),
    }
    gi = np.array(GEARS)
    slopes = {k: _l([np.polyfit(np.log(gi), np.log(np.array(v["sensor_induced_max"])[:, i]), 1)[0]
                     for i in range(3)]) for k, v in gear.items()}
    wall = time.perf_counter() - start
    summary = {
        "study": "paper_section4", "robot": ROBOT, "duration_s": duration,
        "runs": len(R.runs), "wall_time_s": round(wall, 2),
        "sim_wall_time_s": round(sum(r["sim_wall"] for r in R.runs.values()), 2),
        "cpu_count": os.cpu_count(),
        "fig2": {"joints": fig2["names"], "max_abs_error": _l(fig2["max_abs_error"]),
                 "rms_error": _l(fig2["rms_error"]),
                 "predicted_bound": _l(fig2["predicted_bound"]),
                 "alone_max_abs_error": _l(alone_max),
                 "from_lower_joints_max": _l(from_lower),
                 "M_i": _l([j.M for j in fig2["setup"].bounds.joints])},
        "ripple": {"levels": list(RIPPLES), "mode": "reading",
                   "j3_max_abs_error": _l([r["max_abs_error"][2] for r in rip]),
                   "j3_sensor_induced_max": _l([r["sensor_induced_max"][2] for r in rip]),
                   "full_scale_5pct_j3_max_abs_error":
                       _l(R.runs["ripple 5% of full scale"]["max_abs_error"][2]),
                   "full_scale_5pct_j3_sensor_induced_max":
                       _l(R.runs["ripple 5% of full scale"]["sensor_induced_max"][2])},
        "nonlinearity": {"levels": list(NONLINEARITIES), "full_scale_Nm": FULL_SCALE,
                         "j1_max_abs_error": _l([r["max_abs_error"][0] for r in nls]),
                         "j1_sensor_induced_max": _l([r["sensor_induced_max"][0] for r in nls]),
                         "j1_bound_with_sensor": _l([r["predicted_bound_with_sensor"][0]
                                                     for r in nls])},
        "delay": {"delays_ms": list(DELAYS_MS),
                  "j1_max_abs_error": _l([r["max_abs_error"][0] for r in dls]),
                  "j1_sensor_induced_max": _l([r["sensor_induced_max"][0] for r in dls]),
                  "j1_sensor_induced_max_after_1s": _l([r["sensor_induced_max_late"][0]
                                                        for r in dls]),
                  "j1_relative_increase_of_max_abs_error": _l(delay_rel)},
        "gear": {"ratios": list(GEARS), "nonlinearity": GEAR_NL, "reported": "M",
                 **{f"keep_{k}": {"M_i": _l(np.array(v["M"])),
                                  "sensor_induced_max": [_l(x) for x in v["sensor_induced_max"]],
                                  "max_abs_error": [_l(x) for x in v["max_abs_error"]],
                                  "loglog_slope_per_joint": slopes[k]}
                    for k, v in gear.items()}},
        "variants": {v: {"max_abs_error": _l(r["max_abs_error"]), "rms_error": _l(r["rms_error"]),
                         "diff_to_paper_max": _l(r["sensor_induced_max"])}
                     for v, r in variants.items()},
        "claims": claims,
        "files": files + ["summary.json"],
    }
    md += "\n" + claims_markdown(summary)
    (out / "table.md").write_text("# Paper section 4: tracking errors per scenario\n\n" + md,
                                  encoding="utf-8")
    (out / "summary.json").write_text(json.dumps(summary, indent=1) + "\n", encoding="utf-8")
    return summary, md


if __name__ == "__main__":
    main()
