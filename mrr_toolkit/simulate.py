"""Closed-loop simulation: the module controllers, sampled with zero-order hold, on the plant.

Per control sample k (period T = 1 / rate): the sensors read the true tau_s (inverse dynamics of
the expanded model at the motion just before the sample), delayed, distorted and noisy; every
module controller computes its motor torque from its own joint's readings; the torques are held
for T while the plant advances in ``substeps`` steps (each one Pinocchio crba + nle, then the
compiled friction / stick-slip / integration kernel).

The loop is written for speed: every array is allocated once, the per-sample work outside
Pinocchio is one compiled call (:func:`_control_tick`) and one per plant step
(:func:`mrr_toolkit.plant.plant_step`), and nothing loops over joints in Python.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from .controller import DistributedController, controller_step
from .envelope import NOISE_SIGMAS
from .model import RobotModel
from .plant import X_GEAR, X_MEAS, X_Q, X_QD, X_QDD, X_TAU, new_state, plant_step
from .sensors import delayed, measure, pack_sensors


@dataclass(frozen=True)
class SimResult:
    """A simulated run. Arrays are (N,) or (N, n) at the control samples.

    Attributes:
        t [s]; q, q_d [rad]; qd [rad/s]; e = q - q_d [rad]; tau: motor torques [N m];
        tau_s: true sensor torques [N m]; tau_s_meas: what the controllers read [N m];
        diverged: None, or (time [s], joint name, reason); wall_time [s]; reversals: count of
        velocity reversals located within plant steps; e_plant: (N substeps + 1, n) e [rad] at
        every plant step (t = m T / substeps), for the check against the certified envelope;
        envelope: (N, n) the certified bound on |e| at the samples [rad], when one was derived.
    """

    robot: str
    joint_names: tuple
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_d: np.ndarray
    e: np.ndarray
    tau: np.ndarray
    tau_s: np.ndarray
    tau_s_meas: np.ndarray
    diverged: tuple | None
    wall_time: float
    reversals: int
    e_plant: np.ndarray | None = None
    envelope: np.ndarray | None = None

    def __repr__(self) -> str:
        span = float(self.t[-1]) if len(self.t) else 0.0
        return (f"<SimResult {self.robot}: {len(self.joint_names)} joints, {len(self.t)} samples "
                f"over {span:g} s{', diverged' if self.diverged else ''}>")

    def __str__(self) -> str:
        """One row per joint: max |e|, rms e, max |qd|, max |tau|, max |tau_s|."""
        return self._layout().text()

    def _repr_html_(self) -> str:
        return self._layout().html()

    def _layout(self):
        from .tables import Layout  # noqa: PLC0415

        def top(a, i):
            return float(np.max(np.abs(a[:, i]))) if len(a) else float("nan")

        rows = tuple((name, f"{top(self.e, i):.3e}",
                      f"{float(np.sqrt(np.mean(self.e[:, i] ** 2))) if len(self.e) else 0:.3e}",
                      f"{top(self.qd, i):.4g}", f"{top(self.tau, i):.4g}",
                      f"{top(self.tau_s, i):.4g}") for i, name in enumerate(self.joint_names))
        span = float(self.t[-1]) if len(self.t) else 0.0
        above = (f"run of {self.robot}: {len(self.t)} control samples over {span:g} s, "
                 f"{self.wall_time:.2f} s wall",)
        below = () if self.diverged is None else (
            f"diverged at t = {self.diverged[0]:.3f} s on joint {self.diverged[1]}: "
            f"{self.diverged[2]}",)
        return Layout(above, ("joint", "max|e|[rad]", "rms e[rad]", "|qd|max[rad/s]",
                              "|tau|max[N m]", "|tau_s|max[N m]"), rows, below)

    def plot(self, bounds=None, motor_limits=None, transient: float = 0.0):
        """A Matplotlib Figure of the run: tracking error e [rad] with its certified envelope,
        motor torques [N m], sensor readings (true and measured - true) [N m].

        ``bounds``: the :class:`~mrr_toolkit.bounds.BoundsReport` the controllers were designed
        with; with a certificate, the error is drawn at every plant step against the envelope
        E_i(t) at t = k / (rate * substeps). Without it, the envelope the run carries (at the
        control samples) is drawn, if any. ``motor_limits`` (n,) [N m]: dotted limit lines.
        """
        from .report_figures import run_figure  # noqa: PLC0415

        n = len(self.joint_names)
        envelopes = bounds.envelopes() if bounds is not None else None
        e, t_error = self.e, None
        if envelopes is not None and self.e_plant is not None:
            cert = bounds.certificate
            e = self.e_plant
            t_error = np.arange(e.shape[0]) / (cert.rate * cert.substeps)
        elif self.envelope is not None:
            envelopes = [(self.t, self.envelope[:, i]) for i in range(n)]
        if bounds is not None:
            limits = [j.predicted_bound for j in bounds.joints]
        elif self.envelope is not None and len(self.envelope):
            limits = list(np.max(self.envelope, axis=0))
        else:
            limits = [float("nan")] * n
        return run_figure(self.t, e, self.joint_names, limits, self.tau,
                          motor_limits if motor_limits is not None else [None] * n,
                          self.tau_s, self.tau_s_meas, envelopes, transient, t_error)


def divergence_of(q: np.ndarray, q_ref: np.ndarray, t: float, names, limit: float):
    """None, or (t [s], joint name, reason) when q [rad] is not finite or |q - q_ref| > limit."""
    err = np.abs(q - q_ref)
    if np.isfinite(q).all() and err.max() <= limit:
        return None
    bad = int(np.argmax(~np.isfinite(q) | (err > limit)))
    why = "not finite" if not np.isfinite(q[bad]) else f"|e| > {limit:g} rad"
    return (t, names[bad], why)


@njit(cache=True)
def _expand(X, IDX, qf, vf, af):
    """The expanded model's (q, v, a) at the constrained motion, from the state X."""
    for i in range(X.shape[1]):
        g = X[X_GEAR, i]
        qf[IDX[0, i]] = X[X_Q, i]
        qf[IDX[1, i]] = g * X[X_Q, i]
        vf[IDX[2, i]] = X[X_QD, i]
        vf[IDX[3, i]] = g * X[X_QD, i]
        af[IDX[2, i]] = X[X_QDD, i]
        af[IDX[3, i]] = g * X[X_QDD, i]


