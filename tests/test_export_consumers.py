"""The built URDF in every consumer: Pinocchio (with and without mimic), yourdfpy, check_urdf,
MuJoCo; its collision geometry (no contact at q = 0, none across a joint at any angle); the rotor
mass floor's effect on the dynamics; why the rotor joints stay revolute."""

from __future__ import annotations

import re
import subprocess
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from mrr_toolkit.assemble import ROTOR_MASS_FLOOR, build_urdf
from mrr_toolkit.config import load_config
from mrr_toolkit.export.srdf import adjacent_pairs, srdf_text
from mrr_toolkit.resources import builtin_robots, robots_dir

pin = pytest.importorskip("pinocchio")

ROBOTS = builtin_robots()


@pytest.fixture(scope="module")
def urdfs(tmp_path_factory):
    out = {}
    folder = tmp_path_factory.mktemp("urdf")
    for name in ROBOTS:
        config = load_config(robots_dir() / f"{name}.yaml")
        path = folder / f"{name}.urdf"
        path.write_text(build_urdf(config), encoding="utf-8")
        (folder / f"{name}.srdf").write_text(srdf_text(config), encoding="utf-8")
        out[name] = (config, path)
    return out


def test_builtin_robots_include_one_with_seven_modules():
    counts = [len(load_config(robots_dir() / f"{n}.yaml").joint_modules) for n in ROBOTS]
    assert max(counts) >= 7


@pytest.mark.parametrize("name", ROBOTS)
def test_root_is_world_without_inertia(urdfs, name):
    root = ET.parse(urdfs[name][1]).getroot()
    children = {j.find("child").get("link") for j in root.findall("joint")}
    roots = [link for link in root.findall("link") if link.get("name") not in children]
    assert [r.get("name") for r in roots] == ["world"]
    assert roots[0].find("inertial") is None


@pytest.mark.parametrize("name", ROBOTS)
def test_pinocchio_loads_with_and_without_mimic(urdfs, name):
    config, path = urdfs[name]
    n = len(config.joint_modules)
    reduced = pin.buildModelFromUrdf(str(path), mimic=True)
    full = pin.buildModelFromUrdf(str(path))
    assert (reduced.nv, full.nv) == (n, 2 * n)
    gears = [m.datasheet.gear_ratio for m in config.joint_modules]
    damping = [m.datasheet.gear_ratio * m.datasheet.friction.nominal.b
               for m in config.joint_modules]
    np.testing.assert_allclose(reduced.damping, damping, rtol=1e-12)
    assert min(gears) >= 1


