"""The bound report: everything the toolkit derives and checks for one robot, in one object.

:func:`build_report` runs the robot's scenario through the whole pipeline and gathers the results
in a :class:`Report`:

1. the robot: every module's datasheet values and mounting, a sketch of the configuration and the
   interactive Meshcat page (``view.html``, written beside the report);
2. the coupling terms of every pair (i, j) and triple (i, j, k): nominal, certified and sampled
   ranges, alignment error, and Property 1;
3. Property 2 (velocity and acceleration bounds) per joint and every rho with its origin;
4. the gains per joint and the preset or target that produced them;
5. verification: the predicted ultimate bound against the simulated worst case (with ``samples``,
   the worst over drawn friction), the verdict and its reasons, plots of the run;
6. optionally a torque-sensor sweep: the error against ripple, nonlinearity and delay;
7. reconfiguration, computed: the bounds re-derived with a module added on top and with a
   mounting changed, compared joint by joint with the robot's own.

``Report.as_dict()`` is what ``report.json`` holds; its ``bounds`` entry is exactly what
``mrr-config bounds --json`` writes for the same design inputs and its ``verify`` entry exactly what
``mrr-config verify --json`` writes for the same scenario. ``report.html`` and ``report.md`` are
rendered from that dictionary (:mod:`mrr_toolkit.report_render`), so every number they show is one
of the JSON's.

Files written into the output folder DIR, all together or none (:func:`write_report`):
``report.html`` (self-contained: inline CSS and SVG, no external reference; it links the sibling
``view.html``), ``report.md``, ``report.json``, ``view.html`` and ``figures/*.svg`` (the plots, for
the Markdown). Nothing else in DIR is touched.
"""

from __future__ import annotations

import dataclasses
import json
import os
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import __version__
from .catalog import Frame, JointModule, Kind, matrix_to_rpy, rpy_to_matrix
from .config import ModuleInstance, RobotConfig
from .errors import ConfigError, InputFileError, MRRError
from .files import Outputs
from .limits import DRAWS_MAX, current
from .scenario import Scenario, load_scenario, parse_scenario
from .verify import Verdict, prepare, verify

REPORT_FILES = ("report.html", "report.md", "report.json")
VIEW_FILE = "view.html"
FIGURE_DIR = "figures"
REPORT_VERSION = 1


@dataclass(frozen=True)
class SweepAxis:
    """One torque-sensor parameter of the sweep: values in scenario units, how to show them, and
    the joint whose error is plotted over time (the paper's choice: ripple on the last joint,
    Fig. 3; nonlinearity and delay on the first, Fig. 4-5)."""

    parameter: str
    unit: str
    values: tuple[float, ...]
    display_scale: float
    display_unit: str
    plotted_joint: str  # "first" or "last"


SWEEP = (
    SweepAxis("ripple", "fraction", (0.0, 0.02, 0.05, 0.10), 100.0, "%", "last"),
    SweepAxis("nonlinearity", "fraction of full scale", (0.0, 0.02, 0.05, 0.10), 100.0, "% FS",
              "first"),
    SweepAxis("delay", "s", (0.0, 0.001, 0.002, 0.005), 1000.0, "ms", "first"),
)


@dataclass(frozen=True)
class Figure:
    """One plot of the report: ``name`` (its file is ``figures/<name>.svg``), title, caption and
    the standalone SVG document."""

    name: str
    section: str
    title: str
    caption: str
    svg: str


