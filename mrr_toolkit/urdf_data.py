"""The module data a mrr-toolkit URDF carries beside its kinematics and inertias.

URDF has no place for friction, torque-sensor or rotor-alignment data. :mod:`assemble` writes each
joint module's datasheet as JSON into an ``<mrr_toolkit>`` element that URDF parsers ignore; this
module reads it back, so that a URDF alone is enough for the analysis.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from .catalog import (Frame, FrictionParams, FrictionSpec, Geometry, Inertial, JointModule,
                      JointSpec, RotorSpec, SensorSpec)
from .errors import InputFileError


@dataclass(frozen=True)
class UrdfRobot:
    """A URDF's text, its robot name and its joint modules' datasheets (base to tip).

    Attributes:
        name: the robot name.
        urdf: the URDF text.
        joint_ids: names of the joint modules' joints, base to tip.
        datasheets: the datasheet of each, same order.
        gravity: gravity vector [m/s^2] the model uses.
        source: where the URDF came from.
    """

    name: str
    urdf: str
    joint_ids: tuple[str, ...]
    datasheets: tuple[JointModule, ...]
    gravity: tuple[float, float, float]
    source: str


def _tuple(v):
    return tuple(float(x) for x in v)


def joint_module_from_dict(d: dict) -> JointModule:
    """Rebuild a :class:`JointModule` from ``dataclasses.asdict`` output."""
    fr = d["friction"]
    return JointModule(
        type=d["type"], description=d["description"],
        link=Inertial(**{**d["link"], "com": _tuple(d["link"]["com"])}),
        geometry=Geometry(**d["geometry"]),
        flange=Frame(_tuple(d["flange"]["xyz"]), _tuple(d["flange"]["rpy"])),
        joint=JointSpec(**{**d["joint"], "axis": _tuple(d["joint"]["axis"])}),
        rotor=RotorSpec(**{**d["rotor"], "xyz": _tuple(d["rotor"]["xyz"]),
                           "axis": _tuple(d["rotor"]["axis"]),
                           "misalignment_axis": _tuple(d["rotor"]["misalignment_axis"])}),
        gear_ratio=float(d["gear_ratio"]), motor_torque_limit=float(d["motor_torque_limit"]),
        friction=FrictionSpec(FrictionParams(**fr["nominal"]), FrictionParams(**fr["low"]),
                              FrictionParams(**fr["high"]), float(fr["rho_f"])),
        sensor=SensorSpec(**d["sensor"]))


def read_urdf_robot(path: Path | str, gravity=(0.0, 0.0, -9.81)) -> UrdfRobot:
    """Read a URDF written by ``mrr-config build``; one-line errors when it cannot be used."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputFileError(path, "no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputFileError(path, f"cannot be read ({exc.__class__.__name__})") from None
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputFileError(path, f"not valid XML: {exc}") from None
    if root.tag != "robot":
        raise InputFileError(path, f"top element is <{root.tag}>, expected a URDF <robot>")
    block = root.find("mrr_toolkit")
    if block is None:
        raise InputFileError(path, "has no rotor and sensor data (no <mrr_toolkit> element): "
                                   "build the URDF with `mrr-config build CONFIG -o FILE`, or pass "
                                   "the configuration itself")
    mimics = {j.get("name"): j.find("mimic") for j in root.iter("joint")}
    ids, sheets = [], []
    for element in block.iter("module"):
        try:
            entry = json.loads(element.get("data", ""))
            sheet = joint_module_from_dict(entry["datasheet"])
            joint_id = entry["id"]
        except (ValueError, KeyError, TypeError) as exc:
            raise InputFileError(path, f"<mrr_toolkit> module data is corrupt ({exc})") from None
        rotor = mimics.get(f"{joint_id}_rotor_joint")
        if joint_id not in mimics or rotor is None or rotor.get("joint") != joint_id:
            raise InputFileError(path, f"joint module {joint_id} has no rotor joint "
                                       f"'{joint_id}_rotor_joint' with <mimic joint="
                                       f"\"{joint_id}\">: the URDF lacks its rotor data")
        ids.append(joint_id)
        sheets.append(sheet)
    if not ids:
        raise InputFileError(path, "<mrr_toolkit> lists no joint module")
    if block.get("gravity"):
        try:
            gravity = _tuple(block.get("gravity").split())
        except ValueError:
            raise InputFileError(path, "<mrr_toolkit gravity> is not three numbers") from None
    return UrdfRobot(root.get("name", path.stem), text, tuple(ids), tuple(sheets),
                     _tuple(gravity), str(path))
