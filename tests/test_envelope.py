"""The certified envelope: its kernels against closed forms, its friction bounds against brute
force, and the envelope against closed-loop runs it must contain."""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

from mrr_toolkit.catalog import FrictionParams, FrictionSpec
from mrr_toolkit.friction import window_bounds
from mrr_toolkit.loop_kernels import respond, segment_kernels, truncate, worst_pulses

from conftest import robot_data, run_script, write_yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))


# ----------------------------------------------------------------------------------- kernels
@pytest.mark.parametrize("lam", [20.0, 100.0])
def test_kernels_of_a_fast_sampled_loop_have_the_continuous_gains(lam):
    """For lambda T -> 0 the loop is e'' = -2 lambda e' - lambda^2 e + w: its impulse responses
    are non-negative, so their l1 norms are the DC gains, 1 / lambda^2 for e and 1 / lambda for
    r = e' + lambda e (r' = -lambda r + w)."""
    T, S = 1e-4, 2
    K = int(12 / (lam * T))
    dist, _, _ = segment_kernels(lam, 1.0, 0.0, S, 0, 0.0, K, T, with_init=False)
    e_sum = dist[0][0][0].sum() + dist[0][0][1]
    r_sum = dist[3][0].sum() + dist[3][1]
    assert e_sum == pytest.approx(1 / lam ** 2, rel=2e-3)
    assert r_sum == pytest.approx(1 / lam, rel=2e-3)


@pytest.mark.parametrize("kappa", [5.0, 40.0])
def test_the_robust_terms_boundary_layer_is_part_of_the_loop(kappa):
    """With u_u = -kappa r in the loop, e'' = -(2 lambda + kappa) e' - lambda (lambda + kappa) e
    + w has poles -lambda and -(lambda + kappa) and non-negative impulse responses: the l1
    norms are the DC gains 1 / (lambda (lambda + kappa)) for e and 1 / (lambda + kappa) for r."""
    lam, T, S = 50.0, 1e-4, 2
    K = int(12 / (lam * T))
    dist, _, _ = segment_kernels(lam, 1.0, 0.0, S, 0, 0.0, K, T, with_init=False, kappa=kappa)
    assert dist[0][0][0].sum() + dist[0][0][1] == pytest.approx(1 / (lam * (lam + kappa)),
                                                                rel=3e-3)
    assert dist[3][0].sum() + dist[3][1] == pytest.approx(1 / (lam + kappa), rel=3e-3)


def test_the_response_integrates_a_held_acceleration_exactly():
    """Zero gains: a unit acceleration in substep 0 of sample 0 moves e by h^2/2 then h per
    step, exactly (the plant's constant-acceleration step)."""
    T, S, L = 1e-3, 4, 3
    out = [np.empty((L, S)), np.empty((L, S + 1)), np.empty((L, S)), np.empty(L),
           np.empty((L, S))]
    respond(0.0, 1.0, 0.0, S, 0, 0.0, L, T, 0.0, 0.0, np.zeros(2), 0, *out)
    h = T / S
    expected = [0.5 * h * h + m * h * h for m in range(L * S)]
    np.testing.assert_allclose(out[0].ravel(), expected, rtol=1e-12)
    assert out[1][0, 1] == pytest.approx(h) and out[1][-1, -1] == pytest.approx(h)


@pytest.mark.parametrize("n_p,min_lag,chunk", [(1, 0, 2 ** 22), (2, 0, 2 ** 22), (3, 1, 2 ** 22),
                                               (2, 1, 25)])
