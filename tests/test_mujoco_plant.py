"""verify's second engine: the same module controllers on the exported MJCF in MuJoCo.

Tolerance: on the paper robot (6 s of section 4, through the reversal at t = 3 s) each joint's
max|e| on MuJoCo lies within a factor 2 of the Pinocchio plant's (measured +84 %, +30 %, +8 % at
2 plant steps per sample; +21 %, -0.2 %, -7 % at 8). The peak error sits at the reversal, where
the Pinocchio plant sticks exactly and MuJoCo's dry friction is a soft constraint (time constant
2 steps) that lets the joint creep; the gap shrinks with the step. Both stay far below the
predicted bound."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason="MuJoCo is the optional extra [mujoco]")

from mrr_toolkit.mujoco_plant import MujocoPlant, mjcf_for, run_setup_mujoco  # noqa: E402
from mrr_toolkit.scenario import load_scenario  # noqa: E402
from mrr_toolkit.verify import prepare  # noqa: E402


@pytest.fixture(scope="module")
def paper_runs():
    setup = prepare(load_scenario(None, {"duration": 6.0}))
    return setup, setup.run(), run_setup_mujoco(setup)


def test_paper_max_error_agrees_with_the_pinocchio_plant(paper_runs):
    setup, pin_run, mj_run = paper_runs
    assert pin_run.diverged is None and mj_run.diverged is None
    e_pin = np.abs(pin_run.e).max(axis=0)
    e_mj = np.abs(mj_run.e).max(axis=0)
    ratio = e_mj / e_pin
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio
    bound = np.array([j.predicted_bound for j in setup.bounds.joints])
    assert np.all(e_mj < bound)


def test_paper_sensor_torques_agree_between_reversals(paper_runs):
    _, pin_run, mj_run = paper_runs
    window = (pin_run.t > 0.5) & (pin_run.t < 2.5)
    diff = np.abs(pin_run.tau_s[window] - mj_run.tau_s[window]).max(axis=0)
    scale = np.abs(pin_run.tau_s[window]).max(axis=0)
    assert np.all(diff < 0.02 * scale), diff / scale


def test_torque_sensor_is_the_axial_torque_of_the_expanded_model():
    setup = prepare(load_scenario("spatial_arm6", {"duration": 0.1}))
    robot = setup.robot
    plant = MujocoPlant(robot, mjcf_for(robot, 5e-4, setup.scenario.config), 5e-4)
    rng = np.random.default_rng(1)
    q, qd = rng.uniform(-1, 1, robot.n), rng.uniform(-1, 1, robot.n)
    plant.set_state(q, qd)
    plant.data.ctrl[plant.act] = rng.uniform(-0.2, 0.2, robot.n)
    tau_s = plant.sensor_torques()
    expected = robot.sensor_torques(q, qd, plant.data.qacc[plant.v_adr])
    np.testing.assert_allclose(tau_s, expected, rtol=1e-4, atol=1e-4)


def test_spatial_arm_tracks_on_mujoco():
    """Without contacts (as the Pinocchio plant): the first second agrees within 50 %."""
    setup = prepare(load_scenario("spatial_arm6", {"duration": 1.0}))
    pin_run, mj_run = setup.run(), run_setup_mujoco(setup)
    ratio = np.abs(mj_run.e).max(axis=0) / np.abs(pin_run.e).max(axis=0)
    assert np.all((ratio > 0.5) & (ratio < 1.5)), ratio


def test_a_mujoco_run_is_a_cross_check_never_called_verified():
    """The certificate is derived for the toolkit's plant: on MuJoCo the verdict is at best
    not-certified, and the run is held against the envelope at its control samples (the paper
    robot's MuJoCo run creeps at j1's reversal near 2.8 s, past the envelope there)."""
    from mrr_toolkit.verify import verify

    short, _, _ = verify(load_scenario(None, {"duration": 1.0}), plant="mujoco")
    assert short.status == "not-certified"
    assert "cross-check" in short.reasons[0]
    assert all(0 < j.envelope_use <= 1 for j in short.joints)
    longer, _, _ = verify(load_scenario(None, {"duration": 3.0}), plant="mujoco")
    assert longer.status == "fail"
    assert any("leaves its certified envelope" in r for r in longer.reasons)
