"""The plant, the sensor model and the closed loop: oracles, convergence, trends."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from mrr_toolkit.catalog import SensorSpec, load_catalog
from mrr_toolkit.config import parse_config
from mrr_toolkit.plant import TrueFriction, X_QD, X_Q, X_STUCK, X_TAU, new_state, plant_step
from mrr_toolkit.scenario import load_scenario, parse_scenario
from mrr_toolkit.sensors import SensorModel, measure, nonlinearity, pack_sensors
from mrr_toolkit.verify import prepare

from conftest import robot_data


def _coulomb(f_c: float, f_s: float = 0.0, b: float = 0.0) -> np.ndarray:
    f = TrueFriction((b, f_c, f_s, 100.0), (0.0,) * 4, (0.0,) * 4, (0.0,) * 4, 0.0, 0.0, 0.0)
    return f.row()[None, :]


def _one_joint(qd0: float, tau: float, fr, gear=10.0, M=2.0, steps=1000, dt=1e-3):
    X = new_state(np.array([0.0]), np.array([qd0]), np.array([gear]))
    X[X_TAU, 0] = tau
    L = np.zeros((1, 1))
    trace = []
    for _ in range(steps):
        plant_step(np.array([[M]]), np.zeros(1), X, fr, dt, L)
        trace.append((X[X_Q, 0], X[X_QD, 0], X[X_STUCK, 0]))
    return np.array(trace)


def test_a_joint_at_rest_stays_stuck_within_static_friction():
    trace = _one_joint(0.0, 0.99 * 1.5, _coulomb(1.0, 0.5))
    assert np.all(trace[:, 0] == 0.0) and np.all(trace[:, 1] == 0.0) and np.all(trace[:, 2] == 1)


def test_it_breaks_away_above_static_friction_then_feels_coulomb_friction():
    gear, M, tau = 10.0, 2.0, 1.6
    trace = _one_joint(0.0, tau, _coulomb(1.0, 0.5), gear, M, steps=100)
    assert trace[-1, 1] > 0 and trace[-1, 2] == 0
    # Beyond the Stribeck hump (f_tau = 100: gone by 0.3 rad/s) the acceleration is
    # gamma (tau - f_c) / M.
    late = _one_joint(1.0, tau, _coulomb(1.0, 0.5), gear, M, steps=10)
    assert (late[-1, 1] - late[-2, 1]) / 1e-3 == pytest.approx(gear * (tau - 1.0) / M, rel=1e-9)


def test_a_sliding_joint_stops_exactly_where_coulomb_friction_stops_it():
    """qd0 = 1, no torque, Coulomb friction only: it decelerates at a = gamma f_c / M and stops
    at qd0^2 / (2 a), at rest for good (no chatter through zero)."""
    gear, M, f_c, qd0 = 10.0, 2.0, 0.4, 1.0
    trace = _one_joint(qd0, 0.0, _coulomb(f_c), gear, M, steps=1000)
    a = gear * f_c / M
    assert trace[-1, 0] == pytest.approx(qd0 ** 2 / (2 * a), rel=1e-12)
    assert trace[-1, 1] == 0.0 and trace[-1, 2] == 1.0
    stop = int(np.argmax(trace[:, 1] == 0.0))
    assert stop == math.ceil(qd0 / a / 1e-3) - 1  # the reversal is inside that step
    assert np.all(trace[stop:, 1] == 0.0)


def test_sensor_nonlinearity_has_its_datasheet_maximum_at_one_over_root_three():
    fs, nl = 200.0, 0.05
    x = np.linspace(-1, 1, 200001)
    dev = nonlinearity(x * fs, fs, nl)
    assert np.abs(dev).max() == pytest.approx(nl * fs, rel=1e-8)
    assert abs(x[np.argmax(dev)]) == pytest.approx(1 / math.sqrt(3), abs=1e-4)
    assert nonlinearity(np.array([0.0, fs, -fs]), fs, nl) == pytest.approx([0, 0, 0])


def test_sensor_model_ripple_quantisation_saturation():
    spec = SensorSpec(full_scale=100.0, noise=0.0, ripple=0.1, nonlinearity=0.0, delay=0.0,
                      resolution=0.5)
    out = np.zeros(3)
    tau = np.array([50.0, -20.0, 150.0])
    reading = pack_sensors([SensorModel(spec)] * 3)
    measure(tau, 0.0, np.full(3, math.pi / 2), reading, np.zeros(3), out)
    # ripple of the reading at phase pi/2: +10 %; quantised to 0.5; the last one saturates.
    assert out.tolist() == [55.0, -18.0, 100.0]
    full = pack_sensors([SensorModel(spec, ripple_mode="full_scale")] * 3)
    measure(tau, 0.0, np.full(3, math.pi / 2), full, np.zeros(3), out)
    assert out.tolist() == [60.0, -10.0, 100.0]


@pytest.fixture(scope="module")
def paper_setup():
    return prepare(load_scenario("paper_planar3", {"duration": 6.0}))


def _e(setup, sensors=None, seed=0):
    if sensors is not None:
        setup = dataclasses.replace(setup, sensors=tuple(sensors))
    return setup.run(seed=seed).e


def test_delay_reads_the_true_torque_late(paper_setup):
    delayed = dataclasses.replace(paper_setup, sensors=tuple(
        SensorModel(dataclasses.replace(s.spec, delay=0.005)) for s in paper_setup.sensors))
    run = delayed.run()
    np.testing.assert_allclose(run.tau_s_meas[5:], run.tau_s[:-5], rtol=0, atol=1e-12)


def test_paper_robot_errors_are_converged_in_the_plant_step():
    """Halving the plant step (2 -> 4 steps per control sample) moves max|e| by < 1 %."""
    a = prepare(load_scenario("paper_planar3", {"substeps": 2})).run()
    b = prepare(load_scenario("paper_planar3", {"substeps": 4})).run()
    ea, eb = np.abs(a.e).max(axis=0), np.abs(b.e).max(axis=0)
    assert np.all(np.abs(ea - eb) / eb < 0.01), (ea, eb)


def _sensor_induced(setup, **spec_changes):
    ideal = _e(setup)
    sensors = [SensorModel(dataclasses.replace(s.spec, **spec_changes)) for s in setup.sensors]
    return np.abs(_e(setup, sensors) - ideal).max(axis=0)


@pytest.mark.parametrize("field,values", [("ripple", (0.02, 0.05, 0.1)),
                                          ("nonlinearity", (0.02, 0.05, 0.1)),
                                          ("delay", (0.001, 0.002, 0.005))])
def test_sensor_induced_error_grows_with_the_imperfection(paper_setup, field, values):
    induced = [_sensor_induced(paper_setup, **{field: v}) for v in values]
    for joint in range(3):
        series = [x[joint] for x in induced]
        assert series == sorted(series) and series[0] > 0, (field, joint, series)


def test_sensor_induced_error_shrinks_with_gear_ratio():
    induced = []
    for gear in (50.0, 100.0, 200.0):
        data = robot_data("paper_planar3")
        for k in (1, 2, 3):
            data["modules"][k]["overrides"] = {"gear_ratio": gear}
        config = parse_config(data, "gear.yaml", load_catalog())
        setup = prepare(parse_scenario(config, {"duration": 6.0}))
        induced.append(_sensor_induced(setup, nonlinearity=0.05))
    for joint in range(3):
        series = [x[joint] for x in induced]
        assert series == sorted(series, reverse=True), (joint, series)


def test_a_too_slow_controller_diverges_and_says_when_and_where():
    """The paper's lambda = 100 1/s sampled at 10 Hz: the loop is unstable."""
    setup = prepare(load_scenario("paper_planar3", {"rate": 10.0, "duration": 5.0}))
    run = setup.run()
    assert run.diverged is not None
    t, joint, why = run.diverged
    assert 0 < t < 5.0 and joint in ("j1", "j2", "j3") and "|e| >" in why
    assert len(run.t) < 5.0 * 10