@dataclass(frozen=True)
class Report:
    """Everything the report shows. See the module docstring; ``as_dict`` is ``report.json``.

    Attributes:
        robot: name, description, configuration file name, modules (datasheet values, mounts).
        bounds: ``BoundsReport.as_dict()`` of the scenario's design (``bounds --json``).
        verify: ``Verdict.as_dict()`` of the scenario (``verify --json``).
        sensor_sweep: per swept parameter, its values and each run's worst errors; or None.
        reconfiguration: the re-derived cases and which joints changed.
        commands: the ``mrr-config`` command lines that reproduce the numbers.
        figures: the plots (not in the JSON).
        view_html: the exported Meshcat page, or None when it could not be made (not in the JSON).
        notes: what the report could not do (e.g. no 3-D page), one sentence each.
    """

    robot: dict
    bounds: dict
    verify: dict
    sensor_sweep: dict | None
    reconfiguration: dict
    commands: dict
    figures: tuple[Figure, ...]
    view_html: str | None
    notes: tuple[str, ...] = ()
    stamp: dict = dataclasses.field(default_factory=dict)

    def as_dict(self) -> dict:
        return {
            "report_version": REPORT_VERSION, "toolkit_version": __version__, **self.stamp,
            "robot": self.robot, "bounds": self.bounds, "verify": self.verify,
            "sensor_sweep": self.sensor_sweep, "reconfiguration": self.reconfiguration,
            "commands": self.commands,
            "files": {"html": "report.html", "markdown": "report.md", "json": "report.json",
                      "view": VIEW_FILE if self.view_html is not None else None,
                      "figures": [f"{FIGURE_DIR}/{f.name}.svg" for f in self.figures]},
            "notes": list(self.notes),
        }

    def to_json(self) -> str:
        from .files import json_text  # noqa: PLC0415

        return json_text(self.as_dict())


# ------------------------------------------------------------------------------------ robot
def _frame(f: Frame) -> dict:
    return {"xyz": [float(x) for x in f.xyz], "rpy": [float(x) for x in f.rpy]}


def module_entry(m: ModuleInstance) -> dict:
    """The datasheet values and mounting of one module, JSON-ready (SI units)."""
    d = m.datasheet
    entry = {"id": m.id, "type": m.type, "kind": m.kind.value, "description": d.description,
             "mount": None if m.kind is Kind.BASE else _frame(m.mount)}
    if isinstance(d, JointModule):
        fr = d.friction
        entry.update({
            "mass": d.link.mass, "gear_ratio": d.gear_ratio, "rotor_inertia": d.rotor.inertia,
            "M": d.M, "motor_torque_limit": d.motor_torque_limit,
            "joint": dataclasses.asdict(d.joint),
            "rotor_misalignment": d.rotor.misalignment,
            "friction": {"nominal": dataclasses.asdict(fr.nominal),
                         "low": dataclasses.asdict(fr.low), "high": dataclasses.asdict(fr.high),
                         "rho_f": fr.rho_f},
            "sensor": dataclasses.asdict(d.sensor)})
    else:
        entry["mass"] = d.inertial.mass
    return entry


def robot_entry(config: RobotConfig) -> dict:
    return {"name": config.name, "description": config.description,
            "config": Path(config.source).name, "gravity": list(config.gravity),
            "joints": list(config.joint_names),
            "modules": [module_entry(m) for m in config.modules]}


def sketch_pose(robot) -> np.ndarray:
    """The configuration drawn in the report and in ``view.html`` [rad]: a fixed, readable pose."""
    pattern = np.resize([0.6, 0.8, 0.5], robot.n)
    return np.clip(pattern, robot.lower, robot.upper)


# --------------------------------------------------------------------------- reconfiguration
def _with_modules(config: RobotConfig, modules, name: str) -> RobotConfig:
    modules = tuple(dataclasses.replace(m, index=k) for k, m in enumerate(modules))
    return dataclasses.replace(config, modules=modules, name=name)


def _free_id(config: RobotConfig) -> str:
    taken = {m.id for m in config.modules}
    k = len(config.joint_modules) + 1
    while f"j{k}" in taken:
        k += 1
    return f"j{k}"


