"""URDF assembly: the dynamics of the composed URDF, checked against independent oracles.

- the paper's planar robot against a closed-form mass matrix derived by hand below;
- the spatial arms against Pinocchio's own RNEA (crba = RNEA columns), against the expanded model
  with the rotors as free joints (M = G^T M_full G), and against the configured rotor geometry;
- the URDF text itself: transmissions, mimic elements, the embedded datasheets, determinism.
"""

from __future__ import annotations

import dataclasses
import json
import math
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from conftest import robot_data, write_yaml

from mrr_toolkit.assemble import build_urdf
from mrr_toolkit.files import write_atomic
from mrr_toolkit.catalog import load_catalog
from mrr_toolkit.config import load_config, parse_config
from mrr_toolkit.resources import robots_dir

pin = pytest.importorskip("pinocchio")

SPATIAL = ("spatial_arm6", "spatial_arm7")


def mass_matrix(model, q) -> np.ndarray:
    """crba with the lower triangle filled from the upper one (crba fills only the upper)."""
    M = pin.crba(model, model.createData(), np.asarray(q, dtype=float)).copy()
    return np.triu(M) + np.triu(M, 1).T


def rnea_mass_matrix(model, q) -> np.ndarray:
    """Column k = rnea(q, 0, e_k) - rnea(q, 0, 0): the mass matrix with no crba involved."""
    data = model.createData()
    zero = np.zeros(model.nv)
    bias = pin.rnea(model, data, q, zero, zero).copy()
    return np.column_stack([pin.rnea(model, data, q, zero, np.eye(model.nv)[k]) - bias
                            for k in range(model.nv)])


def random_configurations(model, n: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    lo = np.maximum(model.lowerPositionLimit, -math.pi)
    hi = np.minimum(model.upperPositionLimit, math.pi)
    return [rng.uniform(lo, hi) for _ in range(n)]


def relative_error(A, B) -> float:
    return float(np.linalg.norm(A - B) / np.linalg.norm(B))


# ------------------------------------------------------------------------ the paper's robot
def planar3_mass_matrix(q, links, rotors) -> np.ndarray:
    """Closed-form mass matrix (3, 3) of a planar 3R arm with rotors, derived by hand.

    Link i: mass m, COM at lc along its x axis, inertia I about the vertical axis through the COM,
    length l (joint i to joint i+1). Absolute link angles th_i = q_1 + ... + q_i, so the COM
    velocities follow from p_c1 = lc1 e(th1), p_c2 = l1 e(th1) + lc2 e(th2),
    p_c3 = l1 e(th1) + l2 e(th2) + lc3 e(th3) with e(th) = (cos th, sin th); link i turns at
    th_i-dot = qd_1 + ... + qd_i. Expanding 1/2 sum m_i |v_ci|^2 + 1/2 I_i th_i-dot^2 and reading
    off the coefficients of qd_j qd_k (c2 = cos q2, c3 = cos q3, c23 = cos(q2 + q3)) gives the
    link part below.

    Rotor i (axial inertia Im, gear g) sits on link i-1, so it turns at
    w_i = qd_1 + ... + qd_{i-1} + g_i qd_i = b_i . qd with b_1 = (g1, 0, 0), b_2 = (1, g2, 0),
    b_3 = (1, 1, g3); its energy 1/2 Im_i (b_i . qd)^2 adds Im_i b_i b_i^T, written out entry by
    entry below.
    """
    (m1, lc1, I1, l1), (m2, lc2, I2, l2), (m3, lc3, I3, _l3) = links
    (Im1, g1), (Im2, g2), (Im3, g3) = rotors
    c2, c3, c23 = math.cos(q[1]), math.cos(q[2]), math.cos(q[1] + q[2])

    L11 = (I1 + I2 + I3 + m1 * lc1**2 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2)
           + m3 * (l1**2 + l2**2 + lc3**2 + 2 * l1 * l2 * c2 + 2 * l1 * lc3 * c23
                   + 2 * l2 * lc3 * c3))
    L12 = (I2 + I3 + m2 * (lc2**2 + l1 * lc2 * c2)
           + m3 * (l2**2 + lc3**2 + l1 * l2 * c2 + l1 * lc3 * c23 + 2 * l2 * lc3 * c3))
    L13 = I3 + m3 * (lc3**2 + l1 * lc3 * c23 + l2 * lc3 * c3)
    L22 = I2 + I3 + m2 * lc2**2 + m3 * (l2**2 + lc3**2 + 2 * l2 * lc3 * c3)
    L23 = I3 + m3 * (lc3**2 + l2 * lc3 * c3)
    L33 = I3 + m3 * lc3**2

    R11 = Im1 * g1**2 + Im2 + Im3
    R12 = Im2 * g2 + Im3
    R13 = Im3 * g3
    R22 = Im2 * g2**2 + Im3
    R23 = Im3 * g3
    R33 = Im3 * g3**2

    return np.array([[L11 + R11, L12 + R12, L13 + R13],
                     [L12 + R12, L22 + R22, L23 + R23],
                     [L13 + R13, L23 + R23, L33 + R33]])