def test_worst_placement_of_pulses_is_the_brute_force_maximum(n_p, min_lag, chunk, monkeypatch):
    """At every output sample, the bound on n_p pulses placed anywhere in the window equals the
    largest response over every choice of n_p window samples (the kernel is non-negative),
    whether the values are formed at once or a few rows at a time."""
    import itertools

    import mrr_toolkit.loop_kernels as loop_kernels

    monkeypatch.setattr(loop_kernels, "PULSE_CHUNK", chunk)
    rng = np.random.default_rng(3)
    Lw, H, C, span = 6, 9, 2, 20
    P = rng.uniform(0.2, 2.0, Lw)
    heads = rng.uniform(0.0, 1.0, (H, C))
    tails = rng.uniform(0.0, 0.05, C)
    got = worst_pulses(P, heads, tails, n_p, span, min_lag=min_lag)

    def G(lag):
        return heads[lag] if lag < H else tails

    for t in range(span):
        best = np.zeros(C)
        for js in itertools.combinations(range(Lw), n_p):
            y = sum((P[j] * G(t - j) if t - j >= min_lag else np.zeros(C)) for j in js)
            best = np.maximum(best, y)
        if t >= H + Lw:  # far out the bound may exceed the truth: every lag in the tail
            assert np.all(got[t] >= best - 1e-12)
        else:
            np.testing.assert_allclose(got[t], best, rtol=1e-12, atol=1e-15)


def test_worst_pulses_cut_far_kernel_lags_only_upwards():
    """A decaying kernel is cut where what follows is at most PULSE_TAIL of it, each dropped
    lag bounded by that remainder: the bound never falls below the brute-force maximum, and
    exceeds it by no more than that share."""
    import itertools

    from mrr_toolkit.loop_kernels import PULSE_TAIL

    rng = np.random.default_rng(5)
    Lw, H, C, span, n_p = 5, 400, 2, 460, 2
    P = rng.uniform(0.2, 2.0, Lw)
    heads = np.exp(-np.arange(H)[:, None] / np.array([[6.0, 15.0]]))
    tails = np.zeros(C)
    got = worst_pulses(P, heads, tails, n_p, span, min_lag=1)
    for t in range(span):
        best = np.zeros(C)
        for js in itertools.combinations(range(Lw), n_p):
            y = sum((P[j] * heads[t - j] if 1 <= t - j < H else np.zeros(C)) for j in js)
            best = np.maximum(best, y)
        assert np.all(got[t] >= best * (1 - 1e-12))
        assert np.all(got[t] <= best + n_p * P.max() * PULSE_TAIL * heads.sum(axis=0) + 1e-15)


@pytest.mark.parametrize("decay, n_p", [(0.02, 3), (0.05, 1), (0.005, 6)])
def test_far_rows_of_the_worst_pulses_are_chained_upwards_and_nearly_exact(decay, n_p,
                                                                          monkeypatch):
    """Far from the window a row is bounded from the one before by the kernel's decay (not
    selected anew): never below the exact selection at any row, whatever the pulses; within
    1 % of it wherever the response is above 1e-3 of its peak for pulses of nearly one size
    (as a window's are); and exactly the selection for a geometric kernel."""
    from mrr_toolkit import loop_kernels

    rng = np.random.default_rng(17)
    Lw, H, C = 12, 3000, 2
    lag = np.arange(H)[:, None]
    rates = np.array([[decay, 2.5 * decay]])
    # a sampled loop's |impulse response|: a zero crossing, a peak, then a slow decay
    loop = np.abs((1.0 - 3.0 * rates * lag) * np.exp(-rates * lag))
    geometric = np.exp(-rates * lag)
    assert np.all(loop_kernels._decay_start(loop, Lw)[1] < H)  # the chain runs

    def both(P, heads):
        monkeypatch.setattr(loop_kernels, "DECAY_TOLERANCE", 1e-3)
        got = worst_pulses(P, heads, np.zeros(C), n_p, H + Lw, min_lag=1)
        monkeypatch.setattr(loop_kernels, "DECAY_TOLERANCE", -1.0)  # every row selected
        exact = worst_pulses(P, heads, np.zeros(C), n_p, H + Lw, min_lag=1)
        return got, exact, exact > 1e-3 * exact.max(axis=0)

    got, exact, _ = both(rng.uniform(0.2, 2.0, Lw), loop)
    assert np.all(got >= exact * (1 - 1e-12))
    got, exact, seen = both(1.0 + 0.05 * rng.uniform(size=Lw), loop)
    assert np.all(got >= exact * (1 - 1e-12))
    assert np.all(got[seen] <= exact[seen] * 1.01)
    got, exact, seen = both(rng.uniform(0.2, 2.0, Lw), geometric)
    np.testing.assert_allclose(got[seen], exact[seen], rtol=1e-8)


