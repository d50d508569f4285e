"""Assembly without xacro: the direct URDF is the xacro URDF, and gives the identical model."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest

from mrr_toolkit.assemble import build_urdf, build_urdf_direct, robot_model_fast
from mrr_toolkit.catalog import load_catalog
from mrr_toolkit.commands import builtin_robots, load_robot
from mrr_toolkit.config import parse_config
from mrr_toolkit.coupling import chain_constants, coupling_terms
from mrr_toolkit.model import RobotModel

_QUARTER = np.pi / 2


def _random_config(seed: int):
    """A random arm from the catalog: joint sizes, passive links, mountings (quarter turns and
    arbitrary angles), gear and misalignment overrides, with or without a payload and a tool."""
    rng = np.random.default_rng(seed)
    modules: list[dict] = [{"type": "base_standard"}]
    for k in range(int(rng.integers(1, 8))):
        if rng.random() < 0.2:
            modules.append({"type": str(rng.choice(["elbow_90", "link_tube_300"])),
                            "id": f"p{k}"})
        rpy = [float(x) for x in rng.choice([0.0, _QUARTER, -_QUARTER, 0.3], size=3)]
        entry = {"type": str(rng.choice(["act_large", "act_medium", "act_small"])),
                 "id": f"a{k}", "mount": {"xyz": [0.0, 0.0, float(rng.uniform(0, 0.05))],
                                          "rpy": rpy}}
        overrides: dict = {}
        if rng.random() < 0.5:
            overrides["gear_ratio"] = float(rng.choice([50.0, 120.0, 160.0]))
        if rng.random() < 0.3:
            overrides["rotor"] = {"misalignment": float(rng.uniform(0, 0.02)),
                                  "misalignment_axis": [0.0, 1.0, 0.0]}
        if overrides:
            entry["overrides"] = overrides
        modules.append(entry)
    if rng.random() < 0.7:
        modules.append({"type": "gripper", "id": "tool"})
    data = {"name": f"random{seed}", "modules": modules}
    if rng.random() < 0.6:
        data["payload"] = {"mass": float(rng.uniform(0.1, 2.0)), "com": [0.03, 0.0, 0.01],
                           "inertia": {"ixx": 1e-3, "iyy": 2e-3, "izz": 1.5e-3}}
    return parse_config(data, f"random{seed}.yaml", load_catalog())


CONFIGS = [pytest.param(lambda name=name: load_robot(name), id=name) for name in builtin_robots()]
CONFIGS += [pytest.param(lambda seed=seed: _random_config(seed), id=f"random{seed}")
            for seed in range(6)]


def _tree(element):
    return (element.tag, dict(element.attrib), (element.text or "").strip(),
            [_tree(child) for child in element])


@pytest.mark.parametrize("make", CONFIGS)
def test_direct_urdf_is_the_xacro_urdf_element_by_element(make):
    config = make()
    assert _tree(ET.fromstring(build_urdf_direct(config))) == \
        _tree(ET.fromstring(build_urdf(config)))


def _assert_same_model(a: pin.Model, b: pin.Model):
    assert (a.nq, a.nv, a.njoints, a.nframes) == (b.nq, b.nv, b.njoints, b.nframes)
    assert list(a.names) == list(b.names)
    assert [f.name for f in a.frames] == [f.name for f in b.frames]
    assert list(a.parents) == list(b.parents)
    for k in range(a.njoints):
        assert a.joints[k].shortname() == b.joints[k].shortname()
        np.testing.assert_array_equal(a.jointPlacements[k].homogeneous,
                                      b.jointPlacements[k].homogeneous)
        assert a.inertias[k].mass == b.inertias[k].mass
        np.testing.assert_array_equal(a.inertias[k].lever, b.inertias[k].lever)
        np.testing.assert_array_equal(a.inertias[k].inertia, b.inertias[k].inertia)
    for fa, fb in zip(a.frames, b.frames):
        assert (fa.parentJoint, fa.type) == (fb.parentJoint, fb.type)
        np.testing.assert_array_equal(fa.placement.homogeneous, fb.placement.homogeneous)
    for name in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "effortLimit",
                 "damping", "friction"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))
    np.testing.assert_array_equal(a.gravity.linear, b.gravity.linear)


@pytest.mark.parametrize("make", CONFIGS)
def test_fast_model_is_identical_to_the_xacro_model(make):
    config = make()
    slow, fast = RobotModel.from_config(config), robot_model_fast(config)
    assert (fast.name, fast.joint_names, fast.modules) == (slow.name, slow.joint_names,
                                                           slow.modules)
    _assert_same_model(fast.model, slow.model)
    _assert_same_model(fast.model_full, slow.model_full)
    assert fast.index == slow.index
    for name in ("gear", "I_m", "M_i", "lower", "upper"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name))
    rng = np.random.default_rng(7)
    q = rng.uniform(slow.lower, slow.upper, (5, slow.n))
    qd = rng.normal(size=(5, slow.n))
    for k in range(5):
        np.testing.assert_array_equal(fast.mass_matrix(q[k]), slow.mass_matrix(q[k]))
        np.testing.assert_array_equal(fast.bias(q[k], qd[k]), slow.bias(q[k], qd[k]))
        np.testing.assert_array_equal(fast.sensor_torques(q[k], qd[k], qd[k]),
                                      slow.sensor_torques(q[k], qd[k], qd[k]))
    for rotor in ("actual", "nominal"):
        a, b = coupling_terms(fast, q, rotor), coupling_terms(slow, q, rotor)
        np.testing.assert_array_equal(a.dot, b.dot)
        np.testing.assert_array_equal(a.triple, b.triple)
    ca, cb = chain_constants(fast), chain_constants(slow)
    for name in ("R0", "C", "axis", "rotor_actual", "rotor_nominal"):
        np.testing.assert_array_equal(getattr(ca, name), getattr(cb, name))


def test_random_configurations_cover_what_the_assembly_varies():
    """The random arms exercise passive links, payloads, tools, overrides and misalignment
    (a test of the generator, so that the identity above is not checked on one shape only)."""
    configs = [_random_config(seed) for seed in range(6)]
    kinds = {m.type for c in configs for m in c.modules}
    assert {"act_large", "act_medium", "act_small"} <= kinds
    assert kinds & {"elbow_90", "link_tube_300"}
    assert any(c.payload is not None for c in configs)
    assert any(c.payload is None for c in configs)
    assert any(m.datasheet.rotor.misalignment > 0 for c in configs for m in c.joint_modules)
    assert any(m.datasheet.gear_ratio == 50.0 for c in configs for m in c.joint_modules)


def test_the_direct_urdf_carries_the_datasheets(tmp_path):
    """A URDF alone is enough for the bounds: the direct text reads back as the same robot."""
    config = _random_config(3)
    path = tmp_path / "direct.urdf"
    path.write_text(build_urdf_direct(config), encoding="utf-8")
    back, slow = RobotModel.from_urdf(path), RobotModel.from_config(config)
    assert (back.name, back.joint_names, back.modules) == (slow.name, slow.joint_names,
                                                           slow.modules)
    q = np.random.default_rng(2).uniform(slow.lower, slow.upper, slow.n)
    np.testing.assert_array_equal(back.mass_matrix(q), slow.mass_matrix(q))