@njit(cache=True)
def _control_tick(k, dt, tau_full, X, IDX, P, C, SENS, state, REF, hist, noise, REC):
    """One control sample: sensors read the true tau_s, controllers act, everything recorded.

    ``SENS`` (n, 9): the sensor rows of :func:`pack_sensors` and the delay in samples; ``REF``
    (3, K, n) the reference; ``REC`` (5, K, n) receives q, qd, tau, true and measured tau_s.
    """
    n = X.shape[1]
    for i in range(n):
        hist[k, i] = tau_full[IDX[2, i]]
    true_now = np.empty(n)
    delayed(hist, k, SENS[:, 8], true_now)
    rotor = np.empty(n)
    for i in range(n):
        rotor[i] = X[X_GEAR, i] * X[X_Q, i]
    measure(true_now, k * dt, rotor, SENS, noise[k], X[X_MEAS])
    controller_step(P, C, state, X[X_Q], X[X_QD], X[X_MEAS], REF[0, k], REF[1, k], REF[2, k],
                    dt, X[X_TAU])
    for i in range(n):
        REC[0, k, i] = X[X_Q, i]
        REC[1, k, i] = X[X_QD, i]
        REC[2, k, i] = X[X_TAU, i]
        REC[3, k, i] = hist[k, i]
        REC[4, k, i] = X[X_MEAS, i]


