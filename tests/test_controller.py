"""The module controllers: what each one sees, and that the compiled batch equals the modules."""

from __future__ import annotations

import inspect

import numpy as np
import pytest

from mrr_toolkit.bounds import derive_bounds
from mrr_toolkit.commands import load_robot
from mrr_toolkit.controller import (F_LOWER, F_UPPER, F_WIDTH, DistributedController,
                                    ModuleController, controller_step, module_params)
from mrr_toolkit.model import RobotModel


@pytest.fixture(scope="module")
def arm():
    robot = RobotModel.from_config(load_robot("spatial_arm6"))
    return robot, derive_bounds(robot, preset="auto", target_error=1e-3)


@pytest.fixture(scope="module")
def paper():
    robot = RobotModel.from_config(load_robot("paper_planar3"))
    return robot, derive_bounds(robot)


def test_a_module_controller_is_given_only_its_own_joint():
    params = list(inspect.signature(ModuleController.step).parameters)
    assert params == ["self", "q_i", "qd_i", "tau_s_i", "q_d", "qd_d", "qdd_d", "dt"]
    assert set(vars(DistributedController([]))) == {"modules"}  # no shared state


def test_distributed_step_hands_each_module_its_own_measurement(arm):
    robot, bounds = arm
    seen = {}

    class Spy(ModuleController):
        def step(self, *args):
            seen[self.name] = args
            return super().step(*args)

    ctrl = DistributedController([Spy(module_params(s, jb), s.motor_torque_limit)
                                  for s, jb in zip(robot.modules, bounds.joints)])
    meas = [(0.1 * i, 0.01 * i, 0.5 * i) for i in range(robot.n)]
    refs = [(0.2 * i, 0.0, 0.0) for i in range(robot.n)]
    ctrl.step(meas, refs, 1e-3)
    for i, name in enumerate(robot.joint_names):
        assert seen[name] == (*meas[i], *refs[i], 1e-3)


def test_another_modules_state_does_not_change_a_modules_torque(arm):
    robot, bounds = arm
    rng = np.random.default_rng(0)
    meas = [tuple(rng.normal(size=3) * [1e-4, 1e-3, 0.01]) for _ in range(robot.n)]
    refs = [(0.0, 0.0, 0.0)] * robot.n
    a = DistributedController.design(robot.modules, bounds).step(meas, refs, 1e-3)
    for k in range(robot.n):
        changed = list(meas)
        changed[k] = (meas[k][0] + 2e-4, meas[k][1] - 1e-3, meas[k][2] + 0.05)
        b = DistributedController.design(robot.modules, bounds).step(changed, refs, 1e-3)
        others = [i for i in range(robot.n) if i != k]
        np.testing.assert_array_equal(a[others], b[others])
        assert a[k] != b[k]


def test_compiled_batch_equals_the_module_controllers_over_many_samples(arm):
    robot, bounds = arm
    ctrl = DistributedController.design(robot.modules, bounds)
    P, C, state = ctrl.packed()
    rng = np.random.default_rng(1)
    out = np.zeros(robot.n)
    for _ in range(200):
        q, qd, ts = rng.normal(size=(3, robot.n)) * [[0.01], [0.05], [1.0]]
        ref = rng.normal(size=(3, robot.n)) * 0.01
        expected = ctrl.step(list(zip(q, qd, ts)), list(zip(*ref)), 1e-3)
        controller_step(P, C, state, q, qd, ts, ref[0], ref[1], ref[2], 1e-3, out)
        np.testing.assert_allclose(out, expected, rtol=1e-13, atol=1e-15)


def test_at_rest_on_the_reference_the_paper_law_passes_the_sensor_torque(paper):
    """e = 0, qd = 0, qdd_d = 0: every compensator is zero and eq. (7) gives tau = tau_s / gamma."""
    robot, bounds = paper
    for sheet, jb in zip(robot.modules, bounds.joints):
        m = ModuleController(module_params(sheet, jb), sheet.motor_torque_limit)
        assert m.step(0.3, 0.0, 42.0, 0.3, 0.0, 0.0, 1e-3) == pytest.approx(42.0 / 100.0)
        pd = ModuleController(module_params(sheet, jb, "pd"), sheet.motor_torque_limit)
        assert pd.step(0.3, 0.0, 42.0, 0.3, 0.0, 0.0, 1e-3) == 0.0  # no sensor feedback


def test_pd_variant_is_the_computed_torque_law(paper):
    robot, bounds = paper
    sheet, jb = robot.modules[0], bounds.joints[0]
    pd = ModuleController(module_params(sheet, jb, "pd"), 1e9)
    lam, M = 100.0, 40.0
    e, ed, qdd_d, qd = 1e-3, -2e-3, 0.5, 0.8
    n = sheet.friction.nominal
    fhat = n.b * qd + (n.f_c + n.f_s * np.exp(-n.f_tau * qd ** 2))
    expected = M * (qdd_d - 2 * lam * ed - lam ** 2 * e) + fhat
    assert pd.step(0.1 + e, qd, 7.0, 0.1, qd - ed, qdd_d, 1e-3) == pytest.approx(expected)


def test_robust_term_saturates_and_adaptation_is_projected(paper):
    robot, bounds = paper
    sheet, jb = robot.modules[0], bounds.joints[0]
    nominal = ModuleController(module_params(sheet, jb, "pd"), 1e9)
    full = ModuleController(module_params(sheet, jb), 1e9)
    # A large constant error at qd = 0: Y = [0, 0, 0, 0], so only u_u acts: -rho_f sign(r).
    a = full.step(0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-3)
    b = nominal.step(0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-3)
    assert a - b == pytest.approx(-jb.rho["rho_f"])
    # Moving with a steady error: the integrals grow, but stay within their projection box,
    # [hat F - high, hat F - low]: the completed model stays in the datasheet box.
    for _ in range(200000):
        full.step(0.5, 1.0, 0.0, 0.0, 1.0, 0.0, 1e-3)
    box = module_params(sheet, jb).friction.reshape(4, F_WIDTH)
    lower, upper = box[:, F_LOWER], box[:, F_UPPER]
    fr = sheet.friction
    assert np.allclose(lower, fr.nominal.as_array() - fr.high.as_array())
    assert np.allclose(upper, fr.nominal.as_array() - fr.low.as_array())
    estimate = full._state[:4] * jb.gains.k
    assert np.all(estimate >= lower - 1e-12) and np.all(estimate <= upper + 1e-12)
    # e > 0 at qd > 0: r > 0 drives k int(Y r) up, to the box's upper ends: hat b - low b = 0
    # (the paper's hat b sits at the low end) and hat f_c - low f_c = 0.2 N m, not +-1.2.
    assert estimate[0] == pytest.approx(upper[0], abs=1e-12)
    assert upper[1] == pytest.approx(0.2) and estimate[1] == pytest.approx(upper[1])
