"""A second plant: the same module controllers on the exported MJCF, integrated by MuJoCo.

:func:`simulate_mujoco` has the meaning of :func:`mrr_toolkit.simulate.simulate`: the same
references, true friction, sensor models and controllers (:func:`controller_step` on
:meth:`DistributedController.packed`), sampled with a zero-order hold, and returns the same
:class:`~mrr_toolkit.simulate.SimResult`. What differs is the plant, which shares no dynamics
code with Pinocchio:

* the rigid bodies, rotors included, are MuJoCo's (the ``exact`` MJCF of
  :mod:`mrr_toolkit.export.mjcf`: rotor bodies on the housings, a joint equality
  ``q_rotor = gamma q`` per rotor, the motor on the rotor joint);
* the true friction of eq. (4) (:func:`mrr_toolkit.plant.friction_true`'s law, position-dependent
  parameters) is applied on the rotor joint, motor side, every MuJoCo step: the viscous part and
  ``f_q`` as an applied joint torque, ``-(b(q) qd + f_q(q))``; the Coulomb and Stribeck part
  ``f_c(q) + f_s(q) exp(-f_tau qd^2)`` as MuJoCo's friction loss of that joint, updated each
  step. Friction loss is MuJoCo's constraint-based dry friction: it holds a joint at rest up to
  that level (at rest, f_c + f_s: the stick condition of the Pinocchio plant) and opposes a
  moving one with it, which is as close to eq. (4)'s stick-slip as MuJoCo comes (a torque with
  sgn(qd) alone would chatter around every reversal);
* the sensor torque is MuJoCo's: the z component (joint axis) of the ``<torque>`` sensor at the
  joint origin, the interaction torque between the link and its parent (``cfrc_int``) computed
  from the constraint and actuator forces, at the state of the sample.

The equalities and the friction loss are soft constraints (MuJoCo's regularised solver): their
``solref`` time constant is twice the MuJoCo step, the stiffest without MuJoCo clamping it, and
impedance 0.9999. The integrator is semi-implicit Euler with step ``1 / (rate substeps)``.
"""

from __future__ import annotations

import time

import numpy as np

from .controller import DistributedController, controller_step
from .model import RobotModel
from .sensors import delayed, measure, pack_sensors
from .simulate import SimResult, divergence_of

#: ``solimp`` of the friction-loss constraints (as the gear equalities').
FRICTION_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


def _import_mujoco():
    try:
        import mujoco  # noqa: PLC0415
    except ImportError as exc:  # an optional extra
        from .errors import ConfigError  # noqa: PLC0415

        raise ConfigError(None, "--plant", "mujoco", "needs the MuJoCo extra: pip install "
                                                     "'mrr-toolkit[mujoco]'") from exc
    return mujoco


def mjcf_for(robot: RobotModel, timestep: float, config=None) -> str:
    """The exact MJCF of ``robot`` (from ``config``, or its source configuration)."""
    from .export.mjcf import mjcf_text  # noqa: PLC0415

    if config is None:
        from .config import load_config  # noqa: PLC0415
        from .errors import ConfigError  # noqa: PLC0415

        if not str(robot.source).lower().endswith((".yaml", ".yml")):
            raise ConfigError(robot.source, "robot", robot.name, "the MuJoCo plant is built from "
                                                                 "a robot configuration (YAML)")
        config = load_config(robot.source)
    return mjcf_text(config, "exact", timestep)


