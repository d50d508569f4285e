"""The robot model: exact rigid-body dynamics with rotors, from one URDF, in Pinocchio.

Two Pinocchio models of the same URDF:

* the **reduced** model (``mimic=True``): one coordinate per joint, each rotor bound to its joint by
  ``q_rotor = gamma q``. Its mass matrix and bias forces are exactly the reduced dynamics with the
  rotors' gyroscopic coupling (it equals ``G^T M_full G``);
* the **expanded** model: every rotor a joint of its own. The link-joint components of its inverse
  dynamics at the constrained motion are the torques the joint torque sensors measure, ``tau_s``;
  its rotor components are the rotors' axial equations, eq. (3).

Joint-side equation of motion, with motor torques ``tau`` and friction ``f`` on the motor side
(eq. 1-4 are written there; a rotor turning ``gamma`` times faster does ``gamma`` times the work)::

    M(q) qdd + h(q, qd) = gamma * (tau - f)

Mimic models have no ABA in Pinocchio, so forward dynamics solves with the mass matrix.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .catalog import JointModule
from .config import RobotConfig
from .errors import ConfigError
from .urdf_data import UrdfRobot, read_urdf_robot


@dataclass(frozen=True)
class JointIndex:
    """Where joint module i lives in the two Pinocchio models.

    Attributes:
        name: the joint's name (the module id).
        joint_id: Pinocchio joint id in the reduced model.
        rotor_joint_id: Pinocchio joint id of the rotor's (mimic) joint in the reduced model.
        housing_frame: frame id of the housing (rigid with link i-1) in the reduced model.
        v: velocity index in the reduced model.
        full_link_v: velocity index of the link joint in the expanded model.
        full_rotor_v: velocity index of the rotor joint in the expanded model.
    """

    name: str
    joint_id: int
    rotor_joint_id: int
    housing_frame: int
    v: int
    full_link_v: int
    full_rotor_v: int


class RobotModel:
    """A modular robot's exact dynamics (Pinocchio) and its joint modules' datasheets.

    Attributes:
        name: robot name.
        n: number of joint modules (= nq = nv of the reduced model).
        modules: datasheet of each joint module, base to tip.
        joint_names: module ids, base to tip.
        gear: (n,) gear ratios gamma_i [-].
        I_m: (n,) rotor axial inertias I_mi [kg m^2].
        M_i: (n,) I_mi gamma_i, the closed-loop inertias of eq. (29) [kg m^2].
        model, data: the reduced (mimic) Pinocchio model and its data.
        model_full, data_full: the expanded model (rotors as joints) and its data.
        index: per joint, its :class:`JointIndex`.
    """

    def __init__(self, robot: UrdfRobot):
        import pinocchio as pin  # noqa: PLC0415

        self.name = robot.name
        self.urdf = robot.urdf
        self.source = robot.source
        self.modules: tuple[JointModule, ...] = robot.datasheets
        self.joint_names = robot.joint_ids
        self.n = len(self.modules)
        self.model = pin.buildModelFromXML(robot.urdf, mimic=True)
        self.model_full = pin.buildModelFromXML(robot.urdf)
        for m in (self.model, self.model_full):
            m.gravity.linear = np.array(robot.gravity, dtype=float)
        self.data = self.model.createData()
        self.data_full = self.model_full.createData()
        if self.model.nv != self.n:
            raise ValueError(f"{robot.source}: the reduced model has nv = {self.model.nv} but "
                             f"{self.n} joint modules are listed")
        index = []
        for name in self.joint_names:
            jid = self.model.getJointId(name)
            rid = self.model.getJointId(f"{name}_rotor_joint")
            fj = self.model_full.getJointId(name)
            fr = self.model_full.getJointId(f"{name}_rotor_joint")
            index.append(JointIndex(name, jid, rid, self.model.getFrameId(f"{name}_housing"),
                                    self.model.joints[jid].idx_v,
                                    self.model_full.joints[fj].idx_v,
                                    self.model_full.joints[fr].idx_v))
        self.index: tuple[JointIndex, ...] = tuple(index)
        order = [ix.v for ix in self.index]
        if order != list(range(self.n)):
            raise ValueError(f"{robot.source}: joint velocity indices {order} are not in module "
                             "order")
        self.gear = np.array([m.gear_ratio for m in self.modules])
        self.I_m = np.array([m.rotor.inertia for m in self.modules])
        self.M_i = self.I_m * self.gear
        self._link_v = np.array([ix.full_link_v for ix in self.index])
        self._rotor_v = np.array([ix.full_rotor_v for ix in self.index])
        self._link_q = np.array([self.model_full.joints[self.model_full.getJointId(n)].idx_q
                                 for n in self.joint_names])
        self._rotor_q = np.array([self.model_full.joints[
            self.model_full.getJointId(f"{n}_rotor_joint")].idx_q for n in self.joint_names])
        self.lower = np.array([m.joint.lower for m in self.modules])
        self.upper = np.array([m.joint.upper for m in self.modules])

    # ------------------------------------------------------------------------ construction
    @classmethod
    def from_config(cls, config: RobotConfig) -> RobotModel:
        """Build the URDF of ``config`` and the model from it."""
        from .assemble import build_urdf  # noqa: PLC0415

        text = build_urdf(config)
        robot = UrdfRobot(config.name, text, config.joint_names,
                          tuple(m.datasheet for m in config.joint_modules), config.gravity,
                          config.source)
        return cls(robot)

    @classmethod
    def from_urdf(cls, path: Path | str) -> RobotModel:
        """Load a URDF written by ``mrr-config build`` (it carries the module data)."""
        return cls(read_urdf_robot(path))

    # ----------------------------------------------------------------------- argument checks
    def check_vector(self, name: str, value, unit: str = "rad") -> np.ndarray:
        """``value`` as a float array of shape (n,), finite; else :class:`ConfigError` naming
        the argument, its shape and what is allowed (Pinocchio would fail in C++ or, for a
        non-finite value, return NaN silently)."""
        try:
            a = np.asarray(value, dtype=float)
        except (TypeError, ValueError):
            raise ConfigError(None, name, value, f"expected {self.n} numbers [{unit}], one per "
                                                 f"joint of {self.name}") from None
        if a.shape != (self.n,):
            raise ConfigError(None, name, value, f"has shape {a.shape}: expected ({self.n},), "
                                                 f"one value [{unit}] per joint of {self.name} "
                                                 f"({', '.join(self.joint_names)})")
        if not np.isfinite(a).all():
            raise ConfigError(None, name, value, f"every value must be finite [{unit}]")
        return a

    # ---------------------------------------------------------------------------- dynamics
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """M(q) (n, n) [kg m^2], symmetric, rotors included (CRBA on the reduced model);
        ``q`` (n,) [rad]."""
        import pinocchio as pin  # noqa: PLC0415

        M = pin.crba(self.model, self.data, self.check_vector("q", q))
        return np.triu(M) + np.triu(M, 1).T

    def bias(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """h(q, qd) (n,) [N m]: Coriolis, centrifugal and gravity torques (link side);
        ``q`` (n,) [rad], ``qd`` (n,) [rad/s]."""
        import pinocchio as pin  # noqa: PLC0415

        return pin.nonLinearEffects(self.model, self.data, self.check_vector("q", q),
                                    self.check_vector("qd", qd, "rad/s")).copy()

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        """C(q, qd) (n, n) with C qd + g = h and M_dot - 2 C skew-symmetric.

        Computed as ``G^T C_full G`` on the expanded model (G maps joint velocities to joint and
        rotor velocities). Pinocchio 4.1's ``computeCoriolisMatrix`` on the mimic model is not
        used: there C qd differs from the bias forces (a test keeps watch on that).
        """
        import pinocchio as pin  # noqa: PLC0415

        qf, vf, _ = self.expand(q, qd, np.zeros(self.n))
        C_full = pin.computeCoriolisMatrix(self.model_full, self.data_full, qf, vf)
        G = np.zeros((self.model_full.nv, self.n))
        G[self._link_v, np.arange(self.n)] = 1.0
        G[self._rotor_v, np.arange(self.n)] = self.gear
        return G.T @ C_full @ G

    def forward_dynamics(self, q, qd, tau_joint) -> np.ndarray:
        """qdd (n,) [rad/s^2] from joint-side generalized forces ``tau_joint`` (n,) [N m]."""
        M = self.mass_matrix(q)
        return np.linalg.solve(M, self.check_vector("tau_joint", tau_joint, "N m")
                               - self.bias(q, qd))

    def expand(self, q, qd, qdd) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The expanded model's (q, v, a) at the constrained motion: rotors at gamma times.
        ``q`` [rad], ``qd`` [rad/s], ``qdd`` [rad/s^2], each (n,)."""
        q = self.check_vector("q", q)
        qd = self.check_vector("qd", qd, "rad/s")
        qdd = self.check_vector("qdd", qdd, "rad/s^2")
        qf = np.zeros(self.model_full.nq)
        vf = np.zeros(self.model_full.nv)
        af = np.zeros(self.model_full.nv)
        qf[self._link_q], qf[self._rotor_q] = q, self.gear * np.asarray(q)
        vf[self._link_v], vf[self._rotor_v] = qd, self.gear * np.asarray(qd)
        af[self._link_v], af[self._rotor_v] = qdd, self.gear * np.asarray(qdd)
        return qf, vf, af

    def _rnea_full(self, q, qd, qdd) -> np.ndarray:
        import pinocchio as pin  # noqa: PLC0415

        return pin.rnea(self.model_full, self.data_full, *self.expand(q, qd, qdd))

    def sensor_torques(self, q, qd, qdd) -> np.ndarray:
        """tau_s (n,) [N m]: the axial torque each joint's sensor passes to everything outboard.

        The link-joint components of inverse dynamics on the expanded model at the constrained
        motion (rotors turning gamma_i times as fast as their joints).
        """
        return self._rnea_full(q, qd, qdd)[self._link_v]

    def rotor_axial_torques(self, q, qd, qdd) -> np.ndarray:
        """(n,) [N m]: I_mi times the rotor's axial angular acceleration, the left side of eq. (3)
        without friction and sensor terms: ``I_mi (gamma_i qdd_i + sum z_mi^T z_j qdd_j + ...)``.
        """
        return self._rnea_full(q, qd, qdd)[self._rotor_v]

    def motor_torques(self, q, qd, qdd, friction) -> np.ndarray:
        """Motor torques tau (n,) [N m] that produce ``qdd``, with motor-side friction (n,).

        From eq. (3): tau = I_m (rotor axial acceleration) + f + tau_s / gamma.
        """
        full = self._rnea_full(q, qd, qdd)
        return (full[self._rotor_v] + self.check_vector("friction", friction, "N m")
                + full[self._link_v] / self.gear)

    def rotor_equation_residual(self, q, qd, qdd, tau, friction, coupling_dot, coupling_triple):
        """Residual (n,) [N m] of eq. (3) written with the coupling terms, at a motion of the plant.

        ``coupling_dot`` (n, n): z_mi^T z_j (j < i); ``coupling_triple`` (n, n, n):
        z_mi^T (z_k x z_j) at [i, k, j] (k < j < i). Zero when the model and the coupling terms
        agree with the paper's eq. (3).
        """
        qd = np.asarray(qd, float)
        qdd = np.asarray(qdd, float)
        tau_s = self.sensor_torques(q, qd, qdd)
        lower_acc = np.tril(coupling_dot, -1) @ qdd
        vel = np.einsum("ikj,k,j->i", coupling_triple, qd, qd)
        return (self.I_m * self.gear * qdd + np.asarray(friction) + self.I_m * (lower_acc + vel)
                + tau_s / self.gear - np.asarray(tau))