def _added_on_top(s: Scenario) -> tuple[Scenario, dict]:
    config = s.config
    top = config.joint_modules[-1]
    new = ModuleInstance(_free_id(config), top.datasheet, top.mount, 0)
    modules = list(config.modules)
    modules.insert(top.index + 1, new)
    extend = (lambda v: None if v is None else (*v, v[-1]))
    scenario = dataclasses.replace(
        s, config=_with_modules(config, modules, f"{config.name}_plus_{new.id}"),
        trajectories=(*s.trajectories, s.trajectories[-1]), q0=extend(s.q0), qd0=extend(s.qd0))
    return scenario, {
        "name": "add_on_top", "module": new.id, "first_changed_joint": len(config.joint_modules),
        "title": f"A module added on top: {new.id}",
        "change": f"a copy of {top.id} ({top.type}) mounted on {top.id}'s output flange as "
                  f"{top.id} is on its own, with {top.id}'s reference trajectory"}


def _remounted(s: Scenario, joint: int) -> tuple[Scenario, dict]:
    """The scenario with joint module ``joint`` (0-based) mounted turned by 90 degrees about the
    x axis of its mounting frame."""
    config = s.config
    m = config.joint_modules[joint]
    R = rpy_to_matrix(m.mount.rpy) @ rpy_to_matrix((np.pi / 2, 0.0, 0.0))
    mount = Frame(m.mount.xyz, tuple(float(x) for x in matrix_to_rpy(R)))
    modules = [dataclasses.replace(x, mount=mount) if x.id == m.id else x for x in config.modules]
    scenario = dataclasses.replace(s, config=_with_modules(config, modules,
                                                           f"{config.name}_remount_{m.id}"))
    where = "the top joint module" if joint == len(config.joint_modules) - 1 else "a middle one"
    return scenario, {
        "name": f"remount_{m.id}", "module": m.id, "first_changed_joint": joint,
        "title": f"Mounting of {m.id} changed ({where})",
        "change": f"{m.id}'s mounting turned by 90° about its x axis: rpy "
                  f"[{', '.join(f'{x + 0.0:.4g}' for x in m.mount.rpy)}] → "
                  f"[{', '.join(f'{round(x, 12) + 0.0:.4g}' for x in mount.rpy)}] rad"}


#: Keys of a joint's bounds that belong to the certificate, not to its controller: a module
#: added on top can move them (the sensors below read its load one sample late).
CERTIFICATE_KEYS = frozenset({"predicted_bound", "vel_bound", "accel_bound", "notes"})


def compare_joints(before: list[dict], after: list[dict], first_changed: int) -> dict:
    """Per joint of ``after``: unchanged, envelope (its controller unchanged bit for bit, only
    its certified envelope moved), changed (which keys of its bounds) or new; and whether every
    joint below ``first_changed`` (0-based) keeps its controller, bit for bit."""
    rows = []
    for i, b in enumerate(after):
        if i >= len(before):
            rows.append({"name": b["name"], "status": "new", "changed": [],
                         "predicted_bound": [None, b["predicted_bound"]],
                         "lambda": [None, b["gains"]["lambda"]]})
            continue
        a = before[i]
        keys = [k for k in b if a.get(k) != b[k]]
        status = ("unchanged" if not keys else
                  "envelope" if set(keys) <= CERTIFICATE_KEYS else "changed")
        rows.append({"name": b["name"], "status": status,
                     "changed": keys, "predicted_bound": [a["predicted_bound"],
                                                          b["predicted_bound"]],
                     "lambda": [a["gains"]["lambda"], b["gains"]["lambda"]]})
    below = rows[:first_changed]
    return {"joints": rows, "below": [r["name"] for r in below],
            "below_unchanged": all(r["status"] in ("unchanged", "envelope") for r in below)}


def reconfiguration(s: Scenario, bounds: dict) -> dict:
    """Re-derive the bounds for a module added on top and for changed mountings (the top joint
    module, and a middle one when there are three or more joints); compare per joint."""
    n = len(s.config.joint_modules)
    cases = [_added_on_top(s), _remounted(s, n - 1)]
    if n >= 3:
        cases.append(_remounted(s, 1))
    out = []
    for scenario, case in cases:
        try:
            after = prepare(scenario).bounds.as_dict()["joints"]
        except MRRError as exc:  # e.g. the added module cannot meet the target
            out.append({**case, "error": str(exc), "joints": [], "below": [],
                        "below_unchanged": None})
            continue
        out.append({**case, "error": None,
                    **compare_joints(bounds["joints"], after, case["first_changed_joint"])})
    return {"cases": out,
            "below_unchanged": all(c["below_unchanged"] is not False for c in out)}


