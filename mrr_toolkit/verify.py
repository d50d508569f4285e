"""Verification: simulate the distributed controller and check the run against its bounds.

Checks, each a reason for a ``fail`` verdict:

* divergence (NaN or runaway), with the time and the joint;
* every joint's |e| at every plant step against its certified envelope
  (:mod:`mrr_toolkit.envelope`); max |e| after ``transient`` is reported beside the envelope's
  maximum (``predicted_bound``);
* the realised |qd| and |qdd| of every joint with joints above it against the Property 2
  bounds those joints were designed with;
* motor torques against the motor's limit (a saturated actuator voids the analysis);
* true sensor torques against the sensor's full scale.

``samples > 0`` repeats the run with true friction drawn within the datasheet ranges (seeded,
spread over the cores) and reports the worst case per joint: the check that the bounds are sound.
"""

from __future__ import annotations

import dataclasses
import math
import os
import time
from dataclasses import dataclass

import numpy as np

from .bounds import BoundsReport, derive_bounds
from .controller import DistributedController
from .model import RobotModel
from .plant import TrueFriction, paper_friction
from .scenario import Scenario
from .sensors import SensorModel
from .simulate import SimResult, simulate


@dataclass
class Setup:
    """A scenario made ready to run: model, bounds, controller, plant and sensor models."""

    scenario: Scenario
    robot: RobotModel
    bounds: BoundsReport
    controller: DistributedController
    friction: tuple
    sensors: tuple
    plant: str = "pinocchio"

    def run(self, friction=None, seed=None, progress=None) -> SimResult:
        """One closed-loop run on the setup's plant (``pinocchio``, or ``mujoco`` on the
        exported MJCF: a second engine that shares no dynamics code with the first)."""
        if self.plant == "mujoco":
            from .mujoco_plant import run_setup_mujoco  # noqa: PLC0415

            return run_setup_mujoco(self, friction, seed, progress)
        s = self.scenario
        payload = payload_inertia(s)
        self.controller.reset()
        return simulate(self.robot, self.controller, s.trajectories,
                        friction if friction is not None else self.friction, self.sensors,
                        s.duration, s.rate, s.substeps, s.q0, s.qd0,
                        s.seed if seed is None else seed, payload, progress=progress)


def _sensor_models(s: Scenario, robot: RobotModel) -> tuple:
    out = []
    for sheet in robot.modules:
        spec = dataclasses.replace(sheet.sensor, **dict(s.sensor))
        out.append(SensorModel(spec, s.ripple_mode, s.ripple_per_rev, s.ripple_frequency))
    return tuple(out)


def scenario_friction(s: Scenario, robot: RobotModel) -> tuple:
    """The true friction of the scenario: the section 4 law from each datasheet range, or the
    values the scenario gives (the same on every joint)."""
    if s.friction_given is not None:
        pairs, fq = s.friction_given
        out = []
        for sheet in robot.modules:
            omega = sheet.friction.spatial_frequency
            freq = min(10.0, omega) if s.friction_freq is None else s.friction_freq
            fq_freq = min(3.0, omega) if s.fq_freq is None else s.fq_freq
            out.append(TrueFriction(tuple(p[0] for p in pairs),
                                    tuple(p[1] * s.range_scale for p in pairs), (freq,) * 4,
                                    (0.0,) * 4, fq, fq_freq, 0.0))
        return tuple(out)
    out = []
    for sheet in robot.modules:
        f = paper_friction(sheet.friction, s.friction_freq, s.fq_freq)
        out.append(dataclasses.replace(f, amp=tuple(a * s.range_scale for a in f.amp)))
    return tuple(out)


def initial_error(s: Scenario, n: int) -> list:
    """Per joint (e(0) [rad], e_dot(0) [rad/s]) of the scenario's initial state."""
    if s.q0 is None and s.qd0 is None:
        return [(0.0, 0.0)] * n
    ref = [t.evaluate(0.0) for t in s.trajectories]
    q0 = s.q0 if s.q0 is not None else [float(r[0]) for r in ref]
    qd0 = s.qd0 if s.qd0 is not None else [float(r[1]) for r in ref]
    return [(q0[i] - float(ref[i][0]), qd0[i] - float(ref[i][1])) for i in range(n)]


