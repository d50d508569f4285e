"""MuJoCo export (MJCF): the robot with its rotors, gears, motors, friction and torque sensors.

Two variants of the same configuration:

* ``exact``: each rotor is a body of its own on the housing side (a child of the body that
  carries the housing) with a hinge about its actual axis, tied to its joint by a joint equality
  ``q_rotor = gamma q`` (``polycoef="0 gamma 0 0 0"``). MuJoCo then integrates the expanded
  rigid-body system, rotor gyroscopic coupling included; the equality is a soft constraint (its
  ``solref`` is set to twice the time step, the stiffest MuJoCo allows without ``refsafe``
  clamping it). The motor (``<motor>``, gear 1, ctrlrange = the datasheet's torque limit) drives
  the rotor joint; the datasheet's nominal friction is on the rotor joint, motor side:
  ``frictionloss = f_c`` [N m], ``damping = b / gamma`` [N m s/rad of rotor angle].
* ``armature``: the rotors are welded to the housing (their mass and inertia ride on link i-1)
  and each joint gets ``armature = I_m gamma^2``: the diagonal approximation. The motor drives
  the joint with ``gear = gamma``; ``frictionloss = gamma f_c``, ``damping = gamma b``. What is
  lost is the rotor's cross term ``gamma_i I_mi z_mi^T z_j`` in M (and its velocity terms):
  :func:`lumped_mass_error` states it.

Torque sensors: a ``<torque>`` sensor on a site at each joint's origin, its z along the joint
axis: MuJoCo's interaction torque between the link and its parent (``cfrc_int``), whose z
component is the axial torque passed to everything outboard, the quantity the module's torque
sensor measures. ``jointactuatorfrc`` sensors give each motor's torque. Collision cylinders come
from :mod:`mrr_toolkit.collision_layout` (no contact at q = 0, none across a joint at any angle);
rotors and housings are visual only (``contype = conaffinity = 0``, group 1).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass

import numpy as np

from ..assemble import rotor_inertial
from ..catalog import Kind, rotation_z_to, rpy_to_matrix
from ..collision_layout import base_cylinder, layout, payload_radius
from ..config import RobotConfig
from ..errors import ConfigError

VARIANTS = ("exact", "armature")


def _num(x: float) -> str:
    x = float(f"{float(x):.15g}")
    return "0" if x == 0.0 else repr(x)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def quat_wxyz(R: np.ndarray) -> np.ndarray:
    """Unit quaternion (w, x, y, z) of a rotation matrix (3, 3)."""
    t = np.trace(R)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(R)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(1.0 + R[i, i] - R[j, j] - R[k, k])
        q = [0.0] * 4
        q[0] = (R[k, j] - R[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (R[j, i] + R[i, j]) / s
        q[1 + k] = (R[k, i] + R[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q) * (1.0 if q[0] >= 0 else -1.0)


def _pose(element, R: np.ndarray, p: np.ndarray) -> None:
    element.set("pos", _vec(p))
    element.set("quat", _vec(quat_wxyz(R)))


def _inertial(body, mass, com, ixx, iyy, izz, ixy=0.0, ixz=0.0, iyz=0.0) -> None:
    ET.SubElement(body, "inertial", pos=_vec(com), mass=_num(mass),
                  fullinertia=_vec((ixx, iyy, izz, ixy, ixz, iyz)))


def _cylinder(body, name, start, end, radius, visual_only=False, rgba=None) -> None:
    g = ET.SubElement(body, "geom", name=name, type="cylinder", size=_num(radius),
                      fromto=_vec(np.concatenate([start, end])))
    if visual_only:
        g.set("contype", "0")
        g.set("conaffinity", "0")
        g.set("group", "1")
    if rgba:
        g.set("rgba", rgba)


def equality_solref(timestep: float) -> str:
    """``solref`` of the gear equalities: time constant 2 dt [s], damping ratio 1."""
    return f"{_num(2.0 * timestep)} 1"


#: ``solimp`` of the gear equalities: impedance 0.9999 (MuJoCo's largest) at every violation.
EQUALITY_SOLIMP = "0.9999 0.9999 0.001 0.5 2"


def mjcf_text(config: RobotConfig, variant: str = "exact", timestep: float = 0.0005) -> str:
    """The MJCF document (text) of ``config``; ``timestep`` [s] is MuJoCo's integration step."""
    if variant not in VARIANTS:
        raise ConfigError(None, "variant", variant, f"expected one of {', '.join(VARIANTS)}")
    if not (timestep > 0):
        raise ConfigError(None, "timestep", timestep, "must be > 0 s")
    exact = variant == "exact"
    shapes = {s.module: s for s in layout(config)}
    root = ET.Element("mujoco", model=config.name)
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", fusestatic="true",
                  autolimits="true")
    ET.SubElement(root, "option", timestep=_num(timestep), gravity=_vec(config.gravity),
                  integrator="Euler")
    world = ET.SubElement(root, "worldbody")
    equality = ET.SubElement(root, "equality") if exact else None
    actuator = ET.SubElement(root, "actuator")
    sensor = ET.SubElement(root, "sensor")

    def geom_of(body, module_id):
        s = shapes[module_id]
        c = s.local
        _cylinder(body, f"{module_id}_collision", c.start + s.shift, c.end + s.shift, c.radius)

    body, R_flange, p_flange = world, np.eye(3), np.zeros(3)  # flange pose in ``body``
    for m in config.modules:
        d = m.datasheet
        if m.kind is Kind.BASE:
            base = ET.SubElement(world, "body", name=m.id, pos="0 0 0")
            i = d.inertial
            _inertial(base, i.mass, i.com, i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz)
            c = base_cylinder(d)
            _cylinder(base, f"{m.id}_collision", c.start, c.end, c.radius)
            body = base
            R_flange, p_flange = rpy_to_matrix(d.flange.rpy), np.array(d.flange.xyz, float)
            continue
        R_mount = R_flange @ rpy_to_matrix(m.mount.rpy)
        p_mount = p_flange + R_flange @ np.array(m.mount.xyz, float)
        if m.kind is Kind.JOINT:
            mass, axial, transverse = rotor_inertial(d)
            R_rotor = R_mount @ rotation_z_to(d.rotor.actual_axis())
            p_rotor = p_mount + R_mount @ np.array(d.rotor.xyz, float)
            rotor = ET.SubElement(body, "body", name=f"{m.id}_rotor")
            _pose(rotor, R_rotor, p_rotor)
            _inertial(rotor, mass, (0, 0, 0), transverse, transverse, axial)
            r = d.geometry.radius
            _cylinder(rotor, f"{m.id}_rotor_visual", np.array([0, 0, -0.4 * r]),
                      np.array([0, 0, 0.4 * r]), 0.9 * r, visual_only=True, rgba="0.8 0.15 0.55 1")
            nom, gamma = d.friction.nominal, d.gear_ratio
            if exact:
                ET.SubElement(rotor, "joint", name=f"{m.id}_rotor", type="hinge", axis="0 0 1",
                              damping=_num(nom.b / gamma), frictionloss=_num(nom.f_c))
                ET.SubElement(equality, "joint", name=f"{m.id}_gear", joint1=f"{m.id}_rotor",
                              joint2=m.id, polycoef=_vec((0, gamma, 0, 0, 0)),
                              solref=equality_solref(timestep), solimp=EQUALITY_SOLIMP)
                ET.SubElement(actuator, "motor", name=f"{m.id}_motor", joint=f"{m.id}_rotor",
                              gear="1", ctrlrange=_vec((-d.motor_torque_limit,
                                                        d.motor_torque_limit)))
            link = ET.SubElement(body, "body", name=f"{m.id}_link")
            _pose(link, R_mount, p_mount)
            i = d.link
            _inertial(link, i.mass, i.com, i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz)
            joint = ET.SubElement(link, "joint", name=m.id, type="hinge",
                                  axis=_vec(d.joint.axis),
                                  range=_vec((d.joint.lower, d.joint.upper)))
            if not exact:
                joint.set("armature", _num(d.rotor.inertia * gamma**2))
                joint.set("damping", _num(gamma * nom.b))
                joint.set("frictionloss", _num(gamma * nom.f_c))
                ET.SubElement(actuator, "motor", name=f"{m.id}_motor", joint=m.id,
                              gear=_num(gamma), ctrlrange=_vec((-d.motor_torque_limit,
                                                                d.motor_torque_limit)))
            geom_of(link, m.id)
            ET.SubElement(link, "site", name=f"{m.id}_sensor", pos="0 0 0",
                          quat=_vec(quat_wxyz(rotation_z_to(np.array(d.joint.axis, float)))))
            ET.SubElement(sensor, "jointpos", name=f"{m.id}_q", joint=m.id)
            ET.SubElement(sensor, "jointvel", name=f"{m.id}_qd", joint=m.id)
            ET.SubElement(sensor, "jointactuatorfrc", name=f"{m.id}_motor_torque",
                          joint=f"{m.id}_rotor" if exact else m.id)
            ET.SubElement(sensor, "torque", name=f"{m.id}_torque_sensor", site=f"{m.id}_sensor")
            body = link
            R_flange, p_flange = rpy_to_matrix(d.flange.rpy), np.array(d.flange.xyz, float)
        else:
            rigid = ET.SubElement(body, "body", name=m.id)
            _pose(rigid, R_mount, p_mount)
            i = d.inertial
            _inertial(rigid, i.mass, i.com, i.ixx, i.iyy, i.izz, i.ixy, i.ixz, i.iyz)
            geom_of(rigid, m.id)
            body = rigid
            R_flange, p_flange = rpy_to_matrix(d.flange.rpy), np.array(d.flange.xyz, float)
    if config.payload is not None:
        p = config.payload
        load = ET.SubElement(body, "body", name="payload")
        _pose(load, R_flange, p_flange)
        _inertial(load, p.mass, p.com, p.ixx, p.iyy, p.izz, p.ixy, p.ixz, p.iyz)
        s = shapes["payload"]
        r = payload_radius(p.mass)
        _cylinder(load, "payload_collision", s.local.start + s.shift, s.local.end + s.shift, r)
    ET.indent(root, space="  ")
    head = (f"<!-- {config.name}: MuJoCo model ({variant} rotors), exported by mrr-toolkit from "
            "its module catalog. -->\n")
    if not exact:
        err = lumped_mass_error(config)
        head += (f"<!-- armature = I_m gamma^2 drops the rotor cross terms gamma_i I_mi "
                 f"z_mi^T z_j of the mass matrix: max |M_exact - M_lumped| / max |M| = "
                 f"{100 * err.relative:.3g} % over {err.samples} configurations within the joint "
                 f"limits (largest term {err.largest:.3g} kg m^2). -->\n")
    return head + ET.tostring(root, encoding="unicode") + "\n"