def test_a_payload_change_mid_run_is_felt_only_through_the_sensors():
    """With torque sensing, a 5 kg payload added at t = 3 s leaves every joint within its bound."""
    base = prepare(load_scenario("paper_planar3", {"duration": 6.0})).run()
    heavy = prepare(load_scenario("paper_planar3", {
        "duration": 6.0, "payload_change": {"time": 3.0, "mass": 5.0, "com": [0.5, 0, 0]}}))
    run = heavy.run()
    assert not np.allclose(run.tau_s[-1], base.tau_s[-1])
    for i, jb in enumerate(heavy.bounds.joints):
        assert np.abs(run.e[:, i]).max() <= jb.predicted_bound


def test_a_payload_change_between_samples_acts_from_the_next_sample_as_certified():
    """The plant adds the payload at the first control sample at or after its time, the sample
    from which the certificate's sensor profile carries it (not the nearest one)."""
    def run_at(time):
        s = load_scenario("paper_planar3", {"duration": 0.6, "payload_change": {
            "time": time, "mass": 5.0, "com": [0.5, 0, 0]}})
        setup = prepare(s)
        return setup.run().tau_s, setup.bounds.certificate.joints[0].e_plant

    just_after, env_a = run_at(0.5021)   # nearest sample 502, next 503
    late, env_b = run_at(0.5029)         # nearest and next 503
    on_time, _ = run_at(0.502)
    assert np.array_equal(just_after, late) and np.array_equal(env_a, env_b)
    assert not np.array_equal(just_after, on_time)