class MujocoPlant:
    """The exact MJCF in MuJoCo with the true friction; indices of joints, rotors and sensors.

    Attributes:
        model, data: MuJoCo's model and data.
        q_adr, v_adr: (n,) qpos / qvel addresses of the joints; rotor_q_adr, rotor_v_adr: of the
            rotors. act: (n,) actuator ids; sensor_adr: (n,) sensordata address of each torque
            sensor's z component. gear: (n,) gear ratios.
    """

    def __init__(self, robot: RobotModel, xml: str, timestep: float):
        mj = _import_mujoco()
        self.mj = mj
        self.model = mj.MjModel.from_xml_string(xml)
        self.model.opt.timestep = timestep
        self.data = mj.MjData(self.model)
        m = self.model
        names = robot.joint_names
        self.gear = np.asarray(robot.gear, float)
        self.q_adr = np.array([m.joint(n).qposadr[0] for n in names])
        self.v_adr = np.array([m.joint(n).dofadr[0] for n in names])
        self.rotor_q_adr = np.array([m.joint(f"{n}_rotor").qposadr[0] for n in names])
        self.rotor_v_adr = np.array([m.joint(f"{n}_rotor").dofadr[0] for n in names])
        self.act = np.array([m.actuator(f"{n}_motor").id for n in names])
        self.sensor_adr = np.array([m.sensor_adr[m.sensor(f"{n}_torque_sensor").id] + 2
                                    for n in names])
        # The Pinocchio plant has no contacts, nor does this one: a reference may pass through
        # configurations where non-adjacent links meet (spatial_arm6's cosine does).
        m.opt.disableflags |= mj.mjtDisableBit.mjDSBL_CONTACT
        # The true friction replaces the datasheet's nominal one of the export.
        m.dof_damping[:] = 0.0
        m.dof_frictionloss[:] = 0.0
        m.dof_solref[self.rotor_v_adr] = (2.0 * timestep, 1.0)
        m.dof_solimp[self.rotor_v_adr] = FRICTION_SOLIMP

    def set_state(self, q, qd) -> None:
        d = self.data
        d.qpos[:] = 0.0
        d.qvel[:] = 0.0
        d.qpos[self.q_adr], d.qpos[self.rotor_q_adr] = q, self.gear * np.asarray(q)
        d.qvel[self.v_adr], d.qvel[self.rotor_v_adr] = qd, self.gear * np.asarray(qd)

    def q(self) -> np.ndarray:
        return self.data.qpos[self.q_adr].copy()

    def qd(self) -> np.ndarray:
        return self.data.qvel[self.v_adr].copy()

    def sensor_torques(self) -> np.ndarray:
        """tau_s (n,) [N m] at the current state and controls (runs mj_forward)."""
        self.mj.mj_forward(self.model, self.data)
        return self.data.sensordata[self.sensor_adr].copy()

    def add_payload(self, inertia) -> None:
        """Add a ``pinocchio.Inertia`` (in the last joint's frame) to the last link's body."""
        import pinocchio as pin  # noqa: PLC0415

        m = self.model
        body = m.jnt_bodyid[np.where(m.jnt_qposadr == self.q_adr[-1])[0][0]]
        R = np.zeros(9)
        self.mj.mju_quat2Mat(R, m.body_iquat[body])
        R = R.reshape(3, 3)
        own = pin.Inertia(float(m.body_mass[body]), m.body_ipos[body].copy(),
                          R @ np.diag(m.body_inertia[body]) @ R.T)
        total = own + inertia
        eig, vec = np.linalg.eigh(total.inertia)
        if np.linalg.det(vec) < 0:
            vec[:, 0] = -vec[:, 0]
        quat = np.zeros(4)
        self.mj.mju_mat2Quat(quat, vec.ravel())
        m.body_mass[body] = total.mass
        m.body_ipos[body] = total.lever
        m.body_inertia[body] = eig
        m.body_iquat[body] = quat


def _friction_parameters(fr: np.ndarray, q: np.ndarray):
    """(b, f_c, f_s, f_tau, f_q) (n,) each at positions q, from TrueFriction rows (n, 19)."""
    p = [fr[:, 4 * k] + fr[:, 4 * k + 1] * np.sin(fr[:, 4 * k + 2] * q + fr[:, 4 * k + 3])
         for k in range(4)]
    fq = fr[:, 16] * np.sin(fr[:, 17] * q + fr[:, 18])
    return (*p, fq)