# ------------------------------------------------------------------------------ sensor sweep
def _sweep_run(scenario: Scenario):
    """(verdict dict or None, why it could not be designed or None, t, e) of one sweep point."""
    try:
        verdict, _, run = verify(scenario)
    except MRRError as exc:  # e.g. auto gains cannot meet the target with this sensor
        return None, str(exc), np.zeros(0), np.zeros((0, len(scenario.config.joint_modules)))
    return verdict.as_dict(), None, run.t, run.e


def sensor_sweep(s: Scenario, overrides: dict, on_done: Callable[[], None] | None = None,
                 workers: int | None = None, executor=None):
    """Verify the scenario with every module's sensor ripple, nonlinearity, delay replaced by each
    value of :data:`SWEEP`, as ``mrr-config verify --sensor-ripple X`` does (gains and bounds
    derived for that sensor; a point whose gains cannot be designed is reported ``infeasible``
    with the reason). The points run on ``executor`` (a :class:`mrr_toolkit.executor.Executor`,
    e.g. a Dask cluster), else on ``workers`` local processes. Returns (JSON-ready summary,
    time series)."""
    jobs = []
    for axis in SWEEP:
        for v in axis.values:
            sensor = {**dict(overrides.get("sensor", {})), axis.parameter: v}
            jobs.append(parse_scenario(s.config, {**overrides, "sensor": sensor}))
    workers = workers or max(1, min(os.cpu_count() or 1, len(jobs)))
    results = []
    if workers == 1 and executor is None:
        for job in jobs:
            results.append(_sweep_run(job))
            if on_done:
                on_done()
    else:
        from .executor import LocalExecutor  # noqa: PLC0415

        pool = executor if executor is not None else LocalExecutor(workers)
        try:
            for r in pool.map(_sweep_run, jobs, in_flight=len(jobs)):
                results.append(r)
                if on_done:
                    on_done()
        finally:
            if executor is None:
                pool.close()
    names = list(s.config.joint_names)
    summary, series, k = [], {}, 0
    for axis in SWEEP:
        runs = []
        series[axis.parameter] = []
        for v in axis.values:
            verdict, why, t, e = results[k]
            k += 1
            if verdict is None:
                runs.append({"value": v, "verdict": "infeasible",
                             "max_abs_error": [None] * len(names),
                             "predicted_bound": [None] * len(names), "reasons": [why]})
            else:
                runs.append({"value": v, "verdict": verdict["verdict"],
                             "max_abs_error": [j["max_abs_error"] for j in verdict["joints"]],
                             "predicted_bound": [j["predicted_bound"] for j in verdict["joints"]],
                             "reasons": verdict["reasons"]})
            series[axis.parameter].append((t, e))
        joint = 0 if axis.plotted_joint == "first" else len(names) - 1
        summary.append({"parameter": axis.parameter, "unit": axis.unit,
                        "values": list(axis.values), "plotted_joint": names[joint],
                        "runs": runs})
    return {"ripple_mode": s.ripple_mode, "joints": names, "parameters": summary}, series