@pytest.mark.parametrize("n_p,min_lag", [(1, 0), (2, 0), (3, 1), (4, 0)])
def test_one_full_pulse_and_the_rest_smaller_bounds_every_placement(n_p, min_lag):
    """With ``rest``, one pulse may be P and the others at most rest: the bound holds every
    placement of that kind by brute force (which one is full included), is reached for a
    single pulse, and is never above the bound with every pulse at P."""
    import itertools

    rng = np.random.default_rng(11)
    Lw, H, C, span = 6, 9, 2, 14
    P = rng.uniform(0.5, 2.0, Lw)
    rest = P * rng.uniform(0.2, 1.0, Lw)
    heads = rng.uniform(0.0, 1.0, (H, C))
    tails = np.zeros(C)
    got = worst_pulses(P, heads, tails, n_p, span, min_lag=min_lag, rest=rest)
    full = worst_pulses(P, heads, tails, n_p, span, min_lag=min_lag)
    assert np.all(got <= full + 1e-12)

    def G(lag):
        return heads[lag] if 0 <= lag < H else tails

    for t in range(span):
        best = np.zeros(C)
        for js in itertools.combinations(range(Lw), n_p):
            for big in js:
                y = sum(((P[j] if j == big else rest[j]) * G(t - j) if t - j >= min_lag
                         else np.zeros(C)) for j in js)
                best = np.maximum(best, y)
        assert np.all(got[t] >= best - 1e-12)
        if n_p == 1:
            np.testing.assert_allclose(got[t], best, rtol=1e-12, atol=1e-15)


def test_the_envelope_allows_for_the_resolution_of_the_simulated_error():
    """e = q - q_d is simulated as a difference of numbers near |q_d| (1 - cos(pi t / 3): up
    to 2 rad): the envelope carries 16 eps (1 + |q_d|max) more, so that a bound the run
    reaches exactly does not fail on the last bit; at t = 0 with no initial error it is
    exactly that (|q_d| < 0.006 rad over the first 0.1 s)."""
    from mrr_toolkit.bounds import derive_bounds
    from mrr_toolkit.commands import load_robot
    from mrr_toolkit.envelope import ROUNDOFF_ULPS
    from mrr_toolkit.model import RobotModel

    robot = RobotModel.from_config(load_robot("paper_planar3"))
    cert = derive_bounds(robot, duration=0.1).certificate
    allowance = ROUNDOFF_ULPS * np.finfo(float).eps
    for env in cert.joints:
        assert allowance < env.e_plant[0] < 1.006 * allowance
        assert np.all(env.e_plant > allowance)


def test_an_auto_designs_certificate_from_its_settled_envelopes_is_the_one_from_zero(
        monkeypatch):
    """The design hands its settled envelopes to the certificate as the fixed point's start:
    any start is sound (the last pass checks every envelope within its assumption), and this
    one reaches the envelopes the start from zero reaches, within the fixed point's margin."""
    from mrr_toolkit.bounds import derive_bounds
    from mrr_toolkit.commands import load_robot
    from mrr_toolkit.envelope import MARGIN, EnvelopeProblem
    from mrr_toolkit.model import RobotModel

    seen = {}
    certify = EnvelopeProblem.certify

    def both(self, loops, start=None):
        seen["zero"] = certify(self, loops)
        seen["start"] = start is not None
        return certify(self, loops, start)

    monkeypatch.setattr(EnvelopeProblem, "certify", both)
    robot = RobotModel.from_config(load_robot("paper_planar3"))
    cert = derive_bounds(robot, preset="auto", target_error=2e-4, duration=4.0).certificate
    assert seen["start"] and cert.certified and seen["zero"].certified
    for a, b in zip(cert.joints, seen["zero"].joints):
        assert abs(a.max_error / b.max_error - 1.0) < MARGIN


