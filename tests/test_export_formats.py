"""Exports: MJCF (exact and lumped armature) against Pinocchio's dynamics, ros2_control against
`bounds --json`, urdf-armature, SRDF, and the export command's files."""

from __future__ import annotations

import argparse
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
import yaml

from mrr_toolkit.bounds_command import bounds_command
from mrr_toolkit.config import load_config
from mrr_toolkit.errors import ConfigError
from mrr_toolkit.export.mjcf import mjcf_text
from mrr_toolkit.export.ros2_control import controllers_yaml, ros_parameters, \
    urdf_with_ros2_control
from mrr_toolkit.export.urdf_armature import urdf_armature_text
from mrr_toolkit.export_command import add_export_arguments, controllers_path_for, export_command
from mrr_toolkit.model import RobotModel
from mrr_toolkit.resources import builtin_robots, robots_dir

pin = pytest.importorskip("pinocchio")
ROBOTS = builtin_robots()


def _config(name):
    return load_config(robots_dir() / f"{name}.yaml")


def _reduced(mujoco, m, d, robot, q, qd, exact):
    """M (n, n) and h (n,) of a MuJoCo model reduced to the joints through the gears."""
    G = np.zeros((m.nv, robot.n))
    d.qpos[:], d.qvel[:] = 0.0, 0.0
    for i, name in enumerate(robot.joint_names):
        j = m.joint(name)
        G[j.dofadr[0], i] = 1.0
        d.qpos[j.qposadr[0]], d.qvel[j.dofadr[0]] = q[i], qd[i]
        if exact:
            r = m.joint(f"{name}_rotor")
            G[r.dofadr[0], i] = robot.gear[i]
            d.qpos[r.qposadr[0]], d.qvel[r.dofadr[0]] = robot.gear[i] * q[i], robot.gear[i] * qd[i]
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return G.T @ M @ G, G.T @ d.qfrc_bias


@pytest.mark.parametrize("name", ROBOTS)
def test_mjcf_exact_has_pinocchios_dynamics_and_moves(name):
    mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the optional extra [mujoco]")
    config = _config(name)
    robot = RobotModel.from_config(config)
    m = mujoco.MjModel.from_xml_string(mjcf_text(config, "exact"))
    d = mujoco.MjData(m)
    assert (m.nv, m.neq, m.nu) == (2 * robot.n, robot.n, robot.n)
    mujoco.mj_forward(m, d)
    assert d.ncon == 0
    rng = np.random.default_rng(11)
    for _ in range(4):
        q, qd = rng.uniform(-1.5, 1.5, robot.n), rng.uniform(-1, 1, robot.n)
        M, h = _reduced(mujoco, m, d, robot, q, qd, exact=True)
        Mp = robot.mass_matrix(q)
        assert np.abs(M - Mp).max() < 1e-10 * np.abs(Mp).max()
        assert np.abs(h - robot.bias(q, qd)).max() < 1e-9 * max(1.0, np.abs(h).max())
    mujoco.mj_resetData(m, d)
    d.ctrl[:] = m.actuator_ctrlrange[:, 1]  # full motor torque
    for _ in range(400):
        mujoco.mj_step(m, d)
    moved = [abs(d.qpos[m.joint(j).qposadr[0]]) for j in robot.joint_names]
    assert min(moved) > 1e-4


@pytest.mark.parametrize("name", ROBOTS)
def test_mjcf_armature_loses_only_the_rotor_cross_terms(name):
    """Lumped variant: M differs from the exact one by gamma_i I_mi z_mi^T z_j off the diagonal
    (and their velocity terms); measured max |dM| / max |M| per robot below 1 %."""
    mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the optional extra [mujoco]")
    config = _config(name)
    robot = RobotModel.from_config(config)
    m = mujoco.MjModel.from_xml_string(mjcf_text(config, "armature"))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert (m.nv, m.neq, d.ncon) == (robot.n, 0, 0)
    q = np.random.default_rng(2).uniform(-1.5, 1.5, robot.n)
    M, _ = _reduced(mujoco, m, d, robot, q, np.zeros(robot.n), exact=False)
    Mp = robot.mass_matrix(q)
    np.testing.assert_allclose(np.diag(M), np.diag(Mp), rtol=1e-9)
    error = np.abs(M - Mp).max() / np.abs(Mp).max()
    assert 1e-6 < error < 1e-2
    if name == "paper_planar3":  # all axes parallel: the lost term is exactly M_i
        np.testing.assert_allclose(Mp[1, 0] - M[1, 0], robot.M_i[1], rtol=1e-9)
        np.testing.assert_allclose(Mp[2, 0] - M[2, 0], robot.M_i[2], rtol=1e-9)