def simulate_mujoco(robot: RobotModel, controller: DistributedController, references,
                    friction, sensors, duration: float, rate: float = 1000.0, substeps: int = 2,
                    q0=None, qd0=None, seed: int = 0, payload_change=None,
                    divergence: float = 1.0, progress=None, config=None) -> SimResult:
    """Run the closed loop on MuJoCo for ``duration`` [s] at control ``rate`` [Hz].

    Arguments as :func:`mrr_toolkit.simulate.simulate` (``substeps`` MuJoCo steps per control
    sample); ``config``: the robot configuration the MJCF is exported from (default: the
    robot's source file).
    """
    n = robot.n
    T = 1.0 / rate
    h = T / substeps
    plant = MujocoPlant(robot, mjcf_for(robot, h, config), h)
    mj, m, d = plant.mj, plant.model, plant.data
    steps = int(round(duration * rate)) + 1
    t = np.arange(steps) * T
    refs = [r.evaluate(t) for r in references]
    REF = np.ascontiguousarray(np.stack([np.column_stack([r[c] for r in refs])
                                         for c in range(3)]))
    ref_q = REF[0]
    q = ref_q[0].copy() if q0 is None else np.array(q0, float)
    qd = REF[1, 0].copy() if qd0 is None else np.array(qd0, float)
    plant.set_state(q, qd)
    fr = np.array([f.row() for f in friction])
    SENS = np.column_stack([pack_sensors(sensors), [s.spec.delay * rate for s in sensors]])
    delay_steps = np.ascontiguousarray(SENS[:, 8])
    SENS = np.ascontiguousarray(SENS)
    noise = np.random.default_rng(seed).standard_normal((steps, n))
    P, C, state = controller.packed()
    hist = np.zeros((steps, n))
    REC = np.zeros((5, steps, n))
    tau = np.zeros(n)
    meas = np.zeros(n)
    true_now = np.zeros(n)
    change_k = None if payload_change is None else int(np.argmax(
        np.r_[np.arange(steps) * T >= payload_change[0] - 1e-12, True]))
    check_every = max(1, min(256, int(rate / 50)))
    rv, ra = plant.rotor_v_adr, plant.act
    diverged = None
    last = steps
    start = time.perf_counter()
    for k in range(steps):
        if k == change_k:
            plant.add_payload(payload_change[1])
        d.ctrl[ra] = tau
        hist[k] = plant.sensor_torques()
        q, qd = plant.q(), plant.qd()
        delayed(hist, k, delay_steps, true_now)
        measure(true_now, k * T, plant.gear * q, SENS, noise[k], meas)
        controller_step(P, C, state, q, qd, meas, REF[0, k], REF[1, k], REF[2, k], T, tau)
        REC[0, k], REC[1, k], REC[2, k], REC[3, k], REC[4, k] = q, qd, tau, hist[k], meas
        d.ctrl[ra] = tau
        for _ in range(substeps):
            qs, qds = d.qpos[plant.q_adr], d.qvel[plant.v_adr]
            b, fc, fs, ft, fq = _friction_parameters(fr, qs)
            m.dof_frictionloss[rv] = fc + fs * np.exp(-ft * qds * qds)
            d.qfrc_applied[rv] = -(b * qds + fq)
            mj.mj_step(m, d)
        if k % check_every == 0:
            if progress is not None:
                progress(k, steps)
            diverged = divergence_of(d.qpos[plant.q_adr], ref_q[min(k + 1, steps - 1)],
                                     float(t[k]), robot.joint_names, divergence)
            if diverged is not None:
                last = k + 1
                break
    wall = time.perf_counter() - start
    rq, rqd, rtau, rts, rtm = (a[:last] for a in REC)
    return SimResult(robot.name, robot.joint_names, t[:last], rq, rqd, ref_q[:last],
                     rq - ref_q[:last], rtau, rts, rtm, diverged, wall, 0)


def run_setup_mujoco(setup, friction=None, seed=None, progress=None) -> SimResult:
    """:meth:`mrr_toolkit.verify.Setup.run` on the MuJoCo plant (``verify --plant mujoco``)."""
    import pinocchio as pin  # noqa: PLC0415

    s = setup.scenario
    payload = None
    if s.payload_change is not None:
        p = s.payload_change.inertial
        payload = (s.payload_change.time, pin.Inertia(p.mass, np.array(p.com),
                                                      p.inertia_matrix()))
    setup.controller.reset()
    return simulate_mujoco(setup.robot, setup.controller, s.trajectories,
                           friction if friction is not None else setup.friction, setup.sensors,
                           s.duration, s.rate, s.substeps, s.q0, s.qd0,
                           s.seed if seed is None else seed, payload, progress=progress,
                           config=s.config)