@pytest.fixture(scope="module")
def paper():
    return load_config(robots_dir() / "paper_planar3.yaml")


def paper_parameters(config):
    """(m, lc, I, l) per link and (I_m, gear) per rotor, read from the datasheets; asserts that
    the datasheets fit the planar derivation (vertical axes, COM and flange on the link x axis,
    massless rotors on the joint axes)."""
    links, rotors = [], []
    for m in config.joint_modules:
        d = m.datasheet
        assert m.mount.xyz == (0, 0, 0) and m.mount.rpy == (0, 0, 0)
        assert d.joint.axis == (0, 0, 1)
        assert d.link.com[1:] == (0, 0)
        assert (d.link.ixz, d.link.iyz) == (0, 0)  # no products coupling z with the plane
        assert d.flange.xyz[1:] == (0, 0) and d.flange.rpy == (0, 0, 0)
        assert d.rotor.mass == 0 and d.rotor.axis == (0, 0, 1) and d.rotor.misalignment == 0
        links.append((d.link.mass, d.link.com[0], d.link.izz, d.flange.xyz[0]))
        rotors.append((d.rotor.inertia, d.gear_ratio))
    return links, rotors


def test_paper_table1_motor_side_inertias(paper):
    """Table 1: M_i = I_mi gamma_i = 40, 20, 10 kg m^2."""
    assert [m.datasheet.rotor.inertia * m.datasheet.gear_ratio for m in paper.joint_modules] == \
        pytest.approx([40.0, 20.0, 10.0], rel=1e-12)
    assert [m.datasheet.M for m in paper.joint_modules] == pytest.approx([40.0, 20.0, 10.0])


def test_paper_urdf_mass_matrix_equals_closed_form(cli, tmp_path, paper):
    result = cli(["build"])  # no argument: the built-in paper robot, to stdout
    assert result.code == 0, result.err
    assert result.err == ""
    path = tmp_path / "paper.urdf"
    path.write_text(result.out, encoding="utf-8")
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    assert (model.nq, model.nv) == (3, 3)
    assert [model.names[i] for i in range(1, 4)] == ["j1", "j2", "j3"]

    links, rotors = paper_parameters(paper)
    for q in [np.zeros(3), *random_configurations(model, 20, seed=1)]:
        expected = planar3_mass_matrix(q, links, rotors)
        M = mass_matrix(model, q)
        np.testing.assert_allclose(M, expected, rtol=1e-9, atol=0)


def test_paper_closed_form_is_not_blind_to_the_rotors(paper):
    """Guard on the oracle: without its rotor part the closed form is far from the model."""
    links, rotors = paper_parameters(paper)
    no_rotors = [(0.0, g) for _, g in rotors]
    q = np.array([0.3, -0.7, 1.1])
    full = planar3_mass_matrix(q, links, rotors)
    assert relative_error(planar3_mass_matrix(q, links, no_rotors), full) > 0.5
    # the diagonal is dominated by the reflected inertia I_m gamma^2
    assert np.diag(full) == pytest.approx(
        [I * g**2 for I, g in rotors], rel=0.02)


def test_paper_gear_override_changes_the_model(tmp_path):
    """An override reaches the URDF: gear 50 on j2 gives the closed form with gamma_2 = 50."""
    data = robot_data("paper_planar3")
    data["modules"][2]["overrides"] = {"gear_ratio": 50}
    config = load_config(write_yaml(tmp_path / "geared.yaml", data))
    path = tmp_path / "geared.urdf"
    write_atomic(path, build_urdf(config))
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    links, rotors = paper_parameters(config)
    assert [g for _, g in rotors] == [100, 50, 100]
    q = np.array([0.2, 0.9, -1.4])
    np.testing.assert_allclose(mass_matrix(model, q), planar3_mass_matrix(q, links, rotors),
                               rtol=1e-9, atol=0)


# ------------------------------------------------------------------------- the spatial arms
def world_joint_axis(model, data, joint_id: int) -> np.ndarray:
    """Unit axis (3,) of revolute joint ``joint_id`` in the world frame (its Jacobian column)."""
    J = pin.getJointJacobian(model, data, joint_id, pin.ReferenceFrame.WORLD)
    axis = J[3:, model.joints[joint_id].idx_v]
    return axis / np.linalg.norm(axis)