def payload_inertia(s: Scenario):
    """The scenario's payload change as ``(time [s], pinocchio.Inertia)``, or None."""
    if s.payload_change is None:
        return None
    import pinocchio as pin  # noqa: PLC0415

    p = s.payload_change.inertial
    return (s.payload_change.time, pin.Inertia(p.mass, np.array(p.com), p.inertia_matrix()))


def scenario_bounds(s: Scenario, robot: RobotModel) -> BoundsReport:
    """The bounds and gains a scenario's controllers are designed with, and the certified
    envelope of the loop the scenario runs (its variant, rate, sensors, payload change)."""
    models = _sensor_models(s, robot)
    return derive_bounds(robot, reference=s.trajectories, preset=s.preset,
                         target_error=s.target_error, rate=s.rate,
                         initial_error=initial_error(s, robot.n),
                         sensors=[m.spec for m in models], duration=s.duration,
                         substeps=s.substeps, variant=s.variant, sensor_models=models,
                         payload_change=payload_inertia(s))


def prepare(s: Scenario, robot: RobotModel | None = None, plant: str = "pinocchio") -> Setup:
    """Model, bounds and controllers of a scenario (``robot`` reuses an existing model);
    ``plant``: the engine the runs use (``pinocchio`` or ``mujoco``)."""
    robot = robot if robot is not None else RobotModel.from_config(s.config)
    bounds = scenario_bounds(s, robot)
    controller = DistributedController.design(robot.modules, bounds, s.variant)
    return Setup(s, robot, bounds, controller, scenario_friction(s, robot),
                 _sensor_models(s, robot), plant)


@dataclass(frozen=True)
class JointCheck:
    """The measured worst case of one joint and what it is checked against (SI units)."""

    name: str
    max_abs_error: float
    rms_error: float
    predicted_bound: float
    max_velocity: float
    vel_bound: float
    max_acceleration: float
    accel_bound: float
    max_motor_torque: float
    motor_torque_limit: float
    max_sensor_torque: float
    sensor_full_scale: float
    envelope_use: float = math.nan

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Verdict:
    """The outcome of ``verify``: every reason, per joint numbers, and the ``status``:

    ``pass`` (the run stayed within its certified envelope and every check held), ``fail`` (a
    check failed: divergence, envelope exceeded, saturation, sensor range, datasheet), or
    ``not-certified`` (every check held, but no certificate covers what ran: the envelope's
    fixed point did not close, or a bound is not finite). ``passed`` is True for ``pass`` only.
    """

    robot: str
    passed: bool
    reasons: tuple[str, ...]
    joints: tuple[JointCheck, ...]
    scenario: dict
    wall_time_s: float
    samples: int = 0
    sim_time_s: float = 0.0
    status: str = ""
    run: SimResult | None = dataclasses.field(default=None, repr=False, compare=False)
    bounds: BoundsReport | None = dataclasses.field(default=None, repr=False, compare=False)

    def __post_init__(self):
        if not self.status:
            object.__setattr__(self, "status", "pass" if self.passed else "fail")

    def __str__(self) -> str:
        """The table ``mrr-config verify`` prints."""
        from .tables import format_verdict  # noqa: PLC0415

        return format_verdict(self)

    def __repr__(self) -> str:
        return (f"<Verdict {self.robot}: {self.status}, {len(self.joints)} joints, "
                f"{self.samples} samples, {len(self.reasons)} reasons>")

    def _repr_html_(self) -> str:
        from .tables import verdict_layout  # noqa: PLC0415

        return verdict_layout(self).html()

    def plot(self):
        """A Matplotlib Figure of the nominal run: tracking error [rad] at every plant step with
        its certified envelope, motor torques with their limits [N m], sensor readings [N m]
        (see :meth:`SimResult.plot`)."""
        if self.run is None:
            raise ValueError("this verdict carries no run to plot (verdicts from "
                             "mrr_toolkit.verify() carry the nominal run)")
        return self.run.plot(self.bounds, [j.motor_torque_limit for j in self.joints],
                             float(self.scenario.get("transient", 0.0)))

    def as_dict(self) -> dict:
        cert = None if self.bounds is None else self.bounds.certificate
        net = None if cert is None or cert.interconnection is None else cert.interconnection
        return {"robot": self.robot, "verdict": self.status,
                "reasons": list(self.reasons),
                "interconnection": None if net is None else net.as_dict(),
                "joints": [j.as_dict() for j in self.joints],
                "scenario": self.scenario, "samples": self.samples,
                "wall_time_s": self.wall_time_s, "simulated_s": self.sim_time_s}