def test_at_rest_the_controller_applies_no_sign_friction():
    """What the pulse bound takes of the controller: at qd = 0 its friction model's sign part
    and the adaptive sign channels give nothing, whatever their parameters and states (so a
    joint at rest feels only the true holding friction as that mismatch)."""
    import dataclasses

    from mrr_toolkit import controller as ctl
    from mrr_toolkit.bounds import derive_bounds
    from mrr_toolkit.commands import load_robot
    from mrr_toolkit.model import RobotModel

    robot = RobotModel.from_config(load_robot("paper_planar3"))
    jb = derive_bounds(robot).joints[1]
    torques = []
    for f_c, f_s, states in ((0.0, 0.0, (0.0, 0.0, 0.0)), (5.0, 9.0, (0.3, -0.2, 0.1))):
        params = ctl.module_params(robot.modules[1], jb)
        scalars = params.scalars.copy()
        scalars[ctl.S_FC], scalars[ctl.S_FS] = f_c, f_s
        c = ctl.ModuleController(dataclasses.replace(params, scalars=scalars), 1e9)
        c._state[1:4] = states
        torques.append(c.step(0.01, 0.0, 3.0, 0.0, 0.2, 1.1, 1e-3))
    assert torques[0] == pytest.approx(torques[1], rel=1e-12, abs=1e-12)


def test_the_coulomb_channels_robust_term_is_linear_feedback_away_from_rest():
    """What the loop's kernels take of the controller (EnvelopeProblem._kappa): the Coulomb
    channel's robust term -rho_1 sgn(qd) sat(sgn(qd) r / eps_1) is exactly -(rho_1 / eps_1) r
    within its boundary layer for either sign of qd, -rho_1 sgn(r) outside it, and 0 at rest."""
    import dataclasses

    from mrr_toolkit import controller as ctl
    from mrr_toolkit.bounds import derive_bounds
    from mrr_toolkit.commands import load_robot
    from mrr_toolkit.model import RobotModel

    robot = RobotModel.from_config(load_robot("paper_planar3"))
    jb = derive_bounds(robot).joints[2]
    base = ctl.module_params(robot.modules[2], jb)
    lam = float(base.scalars[ctl.S_LAMBDA])
    eps_1 = float(base.friction[1, ctl.F_EPS])
    rho_1 = 0.7

    def torque(rho, q, qd):
        friction = base.friction.copy()
        friction[1, ctl.F_RHO] = rho
        c = ctl.ModuleController(dataclasses.replace(base, friction=friction), 1e9)
        return c.step(q, qd, 3.0, 0.0, 0.0, 1.1, 1e-3)

    for qd in (-0.3, -1e-6, 1e-6, 0.4):
        for r in (-3.0 * eps_1, -0.5 * eps_1, 0.2 * eps_1, 0.9 * eps_1, 2.0 * eps_1):
            q = (r - qd) / lam  # e = q, e_dot = qd: r = qd + lam q
            du = torque(rho_1, q, qd) - torque(0.0, q, qd)
            want = -rho_1 / eps_1 * r if abs(r) <= eps_1 else -rho_1 * math.copysign(1.0, r)
            assert du == pytest.approx(want, rel=1e-9, abs=1e-12), (qd, r)
    assert torque(rho_1, 0.5 * eps_1 / lam, 0.0) == torque(0.0, 0.5 * eps_1 / lam, 0.0)


def test_truncation_keeps_the_kernel_sum():
    g = np.exp(-np.arange(5000) / 50.0)
    head, tail = truncate(g)
    assert head.size < g.size
    assert head.sum() + tail == pytest.approx(g.sum(), rel=1e-12)
    assert tail <= 1e-12 * g.sum()


# ------------------------------------------------------------------------- friction windows
def _spec() -> FrictionSpec:
    return FrictionSpec(nominal=FrictionParams(1.2, 3.0, 4.0, 80.0),
                        low=FrictionParams(1.2, 2.8, 4.0, 80.0),
                        high=FrictionParams(1.8, 4.2, 6.0, 120.0), rho_f=0.5)


def _f(v, b, fc, fs, ft):
    return (fc + fs * np.exp(-ft * v * v)) * np.sign(v) + b * v