# ---------------------------------------------------------------------------------- figures
def make_figures(setup, run, verdict: dict, sweep: dict | None, series) -> tuple[Figure, ...]:
    from . import report_figures as rf  # noqa: PLC0415

    names = list(setup.robot.joint_names)
    bounds = [j["predicted_bound"] for j in verdict["joints"]]
    worst = " (nominal run; the table holds the worst over the drawn samples)" \
        if verdict["samples"] else ""
    figs = [
        Figure("robot", "robot", "The configuration",
               f"{setup.robot.name} at q = [{', '.join(f'{x:g}' for x in sketch_pose(setup.robot))}"
               "] rad: links, joint axes z_j and rotor axes z_mi (misalignment drawn 10 times).",
               rf.configuration_sketch(setup.robot, sketch_pose(setup.robot))),
        Figure("tracking", "verification", "Tracking errors",
               "Tracking error e = q - q_d of every joint at every plant step with its "
               + ("certified envelope (shaded: the bound on |e| along the reference, from the "
                  "datasheets alone)" if _envelopes(setup) is not None else
                  "predicted bound where it is finite (dashed; no certificate, so no envelope)")
               + f", like the paper's Fig. 2{worst}.",
               rf.tracking_figure(*_plant_error(run, setup), names, bounds,
                                  setup.scenario.transient, _envelopes(setup))),
        Figure("motor_torques", "verification", "Motor torques",
               f"Motor torques tau_i (motor side); dotted: each motor's limit, when in "
               f"range{worst}.",
               rf.torque_figure(run.t, run.tau, names,
                                [m.motor_torque_limit for m in setup.robot.modules],
                                "Motor torques (motor side)", "tau [N m]", "motor")),
        Figure("sensor_torques", "verification", "Sensor torques",
               "True joint-sensor torques tau_s,i; right: each sensor's peak |tau_s| against "
               "its full scale FS (red line: 100 %)"
               + ("; below: the reading's error, measured - true, with the bound d on it "
                  "(dotted; nonlinearity, ripple, noise and resolution; a delay adds to it "
                  "where the torque changes)" if _reading_error(run) else
                  "; the sensors are ideal here, every reading equals the true torque")
               + f"{worst}.",
               rf.sensor_figure(run.t, run.tau_s, run.tau_s_meas, names,
                                [j["sensor_full_scale"] for j in verdict["joints"]],
                                [j["rho"]["sensor_link_side"]
                                 for j in setup.bounds.as_dict()["joints"]])),
    ]
    if sweep is not None:
        for axis, entry in zip(SWEEP, sweep["parameters"]):
            joint = names.index(entry["plotted_joint"])
            figs.append(Figure(
                f"sweep_{axis.parameter}", "sweep", f"Sensor {axis.parameter}",
                (f"Left: the sensor-induced error e(t) - e_ideal(t) of {entry['plotted_joint']} "
                 f"for each sensor {axis.parameter} (e_ideal: the run with an ideal sensor, "
                 f"{axis.parameter} 0)" if axis.values[0] == 0
                 and entry["runs"][0]["verdict"] != "infeasible" else
                 f"Left: e(t) of {entry['plotted_joint']} for each sensor {axis.parameter}")
                + "; right: "
                "max |e| of every joint against it, with the predicted bounds (dashed), like the "
                f"paper's Fig. {({'ripple': 3, 'nonlinearity': 4, 'delay': 5})[axis.parameter]}.",
                rf.sweep_figure(axis.parameter, axis.unit, axis.values,
                                [t for t, _ in series[axis.parameter]],
                                [e for _, e in series[axis.parameter]], joint, names,
                                [r["max_abs_error"] for r in entry["runs"]],
                                [r["predicted_bound"] for r in entry["runs"]], axis.display_scale,
                                axis.display_unit)))
    return tuple(figs)


def export_view(robot) -> str:
    """The Meshcat page of ``robot`` at :func:`sketch_pose` (self-contained HTML text)."""
    from .view import open_viewer, show_robot  # noqa: PLC0415

    with open_viewer(0) as vis:
        show_robot(vis, robot, sketch_pose(robot))
        return vis.static_html()


# ---------------------------------------------------------------------------------- commands
def _default_reference(s: Scenario) -> bool:
    """Whether the scenario designs with what ``mrr-config bounds`` assumes: the paper's
    reference, no initial error, the datasheet sensors."""
    from .trajectory import CosineReference  # noqa: PLC0415

    return (all(t == CosineReference() for t in s.trajectories) and s.q0 is None
            and s.qd0 is None and not s.sensor)


_FLAGS = {"duration": "--duration", "rate": "--rate", "substeps": "--substeps",
          "variant": "--variant", "preset": "--preset", "target_error": "--target-error",
          "seed": "--seed", ("sensor", "ripple_mode"): "--ripple-mode",
          ("friction", "range_scale"): "--friction-scale"}


