"""Assembly: a robot configuration and its datasheets, through the xacro macros, to one URDF.

The configuration becomes one xacro document that includes the module templates of
``urdf/modules/`` and calls one macro per module, each hung on the previous module's output
flange. Python computes only derived numbers (shape placements, the rotor frame that carries the
actual rotor axis); the ``xacro`` library does the macro work. The same configuration gives a
byte-identical URDF: numbers are written with ``repr`` and nothing time- or machine-dependent goes
in.

The URDF also carries, in an ``<mrr_toolkit>`` element that URDF parsers ignore, each joint
module's datasheet as JSON, so that a URDF alone is enough for ``mrr-config bounds``.

What other consumers need, and how it is met:

* the root is a link ``world`` without inertia, the base fixed to it;
* collision cylinders are laid out by :mod:`mrr_toolkit.collision_layout` (adjacent bodies are
  separated by a plane normal to their joint axis at every angle; rotors are visual only);
* rotor floors: MuJoCo refuses a moving body with mass or inertia below its mjMINVAL (1e-15).
  A rotor whose datasheet mass is below :data:`ROTOR_MASS_FLOOR` (the paper's modules count the
  rotor's mass in the link) is written with that mass, on its own axis; its inertias are floored
  at :data:`ROTOR_INERTIA_FLOOR`. A point mass of 1e-12 kg at <= 3 m from an axis changes M(q)
  by <= 1e-11 kg m^2 (a test bounds the change of M and h against the unfloored URDF);
* ``<dynamics damping friction>`` of each joint from the datasheet's nominal friction.
"""

from __future__ import annotations

import dataclasses
import json
from xml.sax.saxutils import quoteattr

import numpy as np

from . import __version__
from .catalog import JointModule, Kind, matrix_to_rpy, rotation_z_to
from .collision_layout import layout, payload_radius
from .config import ModuleInstance, RobotConfig
from .errors import ConfigError
from .resources import templates_dir

_MACRO_FILES = ("base.urdf.xacro", "joint_module.urdf.xacro", "link.urdf.xacro")

#: Smallest rotor mass written to the URDF [kg] (see the module docstring).
ROTOR_MASS_FLOOR = 1e-12
#: Smallest rotor principal inertia written to the URDF [kg m^2].
ROTOR_INERTIA_FLOOR = 1e-12
#: Link names the templates add besides the modules' own.
RESERVED_LINKS = ("world",)


def _num(x: float) -> str:
    x = float(f"{float(x):.15g}")  # drop float noise such as 0.036000000000000004
    if x == 0.0:
        return "0"  # also folds -0.0
    return repr(x)


def _vec(v) -> str:
    return " ".join(_num(x) for x in v)


def _inertial_args(inertial) -> dict:
    return {"mass": _num(inertial.mass), "com": _vec(inertial.com), "ixx": _num(inertial.ixx),
            "ixy": _num(inertial.ixy), "ixz": _num(inertial.ixz), "iyy": _num(inertial.iyy),
            "iyz": _num(inertial.iyz), "izz": _num(inertial.izz)}


def _segment(xyz, fallback_length: float) -> tuple[str, str, str]:
    """Origin xyz, rpy and length of a cylinder from the frame origin to point ``xyz``."""
    v = np.array(xyz, dtype=float)
    n = float(np.linalg.norm(v))
    if n < 1e-9:
        return "0 0 0", "0 0 0", _num(fallback_length)
    return _vec(v / 2), _vec(matrix_to_rpy(rotation_z_to(v))), _num(n)


def _call(macro: str, args: dict) -> str:
    attrs = " ".join(f"{k}={quoteattr(v)}" for k, v in args.items())
    return f"  <xacro:{macro} {attrs}/>\n"


def _shifted(xyz: str, shift) -> str:
    return _vec(np.array([float(x) for x in xyz.split()]) + np.asarray(shift))