@pytest.mark.parametrize("window", [(0.05, 0.09), (0.2, 0.4), (-0.3, -0.25), (0.9, 1.05)])
def test_friction_mismatch_bound_holds_by_brute_force(window):
    """max |hat f(v1) - f(v2)| over parameters in the box and v1, v2 of one sign in the window
    (|v1 - v2| <= dv) stays below F - rho_f."""
    spec = _spec()
    lo, hi = window
    dv = 0.01
    F, P, _ = window_bounds(spec, np.array([lo]), np.array([hi]), np.array([dv]))
    rng = np.random.default_rng(1)
    n = 200000
    v1 = rng.uniform(lo, hi, n)
    v2 = np.clip(v1 + rng.uniform(-dv, dv, n), lo, hi)
    par = [rng.uniform(getattr(spec.low, p), getattr(spec.high, p), n)
           for p in ("b", "f_c", "f_s", "f_tau")]
    nom = spec.nominal
    worst = np.abs(_f(v1, nom.b, nom.f_c, nom.f_s, nom.f_tau) - _f(v2, *par)).max()
    assert worst <= F[0] - spec.rho_f
    assert worst >= 0.5 * (F[0] - spec.rho_f)  # and not absurdly loose
    assert P[0] == 0.0  # one sign: no reversal pulse


def test_a_window_through_zero_carries_the_reversal_pulse():
    spec = _spec()
    F, P, Y = window_bounds(spec, np.array([-0.01]), np.array([0.02]), np.array([0.01]))
    # opposite signs: up to the nominal's and the largest static friction together
    assert P[0] >= (spec.nominal.f_c + spec.nominal.f_s) + (spec.high.f_c + spec.high.f_s)
    assert Y[:, 0].tolist()[:3] == [0.02, 1.0, 1.0]


# --------------------------------------------------------------------- the run inside it
@pytest.fixture(scope="module")
def soundness():
    import soundness as study

    return study


@pytest.mark.slow
def test_runs_stay_inside_their_certificates(soundness):
    """A small sample of the soundness study: built-in and random robots, drawn friction and
    sensor noise, every variant the draws give; no certified run leaves its envelope."""
    jobs = [("paper_planar3", "paper_planar3", 3, 1.5)]
    jobs += [(f"random_{k}", soundness.random_config(k), 2, None) for k in (5, 7, 8)]
    records = [soundness.study_one(job) for job in jobs]
    summary = soundness.summarize(records)
    assert summary["violations"] == 0
    assert summary["certified_configurations"] >= 3
    # the random draws cover the variants without a sensor, whose certificates are their own
    assert {r["variant"] for r in records} >= {"paper", "no-sensor", "pd"}
    for p in summary["robots"]:
        if p["certified"]:
            assert 1.0 <= p["ratio_min"] and p["ratio_median"] < 30
    # every certificate's interconnection gain is below 1 (mrr_toolkit.interconnection)
    assert 0.0 < summary["largest_certified_gain"] < 1.0


def _verify_json(tmp_path, *options):
    out = tmp_path / "v.json"
    r = run_script(["verify", "--duration", "3", *options, "--json", str(out)])
    return r, (json.loads(out.read_text()) if out.exists() else None)


@pytest.mark.parametrize("options", [("--variant", "pd"), ("--variant", "no-sensor"),
                                     ("--sensor-delay", "0.05"), ("--rate", "150"),
                                     ("--sensor-noise", "2", "--sensor-ripple", "0.02")])
def test_each_run_is_checked_against_a_certificate_for_what_ran(tmp_path, options):
    """Controller variants, a 50 ms sensor delay, a 150 Hz controller with the paper's gains,
    noisy sensors: each gets a bound derived for it, and the run stays within it."""
    r, data = _verify_json(tmp_path, *options)
    assert r.code == 0, r.out + r.err
    assert data["verdict"] == "pass"
    for j in data["joints"]:
        assert 0 < j["envelope_use"] <= 1.0
        assert math.isfinite(j["predicted_bound"]) and j["max_abs_error"] <= j["predicted_bound"]