@pytest.mark.parametrize("name", ROBOTS)
def test_check_urdf_and_yourdfpy(urdfs, name):
    yourdfpy = pytest.importorskip("yourdfpy")
    config, path = urdfs[name]
    proc = subprocess.run(["check_urdf", str(path)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "root Link: world" in proc.stdout
    robot = yourdfpy.URDF.load(str(path))
    assert list(robot.actuated_joint_names) == list(config.joint_names)


@pytest.mark.parametrize("name", ROBOTS)
def test_mujoco_loads_the_urdf_without_contacts_and_moves(urdfs, name):
    mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the optional extra [mujoco]")
    config, path = urdfs[name]
    m = mujoco.MjModel.from_xml_path(str(path))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    assert d.ncon == 0
    assert m.neq == len(config.joint_modules)  # the mimic elements became gear equalities
    j1 = m.joint(config.joint_names[0])
    d.qfrc_applied[j1.dofadr[0]] = 2.0 * m.dof_frictionloss[j1.dofadr[0]] + 5.0
    for _ in range(200):
        mujoco.mj_step(m, d)
    assert abs(d.qpos[j1.qposadr[0]]) > 1e-4


def _geometry(path):
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    geom = pin.buildGeomFromUrdf(model, str(path), pin.GeometryType.COLLISION)
    geom.addAllCollisionPairs()
    return model, geom


def _colliding(model, geom, q) -> set:
    data, gdata = model.createData(), geom.createData()
    pin.computeCollisions(model, data, geom, gdata, q, False)
    return {frozenset((geom.geometryObjects[p.first].name.rsplit("_", 1)[0],
                       geom.geometryObjects[p.second].name.rsplit("_", 1)[0]))
            for k, p in enumerate(geom.collisionPairs) if gdata.collisionResults[k].isCollision()}


@pytest.mark.parametrize("name", ROBOTS)
def test_no_pair_collides_at_zero(urdfs, name):
    config, path = urdfs[name]
    model, geom = _geometry(path)
    assert len(geom.collisionPairs) >= len(config.joint_modules)
    assert _colliding(model, geom, np.zeros(model.nq)) == set()


@pytest.mark.parametrize("name", ROBOTS)
def test_adjacent_pairs_never_collide(urdfs, name):
    """A plane normal to each joint axis separates the two bodies it joins, at every angle."""
    config, path = urdfs[name]
    model, geom = _geometry(path)
    adjacent = {frozenset(p) for p in adjacent_pairs(config)}
    rng = np.random.default_rng(7)
    lo = np.maximum(model.lowerPositionLimit, -np.pi)
    hi = np.minimum(model.upperPositionLimit, np.pi)
    seen_any = False
    for _ in range(60):
        hits = _colliding(model, geom, rng.uniform(lo, hi))
        assert not (hits & adjacent), hits & adjacent
        seen_any |= bool(hits)
    if name == "spatial_arm6":
        assert seen_any  # the check can see collisions: non-adjacent links do meet


@pytest.mark.parametrize("name", ROBOTS)
def test_srdf_disables_exactly_the_adjacent_pairs(urdfs, name):
    config, path = urdfs[name]
    model, geom = _geometry(path)
    before = len(geom.collisionPairs)
    srdf = path.with_suffix(".srdf")
    pin.removeCollisionPairs(model, geom, str(srdf))
    links = {link.get("name") for link in ET.parse(path).getroot().findall("link")}
    pairs = ET.parse(srdf).getroot().findall("disable_collisions")
    assert pairs and all(p.get("link1") in links and p.get("link2") in links for p in pairs)
    assert 0 < len(geom.collisionPairs) < before or len(config.joint_modules) <= 3


def test_rotor_mass_floor_does_not_change_the_dynamics(urdfs):
    """The paper's massless rotors get 1e-12 kg: M and h move by < 1e-12 relative."""
    _, path = urdfs["paper_planar3"]
    text = path.read_text(encoding="utf-8")
    floored = f'<mass value="{ROTOR_MASS_FLOOR!r}"/>'
    assert text.count(floored) == 3
    exact = pin.buildModelFromXML(text.replace(floored, '<mass value="0"/>'), mimic=True)
    model = pin.buildModelFromXML(text, mimic=True)
    rng = np.random.default_rng(3)
    for _ in range(10):
        q, v = rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3)
        M = pin.crba(model, model.createData(), q)
        M0 = pin.crba(exact, exact.createData(), q)
        assert np.abs(M - M0).max() <= 1e-12 * np.abs(M0).max()
        h = pin.nonLinearEffects(model, model.createData(), q, v)
        h0 = pin.nonLinearEffects(exact, exact.createData(), q, v)
        assert np.abs(h - h0).max() <= 1e-12 * max(1.0, np.abs(h0).max())


def test_continuous_rotor_joints_do_not_work_with_mimic(urdfs):
    """Why the rotor joints are revolute: Pinocchio 4 refuses a continuous mimic joint."""
    _, path = urdfs["paper_planar3"]
    text = re.sub(r'(<joint name="j\d_rotor_joint" type=)"revolute"', r'\1"continuous"',
                  path.read_text(encoding="utf-8"))
    assert text.count('type="continuous"') == 3
    with pytest.raises(ValueError, match="different sizes"):
        pin.buildModelFromXML(text, mimic=True)
