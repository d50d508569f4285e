"""Assembly: a robot configuration and its datasheets, through the xacro macros, to one URDF.

The configuration becomes one xacro document that includes the module templates of
``urdf/modules/`` and calls one macro per module, each hung on the previous module's output
flange. Python computes only derived numbers (shape placements, the rotor frame that carries the
actual rotor axis); the ``xacro`` library does the macro work. The same configuration gives a
byte-identical URDF: numbers are written with ``repr`` and nothing time- or machine-dependent goes
in.

The URDF also carries, in an ``<mrr_toolkit>`` element that URDF parsers ignore, each joint
module's datasheet as JSON, so that a URDF alone is enough for ``mrr-config bounds``.
"""

from __future__ import annotations

import dataclasses
import json
import math
from xml.sax.saxutils import quoteattr

import numpy as np

from . import __version__
from .catalog import JointModule, Kind, matrix_to_rpy, rotation_z_to
from .config import ModuleInstance, RobotConfig
from .resources import templates_dir

_MACRO_FILES = ("base.urdf.xacro", "joint_module.urdf.xacro", "link.urdf.xacro")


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


def _joint_call(m: ModuleInstance, parent: str) -> str:
    d: JointModule = m.datasheet
    seg_xyz, seg_rpy, seg_len = _segment(d.flange.xyz, d.geometry.length)
    rotor_R = rotation_z_to(d.rotor.actual_axis())
    radius = d.geometry.radius
    args = {
        "name": m.id, "parent": parent,
        "mount_xyz": _vec(m.mount.xyz), "mount_rpy": _vec(m.mount.rpy),
        "axis": _vec(d.joint.axis), "lower": _num(d.joint.lower), "upper": _num(d.joint.upper),
        "velocity": _num(d.joint.velocity), "effort": _num(d.joint.effort),
        **_inertial_args(d.link),
        "link_xyz": seg_xyz, "link_rpy": seg_rpy, "link_length": seg_len,
        "link_radius": _num(radius), "housing_radius": _num(1.35 * radius),
        "housing_length": _num(2.4 * radius),
        "housing_rpy": _vec(matrix_to_rpy(rotation_z_to(np.array(d.joint.axis)))),
        "flange_xyz": _vec(d.flange.xyz), "flange_rpy": _vec(d.flange.rpy),
        "rotor_xyz": _vec(d.rotor.xyz), "rotor_rpy": _vec(matrix_to_rpy(rotor_R)),
        "rotor_mass": _num(d.rotor.mass), "rotor_axial": _num(d.rotor.inertia),
        "rotor_transverse": _num(d.rotor.inertia_transverse),
        "rotor_length": _num(0.8 * radius), "rotor_radius": _num(0.9 * radius),
        "gear_ratio": _num(d.gear_ratio), "motor_limit": _num(d.motor_torque_limit),
        "rotor_velocity": _num(d.joint.velocity * d.gear_ratio),
    }
    return _call("mrr_joint_module", args)


def _rigid_call(m: ModuleInstance, parent: str) -> str:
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
                              "mount_rpy": _vec(m.mount.rpy), **common, "geom_xyz": seg_xyz,
                              "geom_rpy": seg_rpy, "material": material})


def _payload_call(config: RobotConfig, parent: str) -> str:
    p = config.payload
    r = max(0.02, (p.mass / 8000.0 * 3 / (4 * math.pi)) ** (1 / 3))
    return _call("mrr_link", {"name": "payload", "parent": parent, "mount_xyz": "0 0 0",
                              "mount_rpy": "0 0 0", **_inertial_args(p),
                              "geom_xyz": _vec(p.com), "geom_rpy": "0 0 0", "length": _num(2 * r),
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
    parent = None
    for m in config.modules:
        if m.kind is Kind.JOINT:
            parts.append(_joint_call(m, parent))
        else:
            parts.append(_rigid_call(m, parent))
        parent = f"{m.id}_flange"
    if config.payload is not None:
        parts.append(_payload_call(config, parent))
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