def test_the_bound_grows_with_what_it_covers(tmp_path):
    """More sensor delay, more noise, a slower controller: a larger certified bound."""
    base = [j["predicted_bound"] for j in _verify_json(tmp_path)[1]["joints"]]
    for options in (("--sensor-delay", "0.02"), ("--sensor-noise", "2"), ("--rate", "300")):
        other = [j["predicted_bound"] for j in _verify_json(tmp_path, *options)[1]["joints"]]
        assert all(b < o for b, o in zip(base, other)), options


def test_a_zero_stiction_nominal_gets_a_finite_certified_bound(tmp_path):
    """Nominal f_s = 0: the regressor's f_tau entry is identically zero; its channel is dropped
    (never eps = inf times rho = inf), and the bound is finite and certified."""
    data = robot_data("paper_planar3")
    for m in data["modules"][1:]:
        m["overrides"] = {"friction": {
            "nominal": {"b": 1.2, "f_c": 3.0, "f_s": 0.0, "f_tau": 80.0},
            "range": {"b": [1.2, 1.8], "f_c": [2.8, 4.2], "f_s": [0.0, 0.02],
                      "f_tau": [80.0, 120.0]}, "rho_f": 0.5}}
    data["scenario"]["gains"] = {"preset": "auto", "target_error": 3e-4}
    cfg = write_yaml(tmp_path / "fs0.yaml", data)
    out = tmp_path / "b.json"
    r = run_script(["bounds", str(cfg), "--duration", "3", "--json", str(out)])
    assert r.code == 0, r.out + r.err
    b = json.loads(out.read_text())
    assert b["certified"] is True
    for j in b["joints"]:
        assert math.isfinite(j["c"]) and 0 < j["predicted_bound"] <= 3e-4
        assert j["gains"]["eps_p"][3] is None  # infinite: written as null, and unused


def test_a_wide_friction_range_on_small_modules_verifies_at_the_target_it_quotes(tmp_path):
    """The datasheet of the report: three act_medium modules, nominal at the low end of a
    wide range. No certificate reaches 1 mrad at 1 kHz: the design says so in one line with a
    target the whole robot is certified for, and that target verifies, the run inside
    its envelope (it once passed against an unsound 1 mrad bound, then had no certificate)."""
    fr = {"nominal": {"b": 0.01, "f_c": 0.005, "f_s": 0.003, "f_tau": 150},
          "range": {"b": [0.01, 0.2], "f_c": [0.004, 0.006], "f_s": [0.002, 0.004],
                    "f_tau": [120, 190]}, "rho_f": 0.002}
    data = {"name": "legit3", "gravity": [0.0, 0.0, -9.81],
            "modules": [{"type": "base_standard"}]
            + [{"type": "act_medium", "id": f"j{k + 1}", "overrides": {"friction": fr},
                **({"mount": {"xyz": [0, 0, 0], "rpy": [math.pi / 2, 0, 0]}} if k == 1 else {})}
               for k in range(3)],
            "scenario": {"duration": 2.0, "gains": {"preset": "auto", "target_error": 1e-3}}}
    r = run_script(["verify", str(write_yaml(tmp_path / "legit.yaml", data))])
    assert r.code == 2, r.out + r.err
    quoted = re.search(r"whole robot is certified for ([0-9.e-]+) rad at 1000 Hz", r.err)
    assert quoted, r.err
    target = float(quoted.group(1))
    assert 1e-3 < target < 0.05
    data["scenario"]["gains"]["target_error"] = target
    out = tmp_path / "v.json"
    r = run_script(["verify", str(write_yaml(tmp_path / "legit.yaml", data)), "--json",
                    str(out)])
    assert r.code == 0, r.out + r.err
    joints = json.loads(out.read_text())["joints"]
    assert all(0 < j["envelope_use"] <= 1 and j["predicted_bound"] <= target for j in joints)


