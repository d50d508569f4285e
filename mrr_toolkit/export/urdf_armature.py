"""URDF with the rotors folded into joint armature, for consumers without mimic joints.

Each rotor link is removed: its mass and inertia are added to its housing's link (link i-1, the
rigid-body sum about that link's frame) and its visuals move there, so the file has one joint
and one moving link per module. Its spin is stated the way Drake reads it, inside the
transmission's actuator::

    <drake:rotor_inertia value="I_m"/>  <drake:gear_ratio value="gamma"/>

which Drake turns into the reflected inertia ``I_m gamma^2`` on the joint (armature). That is
the diagonal approximation: the cross terms ``gamma_i I_mi z_mi^T z_j`` of the exact model are
lost (see :mod:`mrr_toolkit.export.mjcf`). No other URDF consumer reads a rotor inertia
(Pinocchio, MuJoCo's URDF import, roboticstoolbox and Gazebo have no tag for it): use the MJCF
export for MuJoCo, and ``model.armature`` in Pinocchio.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

from ..assemble import build_urdf
from ..config import RobotConfig

DRAKE_NS = "http://drake.mit.edu"


def _placement(element):
    """The SE3 of an ``<origin>`` child of ``element`` (identity when absent)."""
    import numpy as np  # noqa: PLC0415
    import pinocchio as pin  # noqa: PLC0415

    o = element.find("origin") if element is not None else None
    xyz = [float(x) for x in (o.get("xyz", "0 0 0") if o is not None else "0 0 0").split()]
    rpy = [float(x) for x in (o.get("rpy", "0 0 0") if o is not None else "0 0 0").split()]
    return pin.SE3(pin.rpy.rpyToMatrix(np.array(rpy)), np.array(xyz))


def _inertia(link):
    """The link's ``<inertial>`` as a Pinocchio Inertia about the link frame (zero if none)."""
    import numpy as np  # noqa: PLC0415
    import pinocchio as pin  # noqa: PLC0415

    inertial = link.find("inertial")
    if inertial is None:
        return pin.Inertia.Zero()
    m = float(inertial.find("mass").get("value"))
    i = inertial.find("inertia")
    v = {k: float(i.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    I_com = np.array([[v["ixx"], v["ixy"], v["ixz"]], [v["ixy"], v["iyy"], v["iyz"]],
                      [v["ixz"], v["iyz"], v["izz"]]])
    frame = _placement(inertial)
    return frame.act(pin.Inertia(m, np.zeros(3), I_com))


def _set_inertia(link, inertia) -> None:
    """Write a Pinocchio Inertia (about the link frame) as the link's ``<inertial>``."""
    for e in link.findall("inertial"):
        link.remove(e)
    inertial = ET.Element("inertial")
    c = inertia.lever
    ET.SubElement(inertial, "origin", xyz=" ".join(repr(float(x)) for x in c), rpy="0 0 0")
    ET.SubElement(inertial, "mass", value=repr(float(inertia.mass)))
    I = inertia.inertia
    ET.SubElement(inertial, "inertia", ixx=repr(float(I[0, 0])), ixy=repr(float(I[0, 1])),
                  ixz=repr(float(I[0, 2])), iyy=repr(float(I[1, 1])), iyz=repr(float(I[1, 2])),
                  izz=repr(float(I[2, 2])))
    link.insert(0, inertial)


def _merge_rotor(root, joint) -> None:
    """Remove the rotor link of ``joint`` and its joint; its inertia and visuals go to the
    housing's link."""
    import pinocchio as pin  # noqa: PLC0415

    links = {link.get("name"): link for link in root.findall("link")}
    parent, child = links[joint.find("parent").get("link")], links[joint.find("child").get("link")]
    parent_M_child = _placement(joint)
    _set_inertia(parent, _inertia(parent) + parent_M_child.act(_inertia(child)))
    for visual in child.findall("visual"):
        M = parent_M_child * _placement(visual)
        for o in visual.findall("origin"):
            visual.remove(o)
        ET.SubElement(visual, "origin", xyz=" ".join(repr(float(x)) for x in M.translation),
                      rpy=" ".join(repr(float(x)) for x in pin.rpy.matrixToRpy(M.rotation)))
        parent.append(visual)
    root.remove(joint)
    root.remove(child)


def urdf_armature_text(config: RobotConfig) -> str:
    """The URDF of ``config`` with the rotors merged into their housings and Drake's tags."""
    ET.register_namespace("drake", DRAKE_NS)
    root = ET.fromstring(build_urdf(config))
    gears = {m.id: m.datasheet for m in config.joint_modules}
    for joint in root.findall("joint"):
        if joint.find("mimic") is not None:
            _merge_rotor(root, joint)
    for t in root.findall("transmission"):
        name = t.find("joint").get("name")
        sheet = gears[name]
        act = t.find("actuator")
        ET.SubElement(act, f"{{{DRAKE_NS}}}rotor_inertia", value=repr(float(sheet.rotor.inertia)))
        ET.SubElement(act, f"{{{DRAKE_NS}}}gear_ratio", value=repr(float(sheet.gear_ratio)))
    ET.indent(root, space="  ")
    return ('<?xml version="1.0"?>\n'
            f"<!-- {config.name}: rotors merged into their housings, their spin as joint "
            "armature (drake:rotor_inertia, drake:gear_ratio), exported by mrr-toolkit. -->\n"
            + ET.tostring(root, encoding="unicode") + "\n")