def friction_outside_datasheet(robot: RobotModel, friction) -> list[str]:
    """Reasons why the true friction breaks the datasheet the bounds were derived from."""
    reasons = []
    names = ("b", "f_c", "f_s", "f_tau")
    for name, sheet, f in zip(robot.joint_names, robot.modules, friction):
        lo, hi = sheet.friction.low.as_array(), sheet.friction.high.as_array()
        for p in range(4):
            a, b = f.range_of(p)
            if a < lo[p] - 1e-12 or b > hi[p] + 1e-12:
                reasons.append(f"{name}: true {names[p]} varies over [{a:.4g}, {b:.4g}], outside "
                               f"the datasheet range [{lo[p]:.4g}, {hi[p]:.4g}] the bounds assume")
        omega = sheet.friction.spatial_frequency
        fast = max([abs(w) for w, a in zip(f.freq, f.amp) if a != 0]
                   + ([abs(f.fq_freq)] if f.fq_amp != 0 else []), default=0.0)
        if fast > omega * (1 + 1e-12):
            reasons.append(f"{name}: true friction varies with position at {fast:.4g} per rad, "
                           f"faster than the datasheet's spatial_frequency {omega:.4g} per rad "
                           "the bounds assume")
        if abs(f.fq_amp) > sheet.friction.rho_f + 1e-12:
            reasons.append(f"{name}: true |f_q| reaches {abs(f.fq_amp):.4g} N m, above rho_f = "
                           f"{sheet.friction.rho_f:.4g} N m")
    return reasons


def check_run(setup: Setup, run: SimResult, friction=None) -> tuple[list, list]:
    """(joint checks, reasons) of one run against the setup's bounds."""
    s, robot, b = setup.scenario, setup.robot, setup.bounds
    reasons = friction_outside_datasheet(robot, friction if friction is not None
                                         else setup.friction)
    if run.diverged is not None:
        t, joint, why = run.diverged
        reasons.append(f"diverged at t = {t:.3f} s on joint {joint}: {why}")
    after = run.t >= s.transient
    qdd = np.gradient(run.qd, run.t, axis=0) if len(run.t) > 2 else np.zeros_like(run.qd)
    ep = run.e_plant if run.e_plant is not None else run.e
    t_plant = np.arange(ep.shape[0]) / (s.rate * (s.substeps if run.e_plant is not None else 1))
    after_p = t_plant >= s.transient
    cert = b.certificate
    checks = []
    for i, name in enumerate(robot.joint_names):
        jb = b.joints[i]
        sheet = robot.modules[i]
        e = run.e[after, i] if after.any() else run.e[:, i]
        e_p = np.abs(ep[after_p, i] if after_p.any() else ep[:, i])
        use = math.nan
        if cert is not None and cert.certified:
            # The run against its envelope at every plant step, from t = 0 (a plant that
            # records only the control samples, MuJoCo's: at those).
            env = cert.joints[i].e_plant
            if run.e_plant is None:
                env = env[::s.substeps]
            m = min(env.size, ep.shape[0])
            ratio = np.abs(ep[:m, i]) / np.maximum(env[:m], 1e-300)
            use = float(ratio.max())
            if use > 1.0:
                k = int(ratio.argmax())
                reasons.append(f"{name}: |e| = {abs(ep[k, i]):.3e} rad at t = {t_plant[k]:.4f} s "
                               f"leaves its certified envelope {env[k]:.3e} rad")
        c = JointCheck(
            name=name, max_abs_error=float(e_p.max()),
            rms_error=float(np.sqrt(np.mean(e ** 2))), predicted_bound=jb.predicted_bound,
            max_velocity=float(np.abs(run.qd[:, i]).max()), vel_bound=jb.vel_bound,
            max_acceleration=float(np.abs(qdd[:, i]).max()), accel_bound=jb.accel_bound,
            max_motor_torque=float(np.abs(run.tau[:, i]).max()),
            motor_torque_limit=sheet.motor_torque_limit,
            max_sensor_torque=float(np.abs(run.tau_s[:, i]).max()),
            sensor_full_scale=sheet.sensor.full_scale, envelope_use=use)
        checks.append(c)
        if not c.max_abs_error <= c.predicted_bound:
            reasons.append(f"{name}: max|e| = {c.max_abs_error:.3e} rad exceeds its predicted "
                           f"bound {c.predicted_bound:.3e} rad")
        if i < robot.n - 1:
            if not c.max_velocity <= c.vel_bound:
                reasons.append(f"{name}: |qd| reached {c.max_velocity:.4g} rad/s, above the "
                               f"{c.vel_bound:.4g} rad/s the joints above assume")
            if not c.max_acceleration <= c.accel_bound:
                reasons.append(f"{name}: |qdd| reached {c.max_acceleration:.4g} rad/s^2, above "
                               f"the {c.accel_bound:.4g} rad/s^2 the joints above assume")
        if c.max_motor_torque >= c.motor_torque_limit * (1 - 1e-12):
            reasons.append(f"{name}: motor torque saturated at its limit "
                           f"{c.motor_torque_limit:g} N m")
        if c.max_sensor_torque > c.sensor_full_scale:
            reasons.append(f"{name}: sensor torque {c.max_sensor_torque:.4g} N m beyond its "
                           f"full scale {c.sensor_full_scale:g} N m")
    return checks, reasons


