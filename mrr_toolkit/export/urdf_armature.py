"""URDF with the rotors folded into joint armature, for consumers without mimic joints.

Each rotor stays as a link, fixed to its housing (its mass and inertia ride on link i-1, so
every consumer merges them as it merges any fixed link), and loses its joint and mimic element.
Its spin is stated the way Drake reads it, inside the transmission's actuator::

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


def urdf_armature_text(config: RobotConfig) -> str:
    """The URDF of ``config`` with fixed rotors and Drake's rotor tags."""
    ET.register_namespace("drake", DRAKE_NS)
    root = ET.fromstring(build_urdf(config))
    gears = {m.id: m.datasheet for m in config.joint_modules}
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        if mimic is None:
            continue
        joint.set("type", "fixed")
        for tag in ("mimic", "axis", "limit"):
            for e in joint.findall(tag):
                joint.remove(e)
    for t in root.findall("transmission"):
        name = t.find("joint").get("name")
        sheet = gears[name]
        act = t.find("actuator")
        ET.SubElement(act, f"{{{DRAKE_NS}}}rotor_inertia", value=repr(float(sheet.rotor.inertia)))
        ET.SubElement(act, f"{{{DRAKE_NS}}}gear_ratio", value=repr(float(sheet.gear_ratio)))
    ET.indent(root, space="  ")
    return ('<?xml version="1.0"?>\n'
            f"<!-- {config.name}: rotors as joint armature (drake:rotor_inertia, "
            "drake:gear_ratio), exported by mrr-toolkit. -->\n"
            + ET.tostring(root, encoding="unicode") + "\n")