def joint_dynamics(d: JointModule) -> tuple[float, float]:
    """(damping [N m s/rad], friction [N m]) of the joint, link side, from the nominal motor-side
    friction: gear * b and gear * f_c (URDF has no stiction decay nor f_q)."""
    nom = d.friction.nominal
    return d.gear_ratio * nom.b, d.gear_ratio * nom.f_c


def rotor_inertial(d: JointModule) -> tuple[float, float, float]:
    """(mass [kg], axial, transverse inertia [kg m^2]) of the rotor as written, floors applied."""
    return (max(d.rotor.mass, ROTOR_MASS_FLOOR), max(d.rotor.inertia, ROTOR_INERTIA_FLOOR),
            max(d.rotor.inertia_transverse, ROTOR_INERTIA_FLOOR))


def _joint_call(m: ModuleInstance, parent: str, shift) -> str:
    d: JointModule = m.datasheet
    seg_xyz, seg_rpy, seg_len = _segment(d.flange.xyz, d.geometry.length)
    rotor_R = rotation_z_to(d.rotor.actual_axis())
    radius = d.geometry.radius
    axis = np.array(d.joint.axis, dtype=float)
    offset = float(axis @ shift) / float(np.linalg.norm(axis))
    lo, hi = -1.2 * radius, max(1.2 * radius, offset + radius)  # the housing spans the offset
    damping, friction = joint_dynamics(d)
    mass, axial, transverse = rotor_inertial(d)
    args = {
        "name": m.id, "parent": parent,
        "mount_xyz": _vec(m.mount.xyz), "mount_rpy": _vec(m.mount.rpy),
        "axis": _vec(d.joint.axis), "lower": _num(d.joint.lower), "upper": _num(d.joint.upper),
        "velocity": _num(d.joint.velocity), "effort": _num(d.joint.effort),
        "damping": _num(damping), "friction": _num(friction),
        **_inertial_args(d.link),
        "link_xyz": _shifted(seg_xyz, shift), "link_rpy": seg_rpy, "link_length": seg_len,
        "link_radius": _num(radius), "housing_radius": _num(1.35 * radius),
        "housing_xyz": _vec(axis / np.linalg.norm(axis) * (lo + hi) / 2),
        "housing_length": _num(hi - lo),
        "housing_rpy": _vec(matrix_to_rpy(rotation_z_to(axis))),
        "flange_xyz": _vec(d.flange.xyz), "flange_rpy": _vec(d.flange.rpy),
        "rotor_xyz": _vec(d.rotor.xyz), "rotor_rpy": _vec(matrix_to_rpy(rotor_R)),
        "rotor_mass": _num(mass), "rotor_axial": _num(axial),
        "rotor_transverse": _num(transverse),
        "rotor_length": _num(0.8 * radius), "rotor_radius": _num(0.9 * radius),
        "gear_ratio": _num(d.gear_ratio), "motor_limit": _num(d.motor_torque_limit),
        "rotor_velocity": _num(d.joint.velocity * d.gear_ratio),
    }
    return _call("mrr_joint_module", args)


def _rigid_call(m: ModuleInstance, parent: str, shift) -> str:
    d = m.datasheet
    common = {**_inertial_args(d.inertial), "length": _num(d.geometry.length),
              "radius": _num(d.geometry.radius), "flange_xyz": _vec(d.flange.xyz),
              "flange_rpy": _vec(d.flange.rpy)}
    if m.kind is Kind.BASE:
        # The base's pedestal stands below its flange, along the base z axis.
        fz = d.flange.xyz[2] if d.flange.xyz[2] > 0 else d.geometry.length
        return _call("mrr_base", {"name": m.id, **common,
                                  "geom_xyz": _vec((0.0, 0.0, fz - d.geometry.length / 2)),
                                  "geom_rpy": "0 0 0"})
    seg_xyz, seg_rpy, seg_len = _segment(d.flange.xyz, d.geometry.length)
    common["length"] = seg_len
    material = "mrr_tool" if m.kind is Kind.TOOL else "mrr_link"
    return _call("mrr_link", {"name": m.id, "parent": parent, "mount_xyz": _vec(m.mount.xyz),
                              "mount_rpy": _vec(m.mount.rpy), **common,
                              "geom_xyz": _shifted(seg_xyz, shift),
                              "geom_rpy": seg_rpy, "material": material})


