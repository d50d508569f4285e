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
from xml.sax.saxutils import escape, quoteattr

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


def _joint_args(m: ModuleInstance, parent: str, shift) -> dict:
    """The arguments of the ``mrr_joint_module`` macro for joint module ``m``."""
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
    return args


def _rigid_args(m: ModuleInstance, parent: str, shift) -> tuple[str, dict]:
    """(macro, arguments) of a base (``mrr_base``) or passive module (``mrr_link``)."""
    d = m.datasheet
    common = {**_inertial_args(d.inertial), "length": _num(d.geometry.length),
              "radius": _num(d.geometry.radius), "flange_xyz": _vec(d.flange.xyz),
              "flange_rpy": _vec(d.flange.rpy)}
    if m.kind is Kind.BASE:
        # The base's pedestal stands below its flange, along the base z axis.
        fz = d.flange.xyz[2] if d.flange.xyz[2] > 0 else d.geometry.length
        return "mrr_base", {"name": m.id, **common,
                            "geom_xyz": _vec((0.0, 0.0, fz - d.geometry.length / 2)),
                            "geom_rpy": "0 0 0"}
    seg_xyz, seg_rpy, seg_len = _segment(d.flange.xyz, d.geometry.length)
    common["length"] = seg_len
    material = "mrr_tool" if m.kind is Kind.TOOL else "mrr_link"
    return "mrr_link", {"name": m.id, "parent": parent, "mount_xyz": _vec(m.mount.xyz),
                        "mount_rpy": _vec(m.mount.rpy), **common,
                        "geom_xyz": _shifted(seg_xyz, shift),
                        "geom_rpy": seg_rpy, "material": material}


def _payload_args(config: RobotConfig, parent: str, shift) -> dict:
    """The arguments of the ``mrr_link`` macro for the payload."""
    p = config.payload
    r = payload_radius(p.mass)
    return {"name": "payload", "parent": parent, "mount_xyz": "0 0 0",
            "mount_rpy": "0 0 0", **_inertial_args(p),
            "geom_xyz": _vec(np.array(p.com) + shift), "geom_rpy": "0 0 0",
            "length": _num(2 * r), "radius": _num(r), "flange_xyz": "0 0 0",
            "flange_rpy": "0 0 0", "material": "mrr_tool"}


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
    parts += [_call(macro, args) for macro, args in _macro_calls(config)]
    parts.append("</robot>\n")
    return "".join(parts)


def _macro_calls(config: RobotConfig) -> list[tuple[str, dict]]:
    """(macro, arguments) of every module, base to tip, then of the payload."""
    for i, m in enumerate(config.modules):
        if m.id in RESERVED_LINKS:
            raise ConfigError(config.source, f"modules[{i}].id", m.id,
                              f"is a link name the URDF uses itself ({', '.join(RESERVED_LINKS)})")
    shifts = {s.module: s.shift for s in layout(config)}
    parent = None
    calls = []
    for m in config.modules:
        if m.kind is Kind.JOINT:
            calls.append(("mrr_joint_module", _joint_args(m, parent, shifts[m.id])))
        else:
            calls.append(_rigid_args(m, parent, shifts[m.id]))
        parent = f"{m.id}_flange"
    if config.payload is not None:
        calls.append(("mrr_link", _payload_args(config, parent, shifts["payload"])))
    return calls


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
    return _header(config) + body


def _header(config: RobotConfig) -> str:
    return (f'<?xml version="1.0"?>\n<!-- {config.name}: generated by mrr-toolkit '
            f'{__version__} from its module catalog; edit the configuration, not this file. -->\n')


# ------------------------------------------------------------------ the same URDF without xacro
def _attrs(**kw) -> str:
    return " ".join(f'{k}="{escape(str(v), {chr(34): "&quot;"})}"' for k, v in kw.items())


_INERTIA_KEYS = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _inertial_xml(a: dict, pad: str) -> str:
    return (f"{pad}<inertial>\n{pad}  <origin {_attrs(xyz=a['com'], rpy='0 0 0')}/>\n"
            f"{pad}  <mass {_attrs(value=a['mass'])}/>\n"
            f"{pad}  <inertia {_attrs(**{k: a[k] for k in _INERTIA_KEYS})}/>\n"
            f"{pad}</inertial>\n")


