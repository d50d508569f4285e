"""What the reference motion asks of each joint's torque sensor.

Unlike every bound of :mod:`bounds`, this depends on the modules *above* a joint: its sensor
carries everything outboard of it. It is the one thing that adding a module on top changes for
the modules below, and a sensor driven past its full scale clips the very signal eq. (7) relies
on. Computed exactly, as the sensor torques tau_s of the plant moving along the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import RobotModel


@dataclass(frozen=True)
class SensorLoad:
    """The largest |tau_s| [N m] joint ``name``'s sensor sees along the reference, at time
    ``time`` [s], against its ``full_scale`` [N m]."""

    name: str
    max_torque: float
    time: float
    full_scale: float

    @property
    def within_range(self) -> bool:
        return self.max_torque <= self.full_scale

    def as_dict(self) -> dict:
        return {"name": self.name, "max_torque": self.max_torque, "time": self.time,
                "full_scale": self.full_scale, "within_range": self.within_range}


def reference_sensor_load(robot: RobotModel, references, duration: float,
                          step: float = 0.005) -> tuple[SensorLoad, ...]:
    """Per joint, the peak sensor torque of the exact plant following ``references`` for
    ``duration`` [s], sampled every ``step`` [s] from t = 0 (the same instants for any
    duration)."""
    t = np.arange(0.0, duration + 0.5 * step, step)
    samples = t.size
    states = [r.evaluate(t) for r in references]
    q, qd, qdd = (np.column_stack([s[k] for s in states]) for k in range(3))
    tau = np.array([robot.sensor_torques(q[k], qd[k], qdd[k]) for k in range(samples)])
    peak = np.abs(tau).argmax(axis=0)
    return tuple(SensorLoad(name, float(abs(tau[peak[i], i])), float(t[peak[i]]),
                            robot.modules[i].sensor.full_scale)
                 for i, name in enumerate(robot.joint_names))


@dataclass(frozen=True)
class SensorProfile:
    """The sensor torques along the reference and their sensitivity to tracking errors.

    Attributes:
        tau_ref: (K, n) tau_s [N m] of the plant moving exactly along the reference, at the
            control samples.
        S: (n, n) max |d tau_s_i / d qdd_j| [kg m^2] along the reference (exact: tau_s is linear
            in the accelerations; the rotors turn gamma_j times as fast as their joints).
        Bq: (n, n) max |d tau_s_i / d q_j| [N m / rad]; Bv: (n, n) max |d tau_s_i / d qd_j|
            [N m s / rad]. Evaluated every ``every`` samples and taken with a factor
            ``SENSITIVITY_MARGIN`` for the variation in between.
        S_diag: (K, n) d tau_s_i / d qdd_i [kg m^2] at every sample: the load inertia joint i's
            sensor carries of the joint's own acceleration (exact, no margin).
        tau_rest0: (n,) tau_s [N m] at the reference's start with every acceleration zero: what
            the sensors read before the first sample (the plant starts with qdd = 0).
    """

    tau_ref: np.ndarray
    S: np.ndarray
    Bq: np.ndarray
    Bv: np.ndarray
    S_diag: np.ndarray
    tau_rest0: np.ndarray


#: Safety factor on sensitivities evaluated at decimated points of the reference.
SENSITIVITY_MARGIN = 1.25


def reference_sensor_profile(robot: RobotModel, references, t: np.ndarray, payload_change=None,
                             every: int = 20) -> SensorProfile:
    """tau_s along the reference at times ``t`` [s] and its sensitivities (see
    :class:`SensorProfile`). ``payload_change``: ``(time [s], pinocchio.Inertia)`` added to the
    last link from that time on, as in the simulation."""
    import pinocchio as pin  # noqa: PLC0415

    n = robot.n
    states = [r.evaluate(t) for r in references]
    q, qd, qdd = (np.column_stack([s[k] for s in states]) for k in range(3))
    models = [robot.model_full]
    if payload_change is not None:
        mf = robot.model_full.copy()
        fj = mf.getJointId(robot.joint_names[-1])
        mf.inertias[fj] = mf.inertias[fj] + payload_change[1]
        models.append(mf)
    datas = [m.createData() for m in models]
    after = (np.zeros(t.size, bool) if payload_change is None
             else t >= payload_change[0] - 1e-12)
    lv, rv = robot._link_v, robot._rotor_v
    tau = np.empty((t.size, n))
    S_diag = np.empty((t.size, n))
    S = np.zeros((n, n))
    Bq = np.zeros((n, n))
    Bv = np.zeros((n, n))
    for k in range(t.size):
        w = int(after[k])
        qf, vf, af = robot.expand(q[k], qd[k], qdd[k])
        tau[k] = pin.rnea(models[w], datas[w], qf, vf, af)[lv]
        up = np.triu(pin.crba(models[w], datas[w], qf))  # Pinocchio fills the upper triangle
        # Own load: the link joint's diagonal plus the joint's own rotor (0: it sits inboard).
        S_diag[k] = up[lv, lv] + robot.gear * (up[lv, rv] + up[rv, lv])
        if k % every == 0 or k == t.size - 1:
            pin.computeRNEADerivatives(models[w], datas[w], qf, vf, af)
            d = datas[w]
            Mf = np.triu(d.M) + np.triu(d.M, 1).T
            for name, full, out in (("a", Mf, S), ("q", d.dtau_dq, Bq), ("v", d.dtau_dv, Bv)):
                red = full[lv][:, lv] + full[lv][:, rv] * robot.gear[None, :]
                np.maximum(out, np.abs(red), out=out)
    m = SENSITIVITY_MARGIN
    qf, vf, _ = robot.expand(q[0], qd[0], qdd[0])
    rest0 = pin.rnea(models[0], datas[0], qf, vf, np.zeros_like(vf))[lv].copy()
    return SensorProfile(tau, S * m, Bq * m, Bv * m, S_diag, rest0)
