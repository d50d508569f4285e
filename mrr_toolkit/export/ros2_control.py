"""ros2_control export: the ``<ros2_control>`` block and the module controllers' parameters.

The block (inserted into the URDF, so one file serves robot_state_publisher and the controller
manager) declares per joint an ``effort`` command interface (link side, +- the joint's effort
limit [N m]) and ``position``/``velocity``/``effort`` state interfaces; per torque sensor a
``<sensor>`` with a ``torque.z`` state interface (the interface name the force-torque
broadcaster reads) and its full scale; per joint module a ROS 2 ``<transmission>``
(``SimpleTransmission``, ``mechanical_reduction`` = the gear ratio). The hardware plugin is
``mock_components/GenericSystem`` (replace it by the robot's driver, or
``gz_ros2_control/GazeboSimSystem`` in Gazebo).

The YAML has the ``controller_manager`` section (update rate = the control rate, a joint state
broadcaster and one controller per module) and one section per module carrying what that
module's controller needs: its gains, bounds, rho values and coupling ranges exactly as
``mrr-config bounds --json`` gives them (``BoundsReport.as_dict()``; lists of records become
maps keyed by position, since ROS 2 parameters hold no lists of maps; ``null`` and empty lists
become absent, as ROS 2 cannot type them),
its friction nominal, gear ratio and torque limit. No ROS 2 controller of that type ships with
mrr-toolkit: the section is the parameter set a ``mrr_toolkit/ModuleController`` plugin reads.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET

import yaml

from ..assemble import build_urdf
from ..config import RobotConfig

CONTROLLER_TYPE = "mrr_toolkit/ModuleController"
HARDWARE_PLUGIN = "mock_components/GenericSystem"


def _param(parent, name: str, value) -> None:
    ET.SubElement(parent, "param", name=name).text = str(value)


def ros2_control_block(config: RobotConfig) -> ET.Element:
    """The ``<ros2_control>`` element of ``config``."""
    block = ET.Element("ros2_control", name=config.name, type="system")
    hw = ET.SubElement(block, "hardware")
    ET.SubElement(hw, "plugin").text = HARDWARE_PLUGIN
    for m in config.joint_modules:
        d = m.datasheet
        joint = ET.SubElement(block, "joint", name=m.id)
        cmd = ET.SubElement(joint, "command_interface", name="effort")
        _param(cmd, "min", repr(-float(d.joint.effort)))
        _param(cmd, "max", repr(float(d.joint.effort)))
        for state in ("position", "velocity", "effort"):
            s = ET.SubElement(joint, "state_interface", name=state)
            if state == "position":
                _param(s, "initial_value", "0.0")
    for m in config.joint_modules:
        s = ET.SubElement(block, "sensor", name=f"{m.id}_torque_sensor")
        ET.SubElement(s, "state_interface", name="torque.z")
        _param(s, "frame_id", f"{m.id}_link")
        _param(s, "full_scale", repr(float(m.datasheet.sensor.full_scale)))
    for m in config.joint_modules:
        t = ET.SubElement(block, "transmission", name=f"{m.id}_transmission")
        ET.SubElement(t, "plugin").text = "transmission_interface/SimpleTransmission"
        ET.SubElement(t, "actuator", name=f"{m.id}_motor", role="actuator1")
        j = ET.SubElement(t, "joint", name=m.id, role="joint1")
        ET.SubElement(j, "mechanical_reduction").text = repr(float(m.datasheet.gear_ratio))
        ET.SubElement(j, "offset").text = "0.0"
    return block


def urdf_with_ros2_control(config: RobotConfig) -> str:
    """The URDF of ``config`` with its ``<ros2_control>`` block."""
    root = ET.fromstring(build_urdf(config))
    root.append(ros2_control_block(config))
    ET.indent(root, space="  ")
    return ('<?xml version="1.0"?>\n'
            f"<!-- {config.name}: URDF with its ros2_control block, exported by mrr-toolkit. -->\n"
            + ET.tostring(root, encoding="unicode") + "\n")


def ros_parameters(value):
    """A JSON value as ROS 2 parameters: lists of maps become maps keyed by position, ``None``
    and empty lists are dropped, everything else is kept."""
    if isinstance(value, dict):
        out = {str(k): ros_parameters(v) for k, v in value.items()}
        return {k: v for k, v in out.items() if v is not None}
    if isinstance(value, (list, tuple)):
        if not value:
            return None  # ROS 2 cannot type an empty array
        if any(isinstance(v, (dict, list, tuple)) for v in value):
            return {str(i): ros_parameters(v) for i, v in enumerate(value)}
        return [v for v in value]
    return value


def controllers_yaml(config: RobotConfig, bounds: dict) -> str:
    """The controller-manager YAML: ``bounds`` is ``BoundsReport.as_dict()`` of ``config``."""
    rate = bounds.get("control_rate", 1000.0)
    manager = {"update_rate": int(round(rate)),
               "joint_state_broadcaster": {"type": "joint_state_broadcaster/JointStateBroadcaster"}}
    doc = {"controller_manager": {"ros__parameters": manager}}
    joints = {j["name"]: j for j in bounds["joints"]}
    for m in config.joint_modules:
        d = m.datasheet
        name = f"{m.id}_controller"
        manager[name] = {"type": CONTROLLER_TYPE}
        nom = d.friction.nominal
        params = {"joint": m.id, "sensor": f"{m.id}_torque_sensor",
                  "control_rate": rate, "preset": bounds.get("preset"),
                  "gear_ratio": d.gear_ratio, "rotor_inertia": d.rotor.inertia,
                  "motor_torque_limit": d.motor_torque_limit,
                  "friction_nominal": {"b": nom.b, "f_c": nom.f_c, "f_s": nom.f_s,
                                       "f_tau": nom.f_tau},
                  "bounds": joints[m.id]}
        doc[name] = {"ros__parameters": ros_parameters(params)}
    head = (f"# {config.name}: ros2_control controller manager and one section per module\n"
            "# controller; gains and bounds as `mrr-config bounds --json` gives them.\n")
    return head + yaml.safe_dump(doc, sort_keys=False, default_flow_style=False)