def _cylinder_xml(xyz, rpy, length, radius, material, pad: str, collision: bool) -> str:
    origin = f"<origin {_attrs(xyz=xyz, rpy=rpy)}/>"
    geometry = f"<geometry><cylinder {_attrs(length=length, radius=radius)}/></geometry>"
    out = (f"{pad}<visual>\n{pad}  {origin}\n{pad}  {geometry}\n"
           f"{pad}  <material {_attrs(name=material)}/>\n{pad}</visual>\n")
    if collision:
        out += f"{pad}<collision>\n{pad}  {origin}\n{pad}  {geometry}\n{pad}</collision>\n"
    return out


def _fixed_xml(name: str, parent: str, child: str, xyz: str, rpy: str) -> str:
    return (f"  <joint {_attrs(name=name, type='fixed')}>\n    <parent {_attrs(link=parent)}/>\n"
            f"    <child {_attrs(link=child)}/>\n    <origin {_attrs(xyz=xyz, rpy=rpy)}/>\n"
            "  </joint>\n")


def _frame_xml(name: str, parent: str, xyz: str, rpy: str) -> str:
    """``mrr_frame``: a massless link fixed to its parent."""
    return f"  <link {_attrs(name=name)}/>\n" + _fixed_xml(f"{name}_fixed", parent, name, xyz, rpy)


def _materials_xml() -> str:
    colours = (("mrr_base", "0.35 0.35 0.38 1"), ("mrr_housing", "0.85 0.55 0.15 1"),
               ("mrr_link", "0.75 0.78 0.82 1"), ("mrr_rotor", "0.80 0.15 0.55 1"),
               ("mrr_tool", "0.20 0.45 0.80 1"))
    return "".join(f"  <material {_attrs(name=n)}><color {_attrs(rgba=c)}/></material>\n"
                   for n, c in colours)


def _base_xml(a: dict) -> str:
    """``mrr_base`` of ``urdf/modules/base.urdf.xacro``."""
    name = a["name"]
    return ('  <link name="world"/>\n'
            + _fixed_xml(f"world_to_{name}", "world", name, "0 0 0", "0 0 0")
            + f"  <link {_attrs(name=name)}>\n" + _inertial_xml(a, "    ")
            + _cylinder_xml(a["geom_xyz"], a["geom_rpy"], a["length"], a["radius"], "mrr_base",
                            "    ", True)
            + "  </link>\n" + _frame_xml(f"{name}_flange", name, a["flange_xyz"], a["flange_rpy"]))


def _link_xml(a: dict) -> str:
    """``mrr_link`` of ``urdf/modules/link.urdf.xacro``."""
    name = a["name"]
    return (f"  <link {_attrs(name=name)}>\n" + _inertial_xml(a, "    ")
            + _cylinder_xml(a["geom_xyz"], a["geom_rpy"], a["length"], a["radius"],
                            a["material"], "    ", True)
            + "  </link>\n"
            + _fixed_xml(f"{name}_mount", a["parent"], name, a["mount_xyz"], a["mount_rpy"])
            + _frame_xml(f"{name}_flange", name, a["flange_xyz"], a["flange_rpy"]))


