"""The sensor interconnection's gain: its sensitivities against Pinocchio's inverse dynamics,
the spectral radius against the bounds every nonnegative matrix obeys, and the gain against
the fixed point it explains (an arm whose links outweigh its rotors, and the same arm with
heavier rotors)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import mrr_toolkit as mrr
from mrr_toolkit.sensor_load import SENSITIVITY_MARGIN

from conftest import robot_data, write_yaml


def _problem_and_loops(scenario):
    """The envelope problem and loops of a scenario's bounds (captured from the certificate)."""
    from mrr_toolkit import envelope

    seen = {}
    certify = envelope.EnvelopeProblem.certify

    def spy(self, loops, start=None):
        seen["problem"], seen["loops"] = self, loops
        return certify(self, loops) if start is None else certify(self, loops, start=start)

    envelope.EnvelopeProblem.certify = spy
    try:
        report = mrr.bounds_for(scenario)
    finally:
        envelope.EnvelopeProblem.certify = certify
    return report, seen["problem"], seen["loops"]


@pytest.fixture(scope="module")
def arm6():
    """spatial_arm6's 1 s scenario, its bounds and the last certificate's problem and loops."""
    scenario = mrr.scenario_for("spatial_arm6", duration=1.0)
    return (scenario, *_problem_and_loops(scenario))


def _heavier_rotors(tmp_path, factor):
    """spatial_arm6 with every actuator's rotor ``factor`` times heavier (both inertias)."""
    from mrr_toolkit.catalog import load_catalog

    catalog = load_catalog().modules
    data = robot_data("spatial_arm6")
    for m in data["modules"]:
        if m["type"].startswith("act_"):
            rotor = m.setdefault("overrides", {}).setdefault("rotor", {})
            for key in ("inertia", "inertia_transverse"):
                rotor[key] = catalog[m["type"]]["rotor"][key] * factor
    data["name"] = f"spatial_arm6_rotors_x{factor:g}"
    return write_yaml(tmp_path / "heavy.yaml", data)


def test_the_load_ratios_are_the_arms_inverse_dynamics(arm6):
    """load_ratio_ij gamma_i (M_i + mu0_i) is the sensor's sensitivity to joint j's
    acceleration: recomputed here from differences of Pinocchio's RNEA (linear in the
    accelerations, rotors turning gamma_j times as fast), at the samples the profile uses, with
    its margin; mu0_i lies between the least and largest own load along the run."""
    import pinocchio as pin

    scenario, report, problem, loops = arm6
    net = report.certificate.interconnection
    robot = problem.robot
    n = robot.n
    model = robot.model_full
    data = model.createData()
    t = np.arange(problem.K + 1) / problem.rate
    states = [r.evaluate(t) for r in scenario.trajectories]
    q, qd, qdd = (np.column_stack([s[k] for s in states]) for k in range(3))
    lv = robot._link_v
    sens = np.zeros((n, n))
    own = np.zeros((t.size, n))
    for k in range(t.size):
        qf, vf, af = robot.expand(q[k], qd[k], qdd[k])
        base = pin.rnea(model, data, qf, vf, af)[lv].copy()
        for j in range(n):
            bumped = qdd[k].copy()
            bumped[j] += 1.0
            _, _, af_j = robot.expand(q[k], qd[k], bumped)
            d = pin.rnea(model, data, qf, vf, af_j)[lv] - base
            own[k, j] = d[j]
            if k % 20 == 0 or k == t.size - 1:
                sens[:, j] = np.maximum(sens[:, j], np.abs(d))
    sens *= SENSITIVITY_MARGIN
    for i, loop in enumerate(loops):
        lo = loop.gamma * loop.M + own[:-1, i].min()
        hi = loop.gamma * loop.M + own[:-1, i].max()
        for j in range(n):
            if j == i:
                assert net.load_ratio[i, j] == 0.0
                continue
            assert sens[i, j] / hi * (1 - 1e-9) <= net.load_ratio[i, j] \
                <= sens[i, j] / lo * (1 + 1e-9), (i, j)
    # and the largest ratio is the one the refusal names: a wrist sensor carrying a shoulder
    assert net.load_ratio.max() > 1.0