def test_ros2_control_block_and_yaml_match_bounds_json():
    config = _config("spatial_arm6")
    root = ET.fromstring(urdf_with_ros2_control(config))
    (block,) = root.findall("ros2_control")
    assert block.get("type") == "system" and block.find("hardware/plugin").text
    joints = block.findall("joint")
    assert [j.get("name") for j in joints] == list(config.joint_names)
    for j in joints:
        assert [c.get("name") for c in j.findall("command_interface")] == ["effort"]
        assert [s.get("name") for s in j.findall("state_interface")] == \
            ["position", "velocity", "effort"]
    sensors = block.findall("sensor")
    assert [s.find("state_interface").get("name") for s in sensors] == ["torque.z"] * 6
    gears = [float(t.find("joint/mechanical_reduction").text)
             for t in block.findall("transmission")]
    assert gears == [m.datasheet.gear_ratio for m in config.joint_modules]

    bounds = json.loads(json.dumps(
        bounds_command("spatial_arm6", None, None, None, None, None, duration=1.0).as_dict()))
    doc = yaml.safe_load(controllers_yaml(config, bounds))
    manager = doc["controller_manager"]["ros__parameters"]
    assert manager["update_rate"] == round(bounds["control_rate"])
    for j in bounds["joints"]:
        section = doc[f"{j['name']}_controller"]["ros__parameters"]
        assert manager[f"{j['name']}_controller"]["type"]
        assert section["joint"] == j["name"]
        assert section["bounds"] == ros_parameters(j)
        for key in ("M", "predicted_bound", "vel_bound", "accel_bound"):
            assert section["bounds"][key] == j[key]
        assert section["bounds"]["gains"]["lambda"] == j["gains"]["lambda"]
    assert len([k for k in doc if k.endswith("_controller")]) == 6


def test_urdf_armature_has_no_mimic_and_drakes_rotor_tags(tmp_path):
    config = _config("spatial_arm6")
    text = urdf_armature_text(config)
    root = ET.fromstring(text)
    assert all(j.find("mimic") is None for j in root.findall("joint"))
    ns = "{http://drake.mit.edu}"
    inertias = [float(a.find(f"{ns}rotor_inertia").get("value"))
                for a in root.findall("transmission/actuator")]
    assert inertias == [m.datasheet.rotor.inertia for m in config.joint_modules]
    model = pin.buildModelFromXML(text)
    assert model.nv == 6  # rotors merged: one coordinate per joint, no mimic needed
    assert not [link for link in root.findall("link") if link.get("name").endswith("_rotor")]


@pytest.mark.parametrize("name", ["paper_planar3", "spatial_arm6"])
def test_urdf_armature_with_drakes_armature_is_the_exact_model_less_its_cross_terms(name):
    """Rotors merged into their housings plus armature I_m gamma^2 (what Drake builds from the
    tags) reproduce the exact mass matrix's diagonal and total mass; only the rotor cross terms
    gamma_i I_mi z_mi^T z_j differ (the coupling terms, computed independently)."""
    from mrr_toolkit.coupling import chain_constants, coupling_terms, pair_indices
    from mrr_toolkit.model import RobotModel

    config = _config(name)
    exact = RobotModel.from_config(config)
    model = pin.buildModelFromXML(urdf_armature_text(config))
    model.armature = exact.I_m * exact.gear ** 2
    data = model.createData()
    assert sum(i.mass for i in model.inertias) == pytest.approx(
        sum(i.mass for i in exact.model.inertias), rel=1e-12)
    chain = chain_constants(exact)
    for q in np.random.default_rng(3).uniform(exact.lower, exact.upper, (5, exact.n)):
        M = pin.crba(model, data, q)
        M = np.triu(M) + np.triu(M, 1).T
        cross = np.zeros((exact.n, exact.n))
        dot = coupling_terms(chain, q[None]).dot[0]
        for c, (i, j) in enumerate(pair_indices(exact.n)):
            cross[i, j] = cross[j, i] = exact.gear[i] * exact.I_m[i] * dot[c]
        np.testing.assert_allclose(M + cross, exact.mass_matrix(q), rtol=0, atol=1e-9)


def _args(*argv):
    parser = argparse.ArgumentParser()
    add_export_arguments(parser)
    return parser.parse_args(list(argv))


def test_export_command_writes_every_format(tmp_path, capsys):
    for fmt in ("mjcf", "mjcf-armature", "urdf-armature", "srdf"):
        out = tmp_path / f"robot.{fmt}"
        assert export_command(_args("paper_planar3", "--format", fmt, "-o", str(out))) == 0
        ET.parse(out)
    out = tmp_path / "robot.urdf"
    assert export_command(_args("--format", "ros2_control", "-o", str(out))) == 0
    assert yaml.safe_load(controllers_path_for(out).read_text())["j3_controller"]
    assert export_command(_args("--format", "srdf", "-o", "-")) == 0
    assert "disable_collisions" in capsys.readouterr().out
    with pytest.raises(ConfigError, match="two files"):
        export_command(_args("--format", "ros2_control", "-o", "-"))


def test_the_lumped_export_states_the_mass_error_it_makes():
    """The armature model loses gamma_i I_mi z_mi^T z_j: on the planar paper robot every
    z_mi^T z_j is 1, so the largest lost term is gamma_2 I_m2 = M_2 = 20 kg m^2 at any q."""
    from mrr_toolkit.commands import load_robot
    from mrr_toolkit.export.mjcf import lumped_mass_error, mjcf_text

    config = load_robot("paper_planar3")
    err = lumped_mass_error(config, samples=20)
    assert err.largest == pytest.approx(20.0, rel=1e-9)
    assert 0.0 < err.relative < 0.01
    header = mjcf_text(config, "armature").splitlines()[1]
    stated = lumped_mass_error(config)  # what the export computes: 200 configurations and 0
    assert f"= {100 * stated.relative:.3g} % over {stated.samples} configurations" in header