def _joint_module_xml(a: dict) -> str:
    """``mrr_joint_module`` of ``urdf/modules/joint_module.urdf.xacro``."""
    name = a["name"]
    housing, rotor, link = f"{name}_housing", f"{name}_rotor", f"{name}_link"
    rotor_inertia = {"mass": a["rotor_mass"], "com": "0 0 0", "ixx": a["rotor_transverse"],
                     "ixy": "0", "ixz": "0", "iyy": a["rotor_transverse"], "iyz": "0",
                     "izz": a["rotor_axial"]}
    rotor_limit = _attrs(lower="-1e9", upper="1e9", velocity=a["rotor_velocity"],
                         effort=a["motor_limit"])
    limit = _attrs(lower=a["lower"], upper=a["upper"], velocity=a["velocity"], effort=a["effort"])
    return (_frame_xml(housing, a["parent"], a["mount_xyz"], a["mount_rpy"])
            + f"  <link {_attrs(name=rotor)}>\n" + _inertial_xml(rotor_inertia, "    ")
            + _cylinder_xml("0 0 0", "0 0 0", a["rotor_length"], a["rotor_radius"], "mrr_rotor",
                            "    ", False)
            + "  </link>\n"
            + f"  <joint {_attrs(name=f'{name}_rotor_joint', type='revolute')}>\n"
            f"    <parent {_attrs(link=housing)}/>\n    <child {_attrs(link=rotor)}/>\n"
            f"    <origin {_attrs(xyz=a['rotor_xyz'], rpy=a['rotor_rpy'])}/>\n"
            '    <axis xyz="0 0 1"/>\n'
            f"    <limit {rotor_limit}/>\n"
            f"    <mimic {_attrs(joint=name, multiplier=a['gear_ratio'], offset='0')}/>\n"
            "  </joint>\n"
            + f"  <link {_attrs(name=link)}>\n" + _inertial_xml(a, "    ")
            + _cylinder_xml(a["housing_xyz"], a["housing_rpy"], a["housing_length"],
                            a["housing_radius"], "mrr_housing", "    ", False)
            + _cylinder_xml(a["link_xyz"], a["link_rpy"], a["link_length"], a["link_radius"],
                            "mrr_link", "    ", True)
            + "  </link>\n"
            + f"  <joint {_attrs(name=name, type='revolute')}>\n"
            f"    <parent {_attrs(link=housing)}/>\n    <child {_attrs(link=link)}/>\n"
            '    <origin xyz="0 0 0" rpy="0 0 0"/>\n'
            f"    <axis {_attrs(xyz=a['axis'])}/>\n"
            f"    <limit {limit}/>\n"
            f"    <dynamics {_attrs(damping=a['damping'], friction=a['friction'])}/>\n"
            "  </joint>\n"
            + _frame_xml(f"{name}_flange", link, a["flange_xyz"], a["flange_rpy"])
            + f"  <transmission {_attrs(name=f'{name}_transmission')}>\n"
            "    <type>transmission_interface/SimpleTransmission</type>\n"
            "    <plugin>transmission_interface/SimpleTransmission</plugin>\n"
            f"    <joint {_attrs(name=name, role='joint1')}>\n"
            "      <hardwareInterface>hardware_interface/EffortJointInterface</hardwareInterface>\n"
            f"      <mechanical_reduction>{a['gear_ratio']}</mechanical_reduction>\n"
            "      <offset>0</offset>\n"
            "    </joint>\n"
            f"    <actuator {_attrs(name=f'{name}_motor', role='actuator1')}>\n"
            f"      <mechanicalReduction>{a['gear_ratio']}</mechanicalReduction>\n"
            "    </actuator>\n"
            "  </transmission>\n")


_RENDER = {"mrr_base": _base_xml, "mrr_link": _link_xml, "mrr_joint_module": _joint_module_xml}


def build_urdf_direct(config: RobotConfig) -> str:
    """The URDF of ``config`` as :func:`build_urdf` writes it, rendered by Python string
    templates that mirror the macros of ``urdf/modules/`` instead of by xacro (about 10x faster).

    The same elements in the same order with the same attribute values (the numbers are the
    same strings), the same ``<mrr_toolkit>`` datasheets; only whitespace, attribute order and
    the templates' comments differ. ``tests/test_assemble_fast.py`` checks that both documents
    are equal element by element, and that Pinocchio builds identical models from them.
    """
    parts = [_header(config), f"<robot {_attrs(name=config.name)}>\n", _materials_xml()]
    parts += [_RENDER[macro](args) for macro, args in _macro_calls(config)]
    meta = _attrs(robot=config.name, version=__version__, gravity=_vec(config.gravity))
    parts.append(f"  <mrr_toolkit {meta}>\n")
    parts += [f"    <module {_attrs(data=_datasheet_json(m))}/>\n" for m in config.joint_modules]
    parts.append("  </mrr_toolkit>\n</robot>\n")
    return "".join(parts)


def robot_model_fast(config: RobotConfig):
    """The :class:`mrr_toolkit.model.RobotModel` of ``config``, as
    ``RobotModel.from_config(config)`` builds it, without the xacro pass and without a file:
    the URDF text is rendered in memory by :func:`build_urdf_direct` and handed to Pinocchio.

    The models are identical (bodies, masses, inertias, placements, joint limits, the mass
    matrix and the coupling terms at any configuration: ``tests/test_assemble_fast.py``); the
    model's ``urdf`` is the direct text (the same document, formatted differently). For a
    6-module arm about 3 ms instead of 35 ms, which matters where many candidates are
    assembled (design-space exploration).
    """
    from .model import RobotModel  # noqa: PLC0415 - model builds on assembly, not the reverse
    from .urdf_data import UrdfRobot  # noqa: PLC0415

    robot = UrdfRobot(config.name, build_urdf_direct(config), config.joint_names,
                      tuple(m.datasheet for m in config.joint_modules), config.gravity,
                      config.source)
    return RobotModel(robot)
