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

from .catalog import (DEFAULT_SPATIAL_FREQUENCY, Frame, FrictionParams, FrictionSpec, Geometry,
                      Inertial, JointModule,
                      JointSpec, RotorSpec, SensorSpec)
from .config import check_module_count
from .errors import InputFileError
from .limits import URDF_BYTES_MAX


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
                              FrictionParams(**fr["high"]), float(fr["rho_f"]),
                              float(fr.get("spatial_frequency", DEFAULT_SPATIAL_FREQUENCY))),
        sensor=SensorSpec(**d["sensor"]))


def check_parses(path, text: str) -> None:
    """urdfdom (inside Pinocchio) must read the URDF too: XML that is well formed but that it
    refuses (e.g. stray processing instructions or text) is one line, not an internal error.
    Its own console messages are kept off the terminal."""
    import os  # noqa: PLC0415
    import sys  # noqa: PLC0415
    import tempfile  # noqa: PLC0415

    import pinocchio as pin  # noqa: PLC0415

    sys.stderr.flush()
    saved = os.dup(2)
    try:
        with tempfile.TemporaryFile() as sink:
            os.dup2(sink.fileno(), 2)
            try:
                pin.buildModelFromXML(text)
            except (ValueError, RuntimeError) as exc:
                raise InputFileError(path, f"the URDF parser refuses it "
                                           f"({str(exc).splitlines()[0][:120]})") from None
            finally:
                os.dup2(saved, 2)
    finally:
        os.close(saved)


def read_urdf_robot(path: Path | str, gravity=(0.0, 0.0, -9.81)) -> UrdfRobot:
    """Read a URDF written by ``mrr-config build``; one-line errors when it cannot be used.

    The file is validated and its module data cross-checked against its body before anything
    else reads it (:mod:`mrr_toolkit.validate_urdf`).
    """
    from .schema import read_text_input  # noqa: PLC0415
    from .validate_urdf import (  # noqa: PLC0415
        check_against_body, check_gravity, check_structure, datasheet_from_data,
        refuse_doctype)

    path = Path(path)
    try:
        text = read_text_input(path, URDF_BYTES_MAX, "a URDF")
    except FileNotFoundError:
        raise InputFileError(path, "no such file") from None
    except IsADirectoryError:
        raise InputFileError(path, "is a directory, expected a URDF") from None
    except UnicodeDecodeError:
        raise InputFileError(path, "is not UTF-8 text, expected a URDF") from None
    except OSError as exc:
        if isinstance(exc, InputFileError):
            raise
        raise InputFileError(path, f"cannot be read ({exc.strerror or exc.__class__.__name__})") \
            from None
    refuse_doctype(path, text)
    try:
        root = ET.fromstring(text)
    except ET.ParseError as exc:
        raise InputFileError(path, f"not valid XML: {exc}") from None
    if root.tag != "robot":
        raise InputFileError(path, f"top element is <{root.tag[:40]}>, expected a URDF <robot>")
    blocks = root.findall("mrr_toolkit")
    if not blocks:
        raise InputFileError(path, "has no rotor and sensor data (no <mrr_toolkit> element): "
                                   "build the URDF with `mrr-config build CONFIG -o FILE`, or pass "
                                   "the configuration itself")
    if len(blocks) > 1:
        raise InputFileError(path, "has more than one <mrr_toolkit> element")
    block = blocks[0]
    ids, sheets = [], []
    for index, element in enumerate(block.iter("module")):
        if element.get("data") is None:
            raise InputFileError(path, f"<mrr_toolkit> module {index + 1}: no data attribute "
                                       f"(the module's JSON)")
        try:
            entry = json.loads(element.get("data"))
        except (ValueError, RecursionError) as exc:
            raise InputFileError(path, f"<mrr_toolkit> module {index + 1}: its data is "
                                       f"corrupt ({exc.__class__.__name__})") from None
        joint_id, sheet = datasheet_from_data(path, entry, index)
        if joint_id in ids:
            raise InputFileError(path, f"<mrr_toolkit> lists module {joint_id} twice")
        ids.append(joint_id)
        sheets.append(sheet)
    if not ids:
        raise InputFileError(path, "<mrr_toolkit> lists no joint module")
    check_module_count(len(ids), len(ids), str(path), "<mrr_toolkit> modules")
    # A rotor is the child of a mimic joint (the body's own structure, whatever the module
    # data says): so an edit of the module data is named by the comparison below, not taken
    # for the rotor's thin-disc inertia.
    rotors = {joint.find("child").get("link") for joint in root.findall("joint")
              if joint.find("mimic") is not None and joint.find("child") is not None}
    body = check_structure(path, root, rotors)
    check_against_body(path, body, ids, sheets)
    check_parses(path, text)
    if block.get("gravity") is not None:
        gravity = check_gravity(path, block.get("gravity"))
    return UrdfRobot(root.get("name", path.stem), text, tuple(ids), tuple(sheets),
                     _tuple(gravity), str(path))