def angle_deg(a, b) -> float:
    """Angle between two vectors [deg], accurate near 0 (atan2, not acos)."""
    return math.degrees(math.atan2(np.linalg.norm(np.cross(a, b)), float(a @ b)))


def world_rotor_axis(model, data, joint_name: str) -> np.ndarray:
    """Rotor axis (3,) in the world frame: the local z of the rotor link's frame."""
    return data.oMf[model.getFrameId(f"{joint_name}_rotor")].rotation[:, 2].copy()


@pytest.mark.parametrize("name", SPATIAL)
def test_spatial_urdf_passes_check_urdf(built_urdf, name):
    proc = subprocess.run(["check_urdf", str(built_urdf(name))], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Successfully Parsed XML" in proc.stdout


@pytest.mark.parametrize("name, n", [("spatial_arm6", 6), ("spatial_arm7", 7)])
def test_spatial_urdf_loads_in_yourdfpy(built_urdf, name, n):
    yourdfpy = pytest.importorskip("yourdfpy")
    robot = yourdfpy.URDF.load(str(built_urdf(name)))
    names = [f"j{i}" for i in range(1, n + 1)]
    assert list(robot.actuated_joint_names) == names
    for j in names:  # the rotor joints are there, as mimic joints, and not actuated
        rotor = robot.joint_map[f"{j}_rotor_joint"]
        assert rotor.mimic is not None and rotor.mimic.joint == j
    assert robot.num_actuated_joints == n


@pytest.mark.parametrize("name, n", [("spatial_arm6", 6), ("spatial_arm7", 7)])
def test_spatial_crba_equals_rnea_columns_and_is_spd(built_urdf, name, n):
    model = pin.buildModelFromUrdf(str(built_urdf(name)), mimic=True)
    assert (model.nq, model.nv) == (n, n)
    for q in random_configurations(model, 8, seed=2):
        M = mass_matrix(model, q)
        M_rnea = rnea_mass_matrix(model, q)
        assert relative_error(M, M_rnea) < 1e-10
        assert relative_error(M_rnea, M_rnea.T) < 1e-10  # symmetric without being made so
        eig = np.linalg.eigvalsh(M)
        assert eig[0] > 0
        np.linalg.cholesky(M)


@pytest.mark.parametrize("name", SPATIAL)
def test_spatial_reduced_model_equals_expanded_model_through_the_gears(built_urdf, name):
    """M(q) of the mimic model = G^T M_full G, M_full from the URDF with the rotors as free
    joints; G maps the joint velocities to (joint, rotor) velocities: rotor = gear * joint."""
    config = load_config(robots_dir() / f"{name}.yaml")
    path = str(built_urdf(name))
    reduced = pin.buildModelFromUrdf(path, mimic=True)
    full = pin.buildModelFromUrdf(path)
    n = len(config.joint_modules)
    assert full.nv == 2 * n

    G = np.zeros((full.nv, n))
    for k, m in enumerate(config.joint_modules):
        G[full.idx_vs[full.getJointId(m.id)], k] = 1.0
        G[full.idx_vs[full.getJointId(f"{m.id}_rotor_joint")], k] = m.datasheet.gear_ratio
    assert np.count_nonzero(G) == 2 * n  # every joint and every rotor got its column

    for q in random_configurations(reduced, 6, seed=3):
        q_full = np.zeros(full.nq)
        for k, m in enumerate(config.joint_modules):
            value = q[reduced.idx_qs[reduced.getJointId(m.id)]]
            q_full[full.idx_qs[full.getJointId(m.id)]] = value
            q_full[full.idx_qs[full.getJointId(f"{m.id}_rotor_joint")]] = \
                m.datasheet.gear_ratio * value
        M_full = mass_matrix(full, q_full)
        assert relative_error(M_full, rnea_mass_matrix(full, q_full)) < 1e-10
        assert relative_error(mass_matrix(reduced, q), G.T @ M_full @ G) < 1e-10


@pytest.mark.parametrize("name", SPATIAL)
def test_spatial_some_rotor_axis_is_not_parallel_to_a_lower_joint_axis(built_urdf, name):
    model = pin.buildModelFromUrdf(str(built_urdf(name)), mimic=True)
    data = model.createData()
    joints = [model.names[i] for i in range(1, model.nv + 1)]
    for q in random_configurations(model, 3, seed=4):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        cosines = [abs(world_rotor_axis(model, data, ji) @
                       world_joint_axis(model, data, model.getJointId(jj)))
                   for i, ji in enumerate(joints) for jj in joints[:i]]
        assert min(cosines) < 0.5  # some pair is far from parallel


def test_paper_rotor_axes_are_all_parallel_to_the_joint_axes(built_urdf):
    """Negative control for the test above: in the planar robot every axis is vertical."""
    model = pin.buildModelFromUrdf(str(built_urdf("paper_planar3")), mimic=True)
    data = model.createData()
    q = np.array([0.4, -1.0, 2.0])
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for ji in ("j1", "j2", "j3"):
        for jj in ("j1", "j2", "j3"):
            c = world_rotor_axis(model, data, ji) @ world_joint_axis(model, data,
                                                                     model.getJointId(jj))
            assert c == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize("name", SPATIAL)
def test_spatial_j4_rotor_is_misaligned_by_one_degree(built_urdf, name):
    model = pin.buildModelFromUrdf(str(built_urdf(name)), mimic=True)
    data = model.createData()
    for q in random_configurations(model, 3, seed=5):
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        for j in (model.names[i] for i in range(1, model.nv + 1)):
            angle = angle_deg(world_rotor_axis(model, data, j),
                              world_joint_axis(model, data, model.getJointId(j)))
            if j == "j4":
                assert angle == pytest.approx(1.0, abs=1e-9)
            else:
                assert angle == pytest.approx(0.0, abs=1e-9)


# ------------------------------------------------------------------------------- URDF text
@pytest.mark.parametrize("name", ["paper_planar3", *SPATIAL])
def test_transmission_per_joint_and_mimic_per_rotor(built_urdf, name):
    config = load_config(robots_dir() / f"{name}.yaml")
    root = ET.parse(built_urdf(name)).getroot()
    gears = {m.id: m.datasheet.gear_ratio for m in config.joint_modules}

    transmissions = root.findall("transmission")
    assert len(transmissions) == len(gears)
    seen = {}
    for t in transmissions:
        (joint,) = t.findall("joint")
        seen[joint.get("name")] = float(t.find("actuator/mechanicalReduction").text)
    assert seen == gears

    mimics = {}
    for joint in root.findall("joint"):
        mimic = joint.find("mimic")
        if mimic is not None:
            assert joint.get("name") == f"{mimic.get('joint')}_rotor_joint"
            assert joint.get("type") == "revolute"  # continuous joints do not work with mimic
            mimics[mimic.get("joint")] = float(mimic.get("multiplier"))
    assert mimics == gears


def test_embedded_datasheets_round_trip(built_urdf):
    config = load_config(robots_dir() / "spatial_arm6.yaml")
    root = ET.parse(built_urdf("spatial_arm6")).getroot()
    meta = root.find("mrr_toolkit")
    assert meta.get("robot") == "spatial_arm6"
    entries = [json.loads(e.get("data")) for e in meta.findall("module")]
    assert [e["id"] for e in entries] == list(config.joint_names)
    for entry, m in zip(entries, config.joint_modules):
        assert entry["datasheet"] == json.loads(json.dumps(dataclasses.asdict(m.datasheet)))
    j4 = entries[3]["datasheet"]["rotor"]
    assert j4["misalignment"] == pytest.approx(math.radians(1.0))


def test_description_text_is_data_not_xacro(tmp_path):
    """Text with xacro syntax in a datasheet must reach the URDF verbatim."""
    data = robot_data("paper_planar3")
    text = "costs ${price} and $(find nothing) & <more>"
    data["modules"][1]["overrides"] = {"description": text}
    config = parse_config(data, "inline.yaml", load_catalog())
    urdf = build_urdf(config)
    root = ET.fromstring(urdf)
    first = json.loads(root.find("mrr_toolkit/module").get("data"))
    assert first["datasheet"]["description"] == text


def test_same_config_gives_identical_bytes_even_after_another_robot():
    path = robots_dir() / "spatial_arm6.yaml"
    first = build_urdf(load_config(path))
    build_urdf(load_config(robots_dir() / "paper_planar3.yaml"))  # xacro keeps global state
    second = build_urdf(load_config(path))
    assert first == second
    assert "\r" not in first and first.endswith("</robot>\n")


def test_write_atomic_replaces_and_leaves_no_temporary_file(tmp_path):
    target = tmp_path / "robot.urdf"
    target.write_text("old", encoding="utf-8")
    write_atomic(target, "new\n")
    assert target.read_text(encoding="utf-8") == "new\n"
    assert [p.name for p in tmp_path.iterdir()] == ["robot.urdf"]
