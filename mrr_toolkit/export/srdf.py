"""SRDF (MoveIt convention): the planning group and the collision pairs a planner may skip.

Pairs disabled, each with MoveIt's reason ``Adjacent``: links of the same rigid body (a module and
the rigid modules fixed to it) and links of two bodies joined by one joint. The collision layout
(:mod:`mrr_toolkit.collision_layout`) already keeps those apart at every angle, so disabling them
loses nothing; every other pair is checked. ``mrr-config build -o robot.urdf`` writes the SRDF
beside the URDF as ``robot.srdf`` (:func:`srdf_path_for`).
"""

from __future__ import annotations

import itertools
import xml.etree.ElementTree as ET
from pathlib import Path

from ..catalog import Kind
from ..collision_layout import layout
from ..config import RobotConfig


def collision_link(config: RobotConfig, module_id: str) -> str:
    """The URDF link that carries a module's collision cylinder."""
    for m in config.modules:
        if m.id == module_id:
            return f"{m.id}_link" if m.kind is Kind.JOINT else m.id
    return module_id  # the payload


def adjacent_pairs(config: RobotConfig) -> list[tuple[str, str]]:
    """(link, link) pairs on the same rigid body or on two bodies joined by one joint."""
    shapes = layout(config)
    pairs = []
    for a, b in itertools.combinations(shapes, 2):
        if abs(a.body - b.body) <= 1:
            pairs.append((collision_link(config, a.module), collision_link(config, b.module)))
    return pairs


def srdf_text(config: RobotConfig) -> str:
    """The SRDF document of ``config``."""
    root = ET.Element("robot", name=config.name)
    group = ET.SubElement(root, "group", name="arm")
    base = config.modules[0].id
    tip = f"{config.modules[-1].id}_flange"
    ET.SubElement(group, "chain", base_link=base, tip_link=tip)
    home = ET.SubElement(root, "group_state", name="zero", group="arm")
    for name in config.joint_names:
        ET.SubElement(home, "joint", name=name, value="0")
    for m in config.joint_modules:  # the rotors follow their joints (mimic): never planned
        ET.SubElement(root, "passive_joint", name=f"{m.id}_rotor_joint")
    for a, b in adjacent_pairs(config):
        ET.SubElement(root, "disable_collisions", link1=a, link2=b, reason="Adjacent")
    ET.indent(root, space="  ")
    return ('<?xml version="1.0"?>\n'
            f"<!-- {config.name}: semantic description, exported by mrr-toolkit. -->\n"
            + ET.tostring(root, encoding="unicode") + "\n")


def srdf_path_for(urdf_path: Path | str) -> Path:
    """Where the SRDF of a URDF goes: beside it, ``.srdf`` for ``.urdf``."""
    return Path(urdf_path).with_suffix(".srdf")