def override_flags(overrides: dict) -> list[str]:
    """The ``verify`` options that give these scenario overrides (None values: not given)."""
    flags = []
    for key, value in overrides.items():
        if value is None:
            continue
        if isinstance(value, dict):
            for sub, v in value.items():
                if v is not None:
                    flag = _FLAGS.get((key, sub), f"--{key}-{sub}".replace("_", "-"))
                    flags.append(f"{flag} {v!r}" if not isinstance(v, str) else f"{flag} {v}")
        elif key in _FLAGS:
            flags.append(f"{_FLAGS[key]} {value!r}" if not isinstance(value, str)
                         else f"{_FLAGS[key]} {value}")
    return flags


def commands_for(config_arg: str | None, catalog: str | None, s: Scenario,
                 overrides: dict, samples: int) -> dict:
    """The ``mrr-config`` command lines that give the report's numbers."""
    target = ["mrr-config"]
    head = [config_arg] if config_arg else []
    if catalog:
        head += ["--catalog", catalog]
    design = []
    if s.preset == "auto":
        design += ["--target-error", f"{s.target_error!r}"]
    if s.rate != 1000.0:
        design += ["--rate", f"{s.rate!r}"]
    extra = override_flags(overrides)
    return {
        "bounds": " ".join(target + ["bounds"] + head + design) if _default_reference(s)
        else None,
        "verify": " ".join(target + ["verify"] + head + extra
                           + ([f"--samples {samples}"] if samples else [])),
    }


# ------------------------------------------------------------------------------------ build
def build_report(config_arg: str | None, catalog: str | None = None, samples: int = 0,
                 sensor_sweep_on: bool = False, overrides: dict | None = None,
                 progress: Callable[[str, float], None] | None = None,
                 executor=None) -> tuple[Report, Verdict]:
    """Run everything the report shows; returns (Report, Verdict of the nominal scenario).

    ``overrides`` are scenario overrides as for ``load_scenario`` (e.g. ``{"duration": 2.0}``);
    ``progress(stage, fraction)`` is called as the work advances (fraction 0 to 1);
    ``executor`` (:class:`mrr_toolkit.executor.Executor`) runs the drawn samples and the sweep.
    """
    overrides = dict(overrides or {})
    if isinstance(samples, bool) or not isinstance(samples, int) or not 0 <= samples <= DRAWS_MAX:
        raise ConfigError(None, current().spelled("--samples", "samples"), samples,
                          f"must be a whole number from 0 to {DRAWS_MAX}")
    s = load_scenario(config_arg, overrides, catalog)
    weights = {"verify": 1.0 + 0.5 * samples, "sweep": 4.0 if sensor_sweep_on else 0.0,
               "reconfiguration": 1.5, "view": 1.0, "figures": 1.5}
    total = sum(weights.values())
    done = [0.0]

    def step(stage: str, amount: float) -> None:
        done[0] += amount
        if progress is not None:
            progress(stage, min(1.0, done[0] / total))

    def sim_progress(k, steps):  # control samples of every run, the drawn samples included
        if progress is not None:
            progress("simulating", min(1.0, (done[0] + weights["verify"] * k / steps) / total))

    step("simulating", 0.0)
    verdict, setup, run = verify(s, samples=samples, progress=sim_progress, executor=executor)
    step("verified", weights["verify"])
    verdict_d, bounds_d = verdict.as_dict(), setup.bounds.as_dict()
    sweep, series = None, None
    if sensor_sweep_on:
        runs = sum(len(a.values) for a in SWEEP)
        sweep, series = sensor_sweep(s, overrides, lambda: step("sensor sweep",
                                                                weights["sweep"] / runs),
                                     executor=executor)
    reconf = reconfiguration(s, bounds_d)
    step("reconfiguration", weights["reconfiguration"])
    notes = []
    try:
        view_html = export_view(setup.robot)
    except MRRError as exc:
        view_html = None
        notes.append(f"The 3-D view could not be exported: {exc}")
    step("3-D view", weights["view"])
    figures = make_figures(setup, run, verdict_d, sweep, series)
    step("figures", weights["figures"])
    report = Report(robot_entry(s.config), bounds_d, verdict_d, sweep, reconf,
                    commands_for(config_arg, catalog, s, overrides, samples), figures, view_html,
                    tuple(notes), input_stamp(config_arg, catalog, overrides))
    return report, verdict


