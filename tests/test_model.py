"""The robot model: invariants of the dynamics, the sensor torques, the rotor equation (3)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from mrr_toolkit.commands import load_robot
from mrr_toolkit.coupling import coupling_terms
from mrr_toolkit.model import RobotModel


@pytest.fixture(scope="module", params=["paper_planar3", "spatial_arm6"])
def robot(request) -> RobotModel:
    return RobotModel.from_config(load_robot(request.param))


def _random_state(robot, seed):
    rng = np.random.default_rng(seed)
    return (rng.uniform(robot.lower, robot.upper), rng.normal(size=robot.n),
            rng.normal(size=robot.n))


def test_mass_matrix_symmetric_positive_definite_and_equal_to_rnea_columns(robot):
    for seed in range(5):
        q, _, _ = _random_state(robot, seed)
        M = robot.mass_matrix(q)
        zero = np.zeros(robot.n)
        g = pin.rnea(robot.model, robot.data, q, zero, zero).copy()
        columns = np.column_stack([pin.rnea(robot.model, robot.data, q, zero, e) - g
                                   for e in np.eye(robot.n)])
        np.testing.assert_allclose(M, columns, rtol=0, atol=1e-10 * np.abs(M).max())
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M)[0] > 0


def test_joint_side_dynamics_balance_the_motor_torques(robot):
    """M qdd + h = gamma (tau - f) with tau from the rotor equation (3) on the expanded model."""
    for seed in range(5):
        q, qd, qdd = _random_state(robot, seed)
        f = np.random.default_rng(seed + 100).normal(size=robot.n)
        tau = robot.motor_torques(q, qd, qdd, f)
        lhs = robot.mass_matrix(q) @ qdd + robot.bias(q, qd)
        np.testing.assert_allclose(lhs, robot.gear * (tau - f), atol=1e-9 * np.abs(lhs).max())
        np.testing.assert_allclose(robot.forward_dynamics(q, qd, robot.gear * (tau - f)), qdd,
                                   atol=1e-8)


def test_rotor_equation_3_holds_with_the_coupling_terms(robot):
    """Eq. (3), written with z_mi^T z_j and z_mi^T (z_k x z_j) from the kinematic chain, balances
    the motor torques computed by inverse dynamics of the expanded model."""
    for seed in range(5):
        q, qd, qdd = _random_state(robot, seed)
        f = np.random.default_rng(seed).normal(size=robot.n)
        tau = robot.motor_torques(q, qd, qdd, f)
        terms = coupling_terms(robot, q)
        residual = robot.rotor_equation_residual(q, qd, qdd, tau, f, terms.dot_matrix(0),
                                                 terms.triple_tensor(robot.n, 0))
        assert np.abs(residual).max() < 1e-9 * max(1.0, np.abs(tau).max())


def test_sensor_torque_of_the_last_joint_is_the_outermost_body_alone():
    """The last sensor carries only the last link (and what is fixed to it): its torque is the
    axial component of that body's inverse dynamics, from the link's own Newton-Euler equation."""
    robot = RobotModel.from_config(load_robot("paper_planar3"))
    sheet = robot.modules[-1]
    m, l_c, I = sheet.link.mass, sheet.link.com[0], sheet.link.izz
    l1, l2 = robot.modules[0].flange.xyz[0], robot.modules[1].flange.xyz[0]
    q, qd, qdd = _random_state(robot, 3)
    # Planar kinematics of link 3's COM and its angular acceleration, by hand.
    th = np.cumsum(q)
    w = np.cumsum(qd)
    a = np.cumsum(qdd)
    # acceleration of the COM of link 3 (complex notation)
    p = l1 * np.exp(1j * th[0]) + l2 * np.exp(1j * th[1]) + l_c * np.exp(1j * th[2])
    acc = sum(L * (1j * a[k] - w[k] ** 2) * np.exp(1j * th[k])
              for k, L in enumerate((l1, l2, l_c)))
    joint3 = l1 * np.exp(1j * th[0]) + l2 * np.exp(1j * th[1])
    r = p - joint3
    torque = I * a[2] + m * (r.real * acc.imag - r.imag * acc.real)
    assert robot.sensor_torques(q, qd, qdd)[-1] == pytest.approx(torque, rel=1e-10)


def test_passive_robot_conserves_energy():
    """No torque, no friction: kinetic + potential energy stays constant along the motion."""
    robot = RobotModel.from_config(load_robot("spatial_arm6"))
    q = np.array([0.3, -0.5, 0.8, 0.2, -0.4, 0.6])
    qd = np.zeros(robot.n)

    def energy(q, qd):
        qf, _, _ = robot.expand(q, qd, qd)
        potential = pin.computePotentialEnergy(robot.model_full, robot.data_full, qf)
        return 0.5 * qd @ robot.mass_matrix(q) @ qd + potential

    def accel(q, qd):
        return robot.forward_dynamics(q, qd, np.zeros(robot.n))

    E0 = energy(q, qd)
    h = 2e-4
    for _ in range(500):  # RK4, 0.1 s
        k1q, k1v = qd, accel(q, qd)
        k2q, k2v = qd + h / 2 * k1v, accel(q + h / 2 * k1q, qd + h / 2 * k1v)
        k3q, k3v = qd + h / 2 * k2v, accel(q + h / 2 * k2q, qd + h / 2 * k2v)
        k4q, k4v = qd + h * k3v, accel(q + h * k3q, qd + h * k3v)
        q = q + h / 6 * (k1q + 2 * k2q + 2 * k3q + k4q)
        qd = qd + h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    kinetic = 0.5 * qd @ robot.mass_matrix(q) @ qd
    assert kinetic > 0.1  # it did fall
    assert abs(energy(q, qd) - E0) < 1e-6 * kinetic


def test_mdot_minus_2c_is_skew_symmetric():
    robot = RobotModel.from_config(load_robot("spatial_arm6"))
    q, qd, _ = _random_state(robot, 7)
    C = robot.coriolis_matrix(q, qd)
    zero = np.zeros(robot.n)
    gravity = pin.rnea(robot.model, robot.data, q, zero, zero).copy()
    np.testing.assert_allclose(C @ qd + gravity, robot.bias(q, qd), atol=1e-9)
    h = 1e-6
    Mdot = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (2 * h)
    S = Mdot - 2 * C
    np.testing.assert_allclose(S, -S.T, atol=1e-6 * np.abs(Mdot).max())


def test_model_from_urdf_equals_model_from_config(tmp_path):
    from mrr_toolkit.assemble import build_urdf

    config = load_robot("spatial_arm6")
    path = tmp_path / "arm.urdf"
    path.write_text(build_urdf(config), encoding="utf-8")
    a, b = RobotModel.from_config(config), RobotModel.from_urdf(path)
    assert a.joint_names == b.joint_names
    assert a.modules == b.modules
    q, qd, qdd = _random_state(a, 1)
    np.testing.assert_array_equal(a.mass_matrix(q), b.mass_matrix(q))
    np.testing.assert_array_equal(a.sensor_torques(q, qd, qdd), b.sensor_torques(q, qd, qdd))
    np.testing.assert_array_equal(a.model.gravity.linear, b.model.gravity.linear)


def test_pinocchio_coriolis_matrix_on_mimic_models_is_still_inconsistent():
    """Why ``RobotModel.coriolis_matrix`` goes through the expanded model: in Pinocchio 4.1,
    computeCoriolisMatrix on a mimic model gives a C with C qd != h - g. If this starts to fail,
    Pinocchio was fixed and the detour can go."""
    robot = RobotModel.from_config(load_robot("spatial_arm6"))
    q, qd, _ = _random_state(robot, 7)
    C = pin.computeCoriolisMatrix(robot.model, robot.data, q, qd).copy()
    zero = np.zeros(robot.n)
    gravity = pin.rnea(robot.model, robot.data, q, zero, zero).copy()
    assert np.abs(C @ qd + gravity - robot.bias(q, qd)).max() > 1e-6


def test_urdf_carries_the_configuration_gravity(tmp_path):
    from mrr_toolkit.assemble import build_urdf
    from mrr_toolkit.catalog import load_catalog
    from mrr_toolkit.config import parse_config

    from conftest import robot_data

    data = robot_data("spatial_arm6")
    data["gravity"] = [0.0, -9.81, 0.0]  # mounted on a wall
    config = parse_config(data, "wall.yaml", load_catalog())
    path = tmp_path / "wall.urdf"
    path.write_text(build_urdf(config), encoding="utf-8")
    model = RobotModel.from_urdf(path)
    np.testing.assert_array_equal(model.model.gravity.linear, [0.0, -9.81, 0.0])
    q, qd, qdd = _random_state(model, 2)
    np.testing.assert_allclose(model.bias(q, qd), RobotModel.from_config(config).bias(q, qd))