def draw_friction(setup: Setup, rng: np.random.Generator) -> tuple:
    """True friction drawn within each datasheet range (scaled by the scenario's range_scale):
    a random mean, an amplitude that keeps the parameter in range, a random spatial frequency
    (1 per rad up to the datasheet's ``spatial_frequency``) and phase; f_q within +-rho_f (up
    to 10 per rad)."""
    out = []
    s = setup.scenario
    for sheet in setup.robot.modules:
        fs = sheet.friction
        low, high = fs.low.as_array(), fs.high.as_array()
        mid, half = 0.5 * (low + high), 0.5 * (high - low) * s.range_scale
        lo, hi = np.maximum(mid - half, 0.0), mid + half
        mean = rng.uniform(lo, hi)
        amp = rng.uniform(0, np.minimum(mean - lo, hi - mean))
        omega = fs.spatial_frequency
        out.append(TrueFriction(tuple(mean), tuple(amp),
                                tuple(rng.uniform(min(1.0, omega), omega, 4)),
                                tuple(rng.uniform(0, 2 * math.pi, 4)),
                                float(rng.uniform(0, fs.rho_f)),
                                float(rng.uniform(min(1.0, omega), min(10.0, omega))),
                                float(rng.uniform(0, 2 * math.pi))))
    return tuple(out)


#: A worker reports its progress after at least this fraction of a run [-].
_REPORT_EVERY = 0.02
_progress_queue = None  # in a worker process: where it reports (set by _init_worker)


def _init_worker(queue) -> None:
    global _progress_queue  # noqa: PLW0603 - one per worker process, set once at its start
    _progress_queue = queue


def _run_samples(setup: Setup, seeds, report=None) -> list:
    """(joint checks, reasons) of one run per seed on ``setup``; ``report(steps)`` is called
    with the control samples simulated so far (all runs of this call)."""
    out = []
    steps = int(round(setup.scenario.duration * setup.scenario.rate)) + 1
    for n, seed in enumerate(seeds):
        friction = draw_friction(setup, np.random.default_rng(seed))
        last = [0]

        def tick(k, _steps, n=n, last=last):
            if report is not None and k - last[0] >= _REPORT_EVERY * steps:
                last[0] = k
                report(n * steps + k)

        run = setup.run(friction=friction, seed=seed, progress=tick)
        out.append(check_run(setup, run, friction))
        if report is not None:
            report((n + 1) * steps)
    return out