def test_the_saved_run_carries_its_envelope_and_the_viewer_colours_by_it(tmp_path):
    from mrr_toolkit.view import load_run

    run_file, page = tmp_path / "r.npz", tmp_path / "v.html"
    assert run_script(["verify", "--duration", "1", "--save", str(run_file)]).code == 0
    run = load_run(run_file)
    assert run.envelope is not None and run.envelope.shape == run.e.shape
    assert np.all(np.abs(run.e) <= run.envelope)
    assert run_script(["view", "--run", str(run_file), "--export", str(page)]).code == 0
    text = page.read_text(encoding="utf-8")
    assert "its certified envelope" in text
    assert "<title>paper_planar3: run of 1 s - mrr-toolkit viewer</title>" in text


@pytest.mark.parametrize("rate", ["1000", "5000"])
def test_a_delayed_sensor_at_the_start_is_inside_the_certificate(tmp_path, rate):
    """Found by an independent check: with a 20 ms delay the first readings are of the plant at
    rest (no acceleration), so they miss every joint's reference acceleration at t = 0, a heavy
    rotor's above it included. A narrow friction datasheet below makes the envelope small
    enough to show it; the run must stay inside its certificate."""
    fr = {"nominal": {"b": 1.5, "f_c": 3.0, "f_s": 4.0, "f_tau": 100.0},
          "range": {"b": [1.5, 1.503], "f_c": [3.0, 3.01], "f_s": [4.0, 4.01],
                    "f_tau": [100.0, 101.0]}, "rho_f": 0.05}
    data = {"name": "delayed", "gravity": [0.0, 0.0, 0.0],
            "modules": [{"type": "paper_base"},
                        {"type": "paper_joint_1", "id": "j1", "overrides": {"friction": fr}},
                        {"type": "paper_joint_3", "id": "j2",
                         "overrides": {"rotor": {"inertia": 0.6, "inertia_transverse": 0.45}}}],
            "scenario": {"duration": 0.5, "rate": float(rate), "gains": {"preset": "paper"},
                         "trajectory": {"type": "cosine", "amplitude": 0.5, "omega": 2.0},
                         "sensor": {"delay": 0.02}}}
    cfg = write_yaml(tmp_path / "d.yaml", data)
    out = tmp_path / "v.json"
    r = run_script(["verify", str(cfg), "--json", str(out)])
    assert r.code == 0, r.out + r.err
    assert all(0 < j["envelope_use"] <= 1 for j in json.loads(out.read_text())["joints"])


def test_a_reference_that_saturates_a_motor_or_sensor_has_no_certificate(tmp_path):
    """The certificate models an unsaturated loop: a motor too weak for the reference alone
    (or a sensor too small for its load) is not called certified by bounds (exit 3)."""
    data = robot_data("paper_planar3")
    data["modules"][1]["overrides"] = {"motor": {"torque_limit": 1e-3}}
    data["modules"][2]["overrides"] = {"sensor": {"full_scale": 1.0}}
    cfg = write_yaml(tmp_path / "weak.yaml", data)
    r = run_script(["bounds", str(cfg), "--duration", "1"])
    assert r.code == 3, r.out + r.err
    assert "the reference alone needs at least" in r.out
    assert "j2: no certificate: the reference alone loads its sensor" in r.out


def test_an_initial_error_that_saturates_the_first_commands_has_no_certificate(tmp_path):
    """The reference alone is well within the motors, but an initial error of 10 mrad asks
    j1's controller for about M lambda^2 e0 = 4000 N m at once against its 200 N m limit: the
    envelope may close, yet it models an unsaturated loop, so bounds gives no certificate
    (exit 3), saying why; 1e-5 rad of initial error is certified."""
    data = robot_data("paper_planar3")
    data["scenario"] = {"duration": 1.0, "initial": {"q": [0.01, 0.0, 0.0]}}
    r = run_script(["bounds", str(write_yaml(tmp_path / "kick.yaml", data))])
    assert r.code == 3, r.out + r.err
    assert "j1: no certificate: its first command is at least" in r.out
    assert "above the motor's limit 200 N m" in r.out
    data["scenario"]["initial"]["q"] = [1e-5, 0.0, 0.0]
    r = run_script(["bounds", str(write_yaml(tmp_path / "small.yaml", data))])
    assert r.code == 0, r.out + r.err