def _payload_call(config: RobotConfig, parent: str, shift) -> str:
    p = config.payload
    r = payload_radius(p.mass)
    return _call("mrr_link", {"name": "payload", "parent": parent, "mount_xyz": "0 0 0",
                              "mount_rpy": "0 0 0", **_inertial_args(p),
                              "geom_xyz": _vec(np.array(p.com) + shift), "geom_rpy": "0 0 0", "length": _num(2 * r),
                              "radius": _num(r), "flange_xyz": "0 0 0", "flange_rpy": "0 0 0",
                              "material": "mrr_tool"})


def _datasheet_json(m: ModuleInstance) -> str:
    data = dataclasses.asdict(m.datasheet)
    return json.dumps({"id": m.id, "index": m.index, "mount": dataclasses.asdict(m.mount),
                       "datasheet": data}, sort_keys=True, separators=(",", ":"))


def xacro_document(config: RobotConfig) -> str:
    """The xacro document (text) that calls one module macro per module of ``config``."""
    tdir = templates_dir()
    parts = ['<?xml version="1.0"?>\n',
             f'<robot name="{config.name}" xmlns:xacro="http://www.ros.org/wiki/xacro">\n']
    parts += [f'  <xacro:include filename="{tdir / f}"/>\n' for f in _MACRO_FILES]
    parts.append("  <xacro:mrr_materials/>\n")
    for i, m in enumerate(config.modules):
        if m.id in RESERVED_LINKS:
            raise ConfigError(config.source, f"modules[{i}].id", m.id,
                              f"is a link name the URDF uses itself ({', '.join(RESERVED_LINKS)})")
    shifts = {s.module: s.shift for s in layout(config)}
    parent = None
    for m in config.modules:
        if m.kind is Kind.JOINT:
            parts.append(_joint_call(m, parent, shifts[m.id]))
        else:
            parts.append(_rigid_call(m, parent, shifts[m.id]))
        parent = f"{m.id}_flange"
    if config.payload is not None:
        parts.append(_payload_call(config, parent, shifts["payload"]))
    parts.append("</robot>\n")
    return "".join(parts)


def _append_metadata(doc, config: RobotConfig) -> None:
    """Add the ``<mrr_toolkit>`` element with the datasheets to the processed document.

    It is added after xacro has run, so that text in the datasheets (a description holding
    ``${...}`` or ``$(...)``) is data, never a xacro expression.
    """
    root = doc.documentElement
    meta = doc.createElement("mrr_toolkit")
    meta.setAttribute("robot", config.name)
    meta.setAttribute("version", __version__)
    meta.setAttribute("gravity", _vec(config.gravity))
    for m in config.joint_modules:
        element = doc.createElement("module")
        element.setAttribute("data", _datasheet_json(m))
        meta.appendChild(element)
    root.appendChild(meta)


def build_urdf(config: RobotConfig) -> str:
    """The URDF text of ``config`` (deterministic)."""
    import xacro  # noqa: PLC0415 - imported here so that `mrr-config --help` stays fast
    import xml.dom.minidom  # noqa: PLC0415

    text = xacro_document(config)
    xacro.init_stacks(None)  # xacro keeps global state between documents
    doc = xml.dom.minidom.parseString(text)
    xacro.process_doc(doc)
    _append_metadata(doc, config)
    body = doc.documentElement.toprettyxml(indent="  ")
    header = (f'<?xml version="1.0"?>\n<!-- {config.name}: generated by mrr-toolkit '
              f'{__version__} from its module catalog; edit the configuration, not this file. -->\n')
    return header + body