def _sample_worker(args):
    """One task's share of the drawn samples: the worker rebuilds the setup once per
    configuration from the bounds the parent derived (the certificate is not derived again;
    it is kept in the worker for the next task of the same run), then runs every seed."""
    from .assemble import robot_model_fast  # noqa: PLC0415
    from .executor import worker_cache  # noqa: PLC0415

    token, scenario, bounds, seeds, plant, worker = args

    def make() -> Setup:
        robot = robot_model_fast(scenario.config)  # the same model, without xacro
        return Setup(scenario, robot, bounds,
                     DistributedController.design(robot.modules, bounds, scenario.variant),
                     scenario_friction(scenario, robot), _sensor_models(scenario, robot), plant)

    setup = worker_cache(("verify-setup", token), make)
    queue = _progress_queue
    report = None if queue is None else (lambda done: queue.put((worker, done)))
    return _run_samples(setup, seeds, report)


def _samples_in_parallel(setup: Setup, seeds: list, workers: int, plant: str, progress,
                         executor=None) -> list:
    """The runs of ``seeds`` over ``workers`` processes, one chunk each, or on ``executor``
    (a :class:`mrr_toolkit.executor.Executor`: a Dask cluster gets several chunks per worker,
    each worker preparing the setup once); in seed order whatever the split.
    ``progress(steps)`` is called from this process with the control samples simulated by all
    workers so far (as they advance on local processes, per finished chunk on Dask)."""
    import multiprocessing  # noqa: PLC0415
    import queue as queues  # noqa: PLC0415
    import uuid  # noqa: PLC0415

    from .executor import LocalExecutor  # noqa: PLC0415

    token = uuid.uuid4().hex
    steps = int(round(setup.scenario.duration * setup.scenario.rate)) + 1
    q = None
    own = executor is None
    if own:
        q = multiprocessing.get_context().Queue() if progress is not None else None
        executor = LocalExecutor(workers, initializer=_init_worker, initargs=(q,))
    parts = executor.workers if executor.kind == "local" else 4 * executor.workers
    parts = max(1, min(parts, len(seeds)))
    chunks = [(token, setup.scenario, setup.bounds, seeds[w::parts], plant, w)
              for w in range(parts)]
    done = [0] * parts
    results = [None] * parts
    try:
        futures = {executor.submit(_sample_worker, c): w for w, c in enumerate(chunks)}
        pending = set(futures)
        while pending:
            finished, pending = _wait(executor, pending)
            for f in finished:
                w = futures[f]
                results[w] = f.result()
                done[w] = steps * len(chunks[w][3])
            if q is not None:
                while True:
                    try:
                        w, n = q.get_nowait()
                    except queues.Empty:
                        break
                    done[w] = max(done[w], n)
            if progress is not None:
                progress(sum(done))
    finally:
        if own:
            executor.close()
    ordered = [None] * len(seeds)
    for w, chunk in enumerate(results):
        for k, result in enumerate(chunk):
            ordered[w + k * parts] = result
    return ordered


def _wait(executor, pending: set) -> tuple[set, set]:
    """The finished futures of ``pending`` (waiting at most 0.2 s, to relay progress)."""
    if executor.kind == "local":
        from concurrent.futures import FIRST_COMPLETED, wait  # noqa: PLC0415

        return wait(pending, timeout=0.2, return_when=FIRST_COMPLETED)
    return executor._wait_any(pending, timeout=0.2)  # noqa: SLF001 - the executor's own wait


def _merge(all_checks: list, all_reasons: list, n: int) -> tuple:
    """Per joint the worst of every run's checks; every run's reasons, labelled by run."""
    worst = []
    for i in range(n):
        rows = [c[i] for c in all_checks]
        pick = {f.name: (max(getattr(r, f.name) for r in rows)
                         if isinstance(getattr(rows[0], f.name), float) else getattr(rows[0], f.name))
                for f in dataclasses.fields(JointCheck)}
        worst.append(JointCheck(**pick))
    reasons = []
    for k, rs in enumerate(all_reasons):
        reasons += [f"{'nominal run' if k == 0 else f'sample {k}'}: {r}" for r in rs]
    return worst, reasons