@dataclass(frozen=True)
class LumpedError:
    """What the ``armature`` variant loses: ``relative`` = max over the sampled configurations of
    max |M_exact - M_lumped| / max |M_exact| [-]; ``largest`` the largest lost term [kg m^2]."""

    relative: float
    largest: float
    samples: int


def lumped_mass_error(config: RobotConfig, samples: int = 200, seed: int = 0) -> LumpedError:
    """The mass-matrix error of the lumped (armature) model against the exact one.

    The lumped model keeps each rotor's reflected inertia I_m gamma^2 on the diagonal and loses
    ``M_ij = gamma_i I_mi z_mi^T z_j(q)`` (j < i, and its mirror): computed from the batched
    coupling terms at ``samples`` configurations drawn within the joint limits (and q = 0).
    """
    from ..coupling import chain_constants, coupling_terms, pair_indices  # noqa: PLC0415
    from ..model import RobotModel  # noqa: PLC0415

    robot = RobotModel.from_config(config)
    rng = np.random.default_rng(seed)
    q = np.vstack([np.zeros(robot.n), rng.uniform(robot.lower, robot.upper, (samples, robot.n))])
    dot = coupling_terms(chain_constants(robot), q).dot
    lost = np.zeros(len(q))
    for c, (i, _j) in enumerate(pair_indices(robot.n)):
        lost = np.maximum(lost, np.abs(robot.gear[i] * robot.I_m[i] * dot[:, c]))
    scale = np.array([np.abs(robot.mass_matrix(x)).max() for x in q])
    return LumpedError(float((lost / scale).max()), float(lost.max()), len(q))