def input_stamp(config_arg: str | None, catalog: str | None, overrides: dict | None) -> dict:
    """When the report was made (UTC) and a digest of what it was made from (the configuration
    file, the catalog, the options): two reports with the same digest came from the same inputs."""
    import datetime  # noqa: PLC0415
    import hashlib  # noqa: PLC0415

    from .resources import catalog_path, resolve_config  # noqa: PLC0415

    h = hashlib.sha256()
    for path in (resolve_config(config_arg), catalog if catalog is not None else catalog_path()):
        try:
            h.update(open(path, "rb").read())
        except OSError:
            h.update(str(path).encode())
    h.update(json.dumps(overrides or {}, sort_keys=True, default=str).encode())
    now = datetime.datetime.now(datetime.timezone.utc).replace(microsecond=0)
    return {"generated_utc": now.isoformat(), "inputs_sha256": h.hexdigest()}


# ------------------------------------------------------------------------------------ write
def _plant_error(run, setup):
    """(t [s], e [rad]) of the run at every plant step (at the samples if not recorded)."""
    if run.e_plant is None:
        return run.t, run.e
    s = setup.scenario
    return np.arange(run.e_plant.shape[0]) / (s.rate * s.substeps), run.e_plant


def _reading_error(run) -> bool:
    """Whether any sensor reading of the run differs from the true torque."""
    return bool(np.any(run.tau_s_meas != run.tau_s))


def _envelopes(setup):
    """Per joint (t [s], E [rad]) of the certified envelope, or None when not certified."""
    cert = setup.bounds.certificate
    if cert is None or not cert.certified:
        return None
    h = 1.0 / (cert.rate * cert.substeps)
    return [(np.arange(env.e_plant.size) * h, env.e_plant) for env in cert.joints]