def simulate(robot: RobotModel, controller: DistributedController, references, friction,
             sensors, duration: float, rate: float = 1000.0, substeps: int = 4, q0=None,
             qd0=None, seed: int = 0, payload_change=None, divergence: float = 1.0,
             progress=None) -> SimResult:
    """Run the closed loop for ``duration`` [s] at control ``rate`` [Hz].

    Args:
        references: per joint, a trajectory with ``evaluate(t)``.
        friction: per joint, a :class:`mrr_toolkit.plant.TrueFriction`.
        sensors: per joint, a :class:`mrr_toolkit.sensors.SensorModel`.
        substeps: plant steps per control sample.
        q0, qd0: initial state (default: the reference at t = 0).
        payload_change: ``(time [s], pinocchio.Inertia)`` added to the last link at that time.
        divergence: |e| [rad] beyond which the run is stopped as diverged.
        progress: optional callable(k, steps) called every 1000 samples.
    """
    import pinocchio as pin  # noqa: PLC0415

    n = robot.n
    T = 1.0 / rate
    steps = int(round(duration * rate)) + 1
    t = np.arange(steps) * T
    refs = [r.evaluate(t) for r in references]
    ref_q = np.ascontiguousarray(np.column_stack([r[0] for r in refs]))
    ref_qd = np.ascontiguousarray(np.column_stack([r[1] for r in refs]))
    ref_qdd = np.ascontiguousarray(np.column_stack([r[2] for r in refs]))
    REF = np.ascontiguousarray(np.stack([ref_q, ref_qd, ref_qdd]))
    q = ref_q[0].copy() if q0 is None else np.array(q0, float)
    qd = ref_qd[0].copy() if qd0 is None else np.array(qd0, float)
    X = new_state(q, qd, robot.gear)
    fr = np.array([f.row() for f in friction])
    SENS = np.column_stack([pack_sensors(sensors), [s.spec.delay * rate for s in sensors]])
    # Gaussian noise clipped at +-NOISE_SIGMAS sigma: a bounded noise, as the certificate assumes.
    noise = np.clip(np.random.default_rng(seed).standard_normal((steps, n)), -NOISE_SIGMAS,
                    NOISE_SIGMAS)
    P, C, state = controller.packed()

    model, data = robot.model, robot.model.createData()
    mf, df = robot.model_full, robot.model_full.createData()
    if payload_change is not None:
        model, mf = model.copy(), mf.copy()
        data, df = model.createData(), mf.createData()
    IDX = np.array([robot._link_q, robot._rotor_q, robot._link_v, robot._rotor_v],
                   dtype=np.int64)
    qf, vf, af = np.zeros(mf.nq), np.zeros(mf.nv), np.zeros(mf.nv)
    hist = np.zeros((steps, n))
    L = np.zeros((n, n))
    REC = np.zeros((5, steps, n))
    h = T / substeps
    t_plant = np.arange(steps * substeps + 1) * h
    ref_plant = np.column_stack([r.evaluate(t_plant)[0] for r in references])
    Qp = np.empty((steps * substeps + 1, n))
    Qp[0] = q
    reversals = 0
    diverged = None
    last = steps
    # The first sample at or after the change's time, as the certificate's sensor profile has it.
    change_k = None if payload_change is None else int(np.argmax(
        np.r_[np.arange(steps) * (1.0 / rate) >= payload_change[0] - 1e-12, True]))
    crba, nle, rnea = pin.crba, pin.nonLinearEffects, pin.rnea
    xq, xqd = X[X_Q], X[X_QD]  # views: Pinocchio reads the state in place
    check_every = max(1, min(256, int(rate / 50)))  # divergence checked at least every 20 ms
    start = time.perf_counter()
    for k in range(steps):
        if k == change_k:
            last_joint = robot.index[-1].joint_id
            model.inertias[last_joint] = model.inertias[last_joint] + payload_change[1]
            fj = mf.getJointId(robot.joint_names[-1])
            mf.inertias[fj] = mf.inertias[fj] + payload_change[1]
        _expand(X, IDX, qf, vf, af)
        _control_tick(k, T, rnea(mf, df, qf, vf, af), X, IDX, P, C, SENS, state, REF, hist,
                      noise, REC)
        for m in range(substeps):
            reversals += plant_step(crba(model, data, xq), nle(model, data, xq, xqd), X, fr, h,
                                    L)
            Qp[k * substeps + m + 1] = xq
        if k % check_every == 0:
            if progress is not None:
                progress(k, steps)
            diverged = divergence_of(xq, ref_q[min(k + 1, steps - 1)], float(t[k]),
                                     robot.joint_names, divergence)
            if diverged is not None:
                last = k + 1
                break
    wall = time.perf_counter() - start
    rq_, rqd, rtau, rts, rtm = (a[:last] for a in REC)
    lp = last * substeps + 1
    return SimResult(robot.name, robot.joint_names, t[:last], rq_, rqd, ref_q[:last],
                     rq_ - ref_q[:last], rtau, rts, rtm, diverged, wall, reversals,
                     Qp[:lp] - ref_plant[:lp])