def test_the_gain_is_the_spectral_radius_of_a_nonnegative_matrix(arm6):
    """Perron-Frobenius: for a nonnegative matrix the spectral radius lies between the least
    and the largest row sum, and is at least sqrt(G_ij G_ji) for every pair (a 2-cycle)."""
    report = arm6[1]
    net = report.certificate.interconnection
    G = net.matrix
    assert np.all(G >= 0) and np.all(np.diag(G) == 0)
    rows = G.sum(axis=1)
    assert rows.min() * (1 - 1e-9) <= net.gain <= rows.max() * (1 + 1e-9)
    assert net.gain >= np.sqrt(G * G.T).max() * (1 - 1e-9)
    # a power iteration from a positive vector converges to the same radius
    x = np.ones(len(G))
    for _ in range(500):
        x = G @ x
        x /= np.linalg.norm(x)
    assert np.linalg.norm(G @ x) == pytest.approx(net.gain, rel=1e-6)


def test_the_gain_explains_which_arms_the_per_joint_argument_can_certify(arm6, tmp_path):
    """spatial_arm6's links outweigh its rotors: the gain is above 1, there is no certificate,
    and the refusal says so with the gain and the ratio that makes it. The same arm with 16
    times heavier rotors has a gain below 1 and is certified for its 1 mrad target; the
    paper's robot, whose rotors dominate, has a gain of a few percent."""
    light = arm6[1]
    net = light.certificate.interconnection
    assert not light.certified and net.gain > 2.0
    reason = light.certificate.reasons[0]
    assert f"amplifies those loads {net.gain:.2g} times per pass" in reason, reason
    assert "the links outweigh the rotors" in reason and "I_m gamma^2" in reason
    assert set(net.joints) >= {"j3", "j4", "j5"}

    heavy = mrr.bounds_for(mrr.scenario_for(str(_heavier_rotors(tmp_path, 16.0)),
                                            duration=1.0))
    assert heavy.certified and heavy.certificate.interconnection.gain < 0.5
    assert max(j.predicted_bound for j in heavy.joints) <= 1e-3
    # the ratios scale as 1 / (I_m gamma^2 + S_ii): 16 times the rotor, less than 16 times lower
    ratio = light.certificate.interconnection.load_ratio.max() / \
        heavy.certificate.interconnection.load_ratio.max()
    assert 1.0 < ratio < 16.0

    paper = mrr.bounds_for(mrr.scenario_for("paper_planar3", duration=1.0))
    assert paper.certified and paper.certificate.interconnection.gain < 0.1


def test_bounds_json_and_table_carry_the_gain(tmp_path, cli):
    """``bounds --json``: certificate.interconnection holds the gain and its joints; the
    table prints it."""
    out = tmp_path / "b.json"
    run = cli(["bounds", "paper_planar3", "--duration", "1", "--json", str(out)])
    assert run.code == 0
    net = json.loads(out.read_text())["certificate"]["interconnection"]
    assert set(net) == {"gain", "joints"}
    assert 0.0 < net["gain"] < 0.1 and set(net["joints"]) <= {"j1", "j2", "j3"}
    # and the table says it under the certificate
    assert f"the sensor interconnection's gain is {net['gain']:.3g}" in run.out


def test_a_loop_that_does_not_decay_has_no_gain(tmp_path):
    """The paper's gains (lambda = 100 1/s) at 300 Hz on rotors 1/30 as heavy: the joints' own
    sampled loops do not decay, so their kernels measure that, not the arm. The gain is NaN
    (null in the JSON) and the refusal does not blame the links."""
    data = robot_data("paper_planar3")
    for k, m in enumerate(data["modules"][1:]):
        m["overrides"] = {"rotor": {"inertia": 0.012 / 2 ** k,
                                    "inertia_transverse": 0.0072 / 2 ** k},
                          "motor": {"torque_limit": 1e5}, "sensor": {"full_scale": 1e5}}
    data["scenario"] = {"duration": 1.0, "rate": 300.0, "gains": {"preset": "paper"}}
    report = mrr.bounds_for(mrr.scenario_for(str(write_yaml(tmp_path / "slow.yaml", data))))
    net = report.certificate.interconnection
    assert not report.certified
    assert np.isnan(net.gain) and not net.limits and net.as_dict() == {"gain": None,
                                                                         "joints": []}
    reason = report.certificate.reasons[0]
    assert "outweigh" not in reason and "does not decay at this rate" in reason, reason
    assert net.growing and set(net.growing) <= {"j1", "j2", "j3"}


def test_verify_json_carries_the_gain(tmp_path, cli):
    """``verify --json``: the certificate's interconnection, as in ``bounds --json``."""
    out = tmp_path / "v.json"
    assert cli(["verify", "paper_planar3", "--duration", "1", "--json", str(out)]).code == 0
    net = json.loads(out.read_text())["interconnection"]
    assert set(net) == {"gain", "joints"} and 0.0 < net["gain"] < 0.1
