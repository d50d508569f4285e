"""Where the joint axes z_j and rotor axes z_mi of a robot are drawn, and how large.

Pure geometry from Pinocchio's frames (no Meshcat): the report's 3-D sketch draws the same arrows.
A rotor mounted off its designed axis by an angle ``alpha`` is drawn tilted by
``exaggeration * alpha`` (about the same tilt axis), so that a misalignment of a degree, invisible at
true scale, can be seen; ``exaggeration = 1`` draws the true axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

DEFAULT_EXAGGERATION = 10.0


@dataclass(frozen=True)
class AxisArrows:
    """Where the joint and rotor axis arrows are drawn, in the world frame, at one configuration.

    Attributes:
        joint_origin: (n, 3) origin of each joint frame [m].
        joint_axis: (n, 3) unit joint axes z_j.
        rotor_origin: (n, 3) origin of each rotor frame [m].
        rotor_axis: (n, 3) unit rotor axes as drawn: the actual z_mi with its tilt from the designed
            axis multiplied by ``exaggeration``.
        exaggeration: that factor (1 = the actual axis).
    """

    joint_origin: np.ndarray
    joint_axis: np.ndarray
    rotor_origin: np.ndarray
    rotor_axis: np.ndarray
    exaggeration: float


def axis_arrows(robot, q, exaggeration: float = DEFAULT_EXAGGERATION) -> AxisArrows:
    """The arrows of joint axes z_j and rotor axes z_mi of ``robot`` at ``q`` (n,) [rad].

    From Pinocchio's frames: ``z_j = R_world_housing @ axis_j`` (the joint axis is given in the
    housing frame), the actual rotor axis is the z axis of the rotor's joint frame, and the designed
    rotor axis is ``R_world_housing @ rotor.axis``. The drawn rotor axis is the designed one turned
    towards the actual one by ``exaggeration`` times the angle between them.
    """
    import pinocchio as pin  # noqa: PLC0415

    if not (math.isfinite(exaggeration) and exaggeration >= 0):
        raise ConfigError(None, "exaggeration", exaggeration, "a finite factor >= 0 (1 = true "
                                                              "scale)")
    q = check_q(robot, q)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    n = robot.n
    joint_origin, joint_axis = np.empty((n, 3)), np.empty((n, 3))
    rotor_origin, rotor_axis = np.empty((n, 3)), np.empty((n, 3))
    for i, (ix, module) in enumerate(zip(robot.index, robot.modules)):
        R_world_housing = data.oMf[ix.housing_frame].rotation
        joint_origin[i] = data.oMf[ix.housing_frame].translation
        joint_axis[i] = _unit(R_world_housing @ np.asarray(module.joint.axis, float))
        world_rotor = data.oMi[ix.rotor_joint_id]
        rotor_origin[i] = world_rotor.translation
        actual = _unit(world_rotor.rotation[:, 2])
        designed = _unit(R_world_housing @ np.asarray(module.rotor.axis, float))
        rotor_axis[i] = _exaggerate_tilt(designed, actual, exaggeration)
    return AxisArrows(joint_origin, joint_axis, rotor_origin, rotor_axis, float(exaggeration))


def _exaggerate_tilt(designed: np.ndarray, actual: np.ndarray, factor: float) -> np.ndarray:
    """``designed`` turned towards ``actual`` (both unit) by ``factor`` times their angle."""
    cross = np.cross(designed, actual)
    s, c = np.linalg.norm(cross), float(designed @ actual)
    angle = math.atan2(s, c)
    if s < 1e-12:  # aligned (or exactly opposite: nothing to exaggerate)
        return actual.copy()
    from ..catalog import axis_angle_to_matrix  # noqa: PLC0415

    return _unit(axis_angle_to_matrix(cross / s, factor * angle) @ designed)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def check_q(robot, q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
        raise ConfigError(None, "q", q.tolist(), f"{robot.n} finite joint angles [rad] for "
                                                 f"{', '.join(robot.joint_names)}")
    return q


@dataclass(frozen=True)
class ArrowStyle:
    """Sizes of the axis arrows [m], scaled to the robot.

    Attributes:
        joint_length, rotor_length: arrow lengths, head included.
        joint_radius, rotor_radius: shaft radii.
        label_size: side of the square holding a joint's name, beyond the arrows' tips.
    """

    joint_length: float
    rotor_length: float
    joint_radius: float
    rotor_radius: float
    label_size: float

    def label_height(self) -> float:
        """Where a joint's name sits on its joint axis, from the joint's origin [m]."""
        return self.rotor_length + 0.12 * self.joint_length

    @classmethod
    def for_robot(cls, robot) -> ArrowStyle:
        """Joint arrows a fifth of the robot's reach at q = 0 (less for many joints, at least three
        link radii), rotor arrows 1.6 times as long and about half as thick, labels 6 % of the
        reach."""
        import pinocchio as pin  # noqa: PLC0415

        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, np.zeros(robot.model.nq))
        points = np.array([f.translation for f in data.oMf])
        reach = float(np.max(np.linalg.norm(points - points[0], axis=1)))
        link_radius = max(max(m.geometry.radius for m in robot.modules), 0.01)
        length = max(0.2 * reach / max(1.0, math.sqrt(robot.n / 3)), 3.0 * link_radius)
        radius = length / 45
        return cls(length, 1.6 * length, radius, 0.55 * radius, 0.06 * reach)