def check_output_dir(out_dir: Path | str) -> Path:
    """Refuse an output folder that is a file, whose parent is missing, or whose ``figures`` is
    not a folder; nothing is written."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputFileError(out, "is a file: give a folder for the report")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise InputFileError(out, f"folder {parent} does not exist")
    if (out / FIGURE_DIR).exists() and not (out / FIGURE_DIR).is_dir():
        raise InputFileError(out / FIGURE_DIR, "is a file: the report keeps its plots in this "
                                               "folder; move it away")
    for name in (*REPORT_FILES, VIEW_FILE):
        if (out / name).is_dir():
            raise InputFileError(out / name, "is a folder: the report writes a file of this name")
    return out


def report_files(report: Report) -> dict[str, bytes]:
    """Every file of the report by its path relative to DIR."""
    from .report_render import render_html, render_markdown  # noqa: PLC0415

    files = {"report.json": report.to_json().encode("utf-8"),
             "report.md": render_markdown(report).encode("utf-8"),
             "report.html": render_html(report).encode("utf-8")}
    if report.view_html is not None:
        files[VIEW_FILE] = report.view_html.encode("utf-8")
    for f in report.figures:
        files[f"{FIGURE_DIR}/{f.name}.svg"] = f.svg.encode("utf-8")
    return files


def _owned_figure_names() -> set[str]:
    names = {"robot", "tracking", "motor_torques", "sensor_torques"}
    names |= {f"sweep_{a.parameter}" for a in SWEEP}
    return {f"{FIGURE_DIR}/{n}.svg" for n in names}


def owned_files() -> frozenset:
    """Every path (relative to DIR) a report may write; nothing else in DIR is touched."""
    return frozenset({*REPORT_FILES, VIEW_FILE} | _owned_figure_names())


def written_by_report(name: str, head: bytes) -> bool:
    """Whether a report folder's member ``name`` whose first bytes are ``head`` is one a report
    wrote (so it may be replaced): each kind by what a report puts at its start (the figures
    by their creator, :data:`mrr_toolkit.report_figures.SVG_CREATOR`)."""
    from .report_figures import SVG_CREATOR  # noqa: PLC0415

    if name == "report.md":
        return head.startswith(b"# Bound report: ")
    if name == "report.json":
        return re.match(rb'\{\s*"report_version"\s*:', head) is not None
    if name == "report.html":
        return head.startswith(b"<!DOCTYPE html>") and b"<title>Bound report: " in head
    if name == VIEW_FILE:
        return head.startswith(b"<!DOCTYPE html>") and b" - mrr-toolkit viewer</title>" in head
    return f"<dc:title>{SVG_CREATOR}</dc:title>".encode() in head


def declare_report_dir(outputs: Outputs, option: str, out_dir: Path | str):
    """Declare the report folder ``out_dir`` as an output of ``outputs`` (checked now); a
    member of it that a report did not write is refused, never replaced."""
    check_output_dir(out_dir)
    return outputs.folder(option, str(out_dir), "report", owned_files(), written_by_report)


def write_report(report: Report, out_dir: Path | str, inputs=()) -> list[Path]:
    """Write the report's files into ``out_dir``, all or none.

    Through :class:`~mrr_toolkit.files.Outputs`: everything is written to a temporary folder
    beside ``out_dir`` first. A new ``out_dir`` is that folder renamed; into an existing one each
    file is moved with ``os.replace``, and the report's own files that this report no longer has
    (``view.html``, a sweep plot) are removed. Nothing else in ``out_dir`` is touched. Returns the
    paths written.
    """
    with Outputs(inputs) as outputs:
        slot = declare_report_dir(outputs, current().spelled("-o", "out_dir"), out_dir)
        files = report_files(report)
        outputs.put(slot, files)
        outputs.commit()
    return [Path(out_dir) / rel for rel in files]


def report_command(config: str | None, catalog: str | None, out_dir: str, samples: int = 0,
                   sensor_sweep: bool = False, overrides: dict | None = None,
                   outputs: Outputs | None = None, slot=None, quiet: bool = False,
                   scheduler: str | None = None) -> Verdict:
    """``mrr-config report``: build the report and write it into ``out_dir``; returns the verdict.

    Bad input (an output that is a file, a missing parent folder, a bad configuration) raises
    :class:`MRRError` before anything is written. With ``outputs`` and its declared ``slot``, the
    files are only handed to it (the caller commits them together with its other outputs). A
    progress bar goes to stderr when it is a terminal, unless ``quiet``. ``scheduler``: the
    address of a Dask scheduler that runs the drawn samples and the sweep (default: local
    processes).
    """
    from .resources import resolve_config  # noqa: PLC0415

    own = outputs is None
    if own:
        outputs = Outputs([resolve_config(config), catalog])
        slot = declare_report_dir(outputs, current().spelled("-o", "out_dir"), out_dir)
    bar = None
    if sys.stderr.isatty() and not quiet:
        from tqdm import tqdm  # noqa: PLC0415

        bar = tqdm(total=100, desc="report", unit="%", leave=False, file=sys.stderr,
                   bar_format="{desc:<22} {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")

    def progress(stage: str, fraction: float) -> None:
        if bar is not None:
            bar.set_description_str(f"report: {stage}", refresh=False)
            bar.n = round(100 * fraction)
            bar.refresh()

    executor = None
    try:
        if scheduler is not None:
            from .executor import open_executor  # noqa: PLC0415

            executor = open_executor(scheduler)
        report, verdict = build_report(config, catalog, samples, sensor_sweep, overrides,
                                       progress, executor)
        outputs.put(slot, report_files(report))
        if own:
            outputs.commit()
    finally:
        if executor is not None:
            executor.close()
        if bar is not None:
            bar.close()
        if own:
            outputs.discard()
    return verdict