def verify(s: Scenario, samples: int = 0, progress=None, workers: int | None = None,
           plant: str = "pinocchio", executor=None):
    """Simulate, check, and (with ``samples``) repeat over drawn friction; returns
    (Verdict, Setup, SimResult of the nominal run). ``plant``: ``pinocchio`` (the exact plant
    the certificate models) or ``mujoco`` (the exported MJCF, a cross-check).

    ``progress(done, total)``: control samples simulated so far over every run (the nominal
    one and the drawn samples), called as they advance and with ``done == total`` at the end.
    The drawn samples run over ``workers`` processes (default: one per core, at most one per
    sample), each given one chunk of the seeds: it rebuilds the model and controllers once from
    the bounds derived here and runs its whole chunk. ``executor`` (a
    :class:`mrr_toolkit.executor.Executor`, e.g. a Dask cluster) runs them instead of local
    processes. Sample k always has the seed ``seed * 100003 + k``, whatever the number of
    workers.
    """
    start = time.perf_counter()
    setup = prepare(s, plant=plant)
    steps = int(round(s.duration * s.rate)) + 1
    total = steps * (1 + samples)

    def nominal(k, _steps):
        if progress is not None:
            progress(min(k, steps), total)

    run = setup.run(progress=nominal)
    if progress is not None:
        progress(steps, total)
    checks, reasons = check_run(setup, run)
    cert = setup.bounds.certificate
    if cert is not None and cert.certified:
        env = np.column_stack([j.e_plant[::s.substeps][:len(run.t)] for j in cert.joints])
        run = dataclasses.replace(run, envelope=env)
    all_checks, all_reasons = [checks], [reasons]
    if samples > 0:
        seeds = [s.seed * 100003 + k + 1 for k in range(samples)]
        workers = max(1, min(workers or os.cpu_count() or 1, samples))
        if executor is not None:
            workers = max(2, executor.workers)

        def report(done):
            if progress is not None:
                progress(steps + min(done, steps * samples), total)

        if workers == 1:  # in this process, on the setup made above
            results = _run_samples(setup, seeds, report)
        else:
            results = _samples_in_parallel(setup, seeds, workers, plant,
                                           report if progress is not None else None, executor)
        for c, r in results:
            all_checks.append(c)
            all_reasons.append(r)
        if progress is not None:
            progress(total, total)
    worst, reasons = _merge(all_checks, all_reasons, setup.robot.n)
    sim_s = float(run.t[-1]) if len(run.t) else 0.0
    status = "fail" if reasons else "pass"
    if not reasons and setup.bounds.certified and plant != "pinocchio":
        # The certificate is derived for the toolkit's plant (constant acceleration over each
        # of its steps); another engine integrates its own way: a cross-check, not a proof.
        use = max((c.envelope_use for c in worst if math.isfinite(c.envelope_use)),
                  default=math.nan)
        status = "not-certified"
        reasons = [f"the certificate covers the toolkit's own plant, not {plant}'s: this run "
                   f"is a cross-check (it stays within the envelope at its control samples, "
                   f"using {use:.0%} of it at most)"]
    if not reasons and not setup.bounds.certified:
        status = "not-certified"
        cert = setup.bounds.certificate
        reasons = list(cert.reasons) if cert is not None and cert.reasons else []
        reasons += [f"{j.name}: no certified bound (predicted bound {j.predicted_bound:g} rad)"
                    for j in setup.bounds.joints if not math.isfinite(j.predicted_bound)]
        reasons = reasons or ["no certificate covers this run"]
    verdict = Verdict(setup.robot.name, status == "pass", tuple(reasons), tuple(worst),
                      {**s.summary(), "plant": plant}, time.perf_counter() - start, samples,
                      sim_s * (1 + samples), status, run, setup.bounds)
    return verdict, setup, run
