"""Bounds, rho values and gains: the paper's numbers, soundness, and the reconfiguration property."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mrr_toolkit.bounds import derive_bounds, sensor_error_bound
from mrr_toolkit.catalog import load_catalog
from mrr_toolkit.commands import load_robot
from mrr_toolkit.config import parse_config
from mrr_toolkit.errors import ConfigError, InfeasibleError
from mrr_toolkit.friction import friction, linearisation_remainder_bound, regressor
from mrr_toolkit.gains import PAPER_GAINS, loop_gain_ceiling
from mrr_toolkit.model import RobotModel

from conftest import robot_data


def _model(data: dict) -> RobotModel:
    return RobotModel.from_config(parse_config(data, "test.yaml", load_catalog()))


@pytest.fixture(scope="module")
def paper_bounds():
    return derive_bounds(RobotModel.from_config(load_robot("paper_planar3")))


def test_paper_robot_inertias_and_friction_rho_come_from_the_datasheet(paper_bounds):
    assert [j.M for j in paper_bounds.joints] == pytest.approx([40.0, 20.0, 10.0])
    # Section 4 varies b by 0.3, f_c by 0.7, f_s by 1 and f_tau by 20 around their means.
    for j in paper_bounds.joints:
        assert j.rho["friction"] == pytest.approx({"b": 0.3, "f_c": 0.7, "f_s": 1.0,
                                                   "f_tau": 20.0})
        assert j.rho["rho_f_datasheet"] == 0.5
        assert j.rho["rho_f"] > 0.5  # the linearisation remainder is added
        assert j.gains == PAPER_GAINS


def test_paper_ultimate_bound_follows_the_lyapunov_inequality(paper_bounds):
    """With an ideal sensor r_bar = sqrt(c / (4 lambda M)) and c = rho_f eps + sum rho_n eps_pn
    (the coupling of a planar robot is exactly compensated: theta_tilde = 0)."""
    for j in paper_bounds.joints:
        c = j.rho["rho_f"] * 0.1 + (0.3 + 0.7 + 1.0 + 20.0) * 0.01
        D = sum(a["rho_D"][0] * 0.01 for a in j.rho["accel"])  # theta_hat = 1: channel 1 acts
        assert j.c == pytest.approx(c + D, rel=1e-12)
        assert j.r_bound == pytest.approx(math.sqrt(j.c / (4 * 100 * j.M)), rel=1e-12)
        assert j.predicted_bound == pytest.approx(j.r_bound / 100)
        assert j.r_bound_paper_S == pytest.approx(math.sqrt(j.c / (2 * 100 * j.M)), rel=1e-12)
    bounds = [j.predicted_bound for j in paper_bounds.joints]
    assert bounds == sorted(bounds)  # the paper's "small increase at the upper joints"


def test_property2_bounds_cover_the_reference(paper_bounds):
    for j in paper_bounds.joints:
        assert j.vel_bound > math.pi / 3
        assert j.accel_bound > (math.pi / 3) ** 2


def test_linearisation_remainder_bound_is_sound_and_not_loose():
    spec = load_catalog().datasheet("paper_joint_1").friction
    bound = linearisation_remainder_bound(spec)
    rng = np.random.default_rng(0)
    nominal = spec.nominal
    worst = 0.0
    for _ in range(2000):
        F = [rng.uniform(lo, hi) for lo, hi in zip(spec.low.as_array(), spec.high.as_array())]
        v = rng.uniform(-0.5, 0.5, 200)
        exact = friction(v, *F)
        linear = friction(v, *nominal.as_array()) + regressor(v, nominal) @ (
            np.array(F) - nominal.as_array())
        worst = max(worst, float(np.abs(exact - linear).max()))
    assert worst <= bound
    assert bound < 1.2 * worst + 1e-3


def test_sensor_error_enters_the_bound():
    data = robot_data("paper_planar3")
    data["modules"][3]["overrides"] = {"sensor": {"nonlinearity": 0.05}}
    model = _model(data)
    b = derive_bounds(model)
    ideal = derive_bounds(_model(robot_data("paper_planar3")))
    assert b.joints[2].rho["sensor"] == pytest.approx(0.05 * 200 / 100)
    assert b.joints[2].predicted_bound > ideal.joints[2].predicted_bound
    assert b.joints[1].as_dict() == ideal.joints[1].as_dict()
    spec = model.modules[2].sensor
    assert sensor_error_bound(spec) == pytest.approx(10.0)


@pytest.mark.parametrize("robot", ["paper_planar3", "spatial_arm6"])
@pytest.mark.parametrize("target", [2e-3, 1e-3])
def test_auto_gains_meet_the_target_under_the_ceiling(robot, target):
    model = RobotModel.from_config(load_robot(robot))
    b = derive_bounds(model, preset="auto", target_error=target, rate=1000.0)
    for j in b.joints:
        assert j.predicted_bound <= target * (1 + 1e-9)
        assert j.loop_gain <= loop_gain_ceiling(1000.0) + 1e-9
        assert j.gains.lam <= 100.0 + 1e-9
        assert j.gains.preset == "auto"


def test_auto_gains_tighter_target_needs_more_gain():
    model = RobotModel.from_config(load_robot("paper_planar3"))
    loose = derive_bounds(model, preset="auto", target_error=1e-3)
    tight = derive_bounds(model, preset="auto", target_error=1e-4)
    for a, b in zip(loose.joints, tight.joints):
        assert b.loop_gain > a.loop_gain


def test_unreachable_target_names_the_joint_and_term():
    model = RobotModel.from_config(load_robot("spatial_arm6"))
    with pytest.raises(InfeasibleError) as info:
        derive_bounds(model, preset="auto", target_error=1e-6)
    assert info.value.joint == "j1" and info.value.term
    # The message says what is reachable, and that value is.
    quoted = float(str(info.value).split("reaches at 1000 Hz is ")[1].split(" rad")[0])
    assert quoted > 1e-6
    assert info.value.smallest == quoted  # the same number, for programs
    import pickle

    assert pickle.loads(pickle.dumps(info.value)).smallest == quoted
    try:  # j1 reaches it (a joint above may need more: it says so in its turn)
        derive_bounds(model, preset="auto", target_error=quoted)
    except InfeasibleError as exc:
        assert exc.joint != "j1"
    with pytest.raises(InfeasibleError):  # a slow controller cannot reach what a fast one can
        derive_bounds(model, preset="auto", target_error=3e-4, rate=20.0)


@pytest.mark.parametrize("rate", [0.0, -5.0, float("nan")])
def test_bad_rate_is_refused(rate):
    model = RobotModel.from_config(load_robot("paper_planar3"))
    with pytest.raises(ConfigError):
        derive_bounds(model, rate=rate)


# ----------------------------------------------------------------------- reconfiguration
def _compare_below(a, b, upto: int):
    for ja, jb in zip(a.joints[:upto], b.joints[:upto]):
        assert ja.as_dict() == jb.as_dict(), ja.name


@pytest.mark.parametrize("preset,target", [("paper", None), ("auto", 1e-3)])
def test_adding_a_module_on_top_changes_nothing_below(preset, target):
    data = robot_data("paper_planar3")
    bigger = robot_data("paper_planar3")
    bigger["modules"].append({"type": "paper_joint_3", "id": "j4"})
    a = derive_bounds(_model(data), preset=preset, target_error=target)
    b = derive_bounds(_model(bigger), preset=preset, target_error=target)
    assert len(b.joints) == 4
    _compare_below(a, b, 3)


@pytest.mark.parametrize("preset,target", [("paper", None), ("auto", 1e-3)])
def test_spatial_arm7_leaves_the_first_five_modules_of_spatial_arm6_alone(preset, target):
    a = derive_bounds(RobotModel.from_config(load_robot("spatial_arm6")), preset=preset,
                      target_error=target)
    b = derive_bounds(RobotModel.from_config(load_robot("spatial_arm7")), preset=preset,
                      target_error=target)
    _compare_below(a, b, 5)
    assert a.joints[5].as_dict() != b.joints[5].as_dict()  # j6 was remounted


@pytest.mark.parametrize("k", [2, 4])
def test_changing_a_mounting_changes_nothing_below_it(k):
    data = robot_data("spatial_arm6")
    changed = robot_data("spatial_arm6")
    changed["modules"][k]["mount"] = {"xyz": [0.0, 0.0, 0.02], "rpy": [0.4, -0.3, 0.2]}
    a = derive_bounds(_model(data), preset="auto", target_error=1e-3)
    b = derive_bounds(_model(changed), preset="auto", target_error=1e-3)
    below = k - 1  # modules[k] is joint k (modules[0] is the base): joints 1..k-1 are below it
    _compare_below(a, b, below)
    assert any(ja.as_dict() != jb.as_dict() for ja, jb in zip(a.joints[below:], b.joints[below:]))


def test_sensor_load_is_what_a_module_on_top_changes_below():
    """The bounds below do not move when a module is added, but the sensors below carry it: the
    paper robot's j1 sensor (200 N m) is within range with three modules and not with four."""
    from mrr_toolkit.sensor_load import reference_sensor_load
    from mrr_toolkit.trajectory import CosineReference

    three = _model(robot_data("paper_planar3"))
    data = robot_data("paper_planar3")
    data["modules"].append({"type": "paper_joint_3", "id": "j4"})
    four = _model(data)
    a = reference_sensor_load(three, [CosineReference()] * 3, 18.0)
    b = reference_sensor_load(four, [CosineReference()] * 4, 18.0)
    assert all(s.within_range for s in a)
    assert not b[0].within_range and b[0].max_torque > 200.0
    assert all(x.max_torque < y.max_torque for x, y in zip(a, b))
    # Oracle: at rest (t = 0) only the reference acceleration acts; the peak is no smaller.
    q = np.zeros(3)
    start = three.sensor_torques(q, q, np.full(3, (math.pi / 3) ** 2))
    assert np.all([s.max_torque >= abs(v) - 1e-9 for s, v in zip(a, start)])


def test_the_smallest_certified_target_quoted_is_one_the_design_meets():
    """The envelope design refuses a target below the robot's reach and quotes the reach; that
    quoted target is then designed and certified (the design's 10 % margin is allowed for)."""
    model = RobotModel.from_config(load_robot("paper_planar3"))
    with pytest.raises(InfeasibleError) as info:
        derive_bounds(model, preset="auto", target_error=1e-5, duration=3.0)
    reach = info.value.smallest
    assert reach is not None and reach > 1e-5 and f"{reach:.2g}" in str(info.value)
    b = derive_bounds(model, preset="auto", target_error=reach, duration=3.0)
    assert b.certified and max(j.predicted_bound for j in b.joints) <= reach
