"""`mrr-config verify` through the real entry points: verdicts, JSON contract, runs, bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mrr_config import main
from conftest import robot_data, run_script, write_yaml

JOINT_KEYS = {"name", "max_abs_error", "rms_error", "predicted_bound", "max_motor_torque",
              "max_sensor_torque"}


def test_default_robot_reproduces_section_4_and_passes(tmp_path, capsys):
    out = tmp_path / "v.json"
    run = tmp_path / "run.npz"
    assert main(["verify", "--json", str(out), "--save", str(run)]) == 0
    text = capsys.readouterr().out
    assert "verdict: PASS" in text
    data = json.loads(out.read_text())
    assert data["robot"] == "paper_planar3" and data["verdict"] == "pass"
    assert {"robot", "verdict", "joints", "scenario", "wall_time_s"} <= set(data)
    assert data["scenario"]["duration"] == 18.0 and data["scenario"]["preset"] == "paper"
    assert data["scenario"]["trajectory"][0]["type"] == "cosine"
    for j in data["joints"]:
        assert JOINT_KEYS <= set(j)
        assert 0 < j["max_abs_error"] <= j["predicted_bound"]
        assert f"{j['max_abs_error']:.3e}" in text
    saved = np.load(run)
    assert saved["q"].shape == (18001, 3) and str(saved["robot"]) == "paper_planar3"
    # max|e| is taken at every plant step: at least the samples' maximum, and close to it
    at_samples = np.abs(saved["e"]).max(axis=0)
    at_steps = np.array([j["max_abs_error"] for j in data["joints"]])
    assert np.all(at_samples <= at_steps) and np.all(at_steps <= 1.01 * at_samples)
    # the run used at most its certified envelope, which is the predicted bound's profile
    assert all(0 < j["envelope_use"] <= 1 for j in data["joints"])


def test_the_saved_run_plays_in_the_viewer(tmp_path, capsys):
    from mrr_toolkit.view import load_run

    run = tmp_path / "run.npz"
    assert main(["verify", "--duration", "1", "--save", str(run)]) == 0
    capsys.readouterr()
    loaded = load_run(run)
    assert loaded.q.shape[1] == 3


def test_friction_outside_the_datasheet_fails_with_a_reason(tmp_path):
    out = tmp_path / "v.json"
    r = run_script(["verify", "--friction-scale", "3", "--duration", "3", "--json", str(out)])
    assert r.code == 1, r.err
    assert "verdict: FAIL" in r.out and "outside the datasheet range" in r.out
    data = json.loads(out.read_text())
    assert data["verdict"] == "fail" and any("f_c" in x for x in data["reasons"])


def test_samples_report_the_worst_case(tmp_path):
    out = tmp_path / "v.json"
    r = run_script(["verify", "--duration", "3", "--samples", "2", "--json", str(out)])
    assert r.code == 0, r.out + r.err
    data = json.loads(out.read_text())
    assert data["samples"] == 2 and data["verdict"] == "pass"
    nominal = run_script(["verify", "--duration", "3", "--json", str(tmp_path / "n.json")])
    assert nominal.code == 0
    base = json.loads((tmp_path / "n.json").read_text())
    for w, b in zip(data["joints"], base["joints"]):
        assert w["max_abs_error"] >= b["max_abs_error"]


def test_a_slow_controller_fails_on_divergence(tmp_path):
    r = run_script(["verify", "--rate", "10", "--duration", "5"])
    assert r.code == 1
    assert "diverged at t =" in r.out


def _one_line_error(run, *needles):
    assert run.code == 2, run.out + run.err
    lines = run.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.err, run.err
    for needle in needles:
        assert needle in lines[0], lines[0]


@pytest.mark.parametrize("args,needles", [
    (["--sensor-ripple", "2"], ["--sensor-ripple", "<= 1"]),
    (["--duration", "0"], ["--duration", "> 0"]),
    (["--rate", "-5"], ["--rate", "> 0"]),
    (["--samples", "-1"], ["--samples", ">= 0"]),
    (["--preset", "auto"], ["--preset", "--target-error"]),
    (["--target-error", "1e-9"], ["joint j1"]),
    (["--preset", "paper", "--target-error", "1e-3"], ["--preset", "conflicts"]),
])
def test_bad_options(tmp_path, args, needles):
    out = tmp_path / "v.json"
    out.write_text("keep")
    _one_line_error(run_script(["verify", *args, "--json", str(out)]), *needles)
    assert out.read_text() == "keep"


@pytest.mark.parametrize("scenario,field", [
    ({"trajectory": {"type": "spline"}}, "scenario.trajectory.type"),
    ({"duraton": 5}, "scenario.duraton"),
    ({"sensor": {"delay": -1}}, "scenario.sensor.delay"),
    ({"initial": {"q": [0, 0]}}, "scenario.initial.q"),
    ({"payload_change": {"time": 1.0, "mass": -2}}, "scenario.payload_change.mass"),
    ({"transient": 30}, "scenario.transient"),
    ({"trajectory": {"type": "cosine", "amplitude": 5.0}}, "outside its limits"),
    ({"seed": 1.5}, "scenario.seed"),
    ({"payload_change": {"time": 100.0, "mass": 1.0}}, "scenario.payload_change.time"),
    ({"trajectory": {"type": "cosine", "amplitude": 0.5, "omega": 20.0}}, "velocity limit"),
])
def test_bad_scenario_fields_name_the_file_and_field(tmp_path, scenario, field):
    data = robot_data("paper_planar3")
    data["scenario"] = scenario
    cfg = write_yaml(tmp_path / "bad.yaml", data)
    _one_line_error(run_script(["verify", str(cfg)]), str(cfg), field)


def test_verify_view_serves_the_run_and_stops_on_ctrl_c():
    import signal
    import subprocess
    import time
    import urllib.request

    from conftest import mrr_config_exe

    proc = subprocess.Popen([mrr_config_exe(), "verify", "--duration", "1", "--view", "--no-open",
                             "--port", "0"], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    try:
        url = None
        deadline = time.monotonic() + 60
        while url is None and time.monotonic() < deadline:
            line = proc.stdout.readline()
            if "http://127.0.0.1:" in line:
                url = line.split(" at ", 1)[1].split()[0]
        assert url is not None, proc.stderr.read()
        page = urllib.request.urlopen(url, timeout=10).read()
        assert b"<html" in page.lower()
    finally:
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "Traceback" not in err


def test_scenario_sensor_values_enter_the_predicted_bound(tmp_path, capsys):
    ideal, worse = tmp_path / "i.json", tmp_path / "w.json"
    assert main(["verify", "--duration", "1", "--json", str(ideal)]) == 0
    assert main(["verify", "--duration", "1", "--sensor-nonlinearity", "0.05", "--json",
                 str(worse)]) == 0
    capsys.readouterr()
    a, b = json.loads(ideal.read_text()), json.loads(worse.read_text())
    for ja, jb in zip(a["joints"], b["joints"]):
        assert jb["predicted_bound"] > ja["predicted_bound"]


def test_friction_given_in_the_scenario(tmp_path):
    data = robot_data("paper_planar3")
    data["scenario"] = {"duration": 2.0, "friction": {
        "law": "given", "b": [1.5, 0.3], "f_c": [3.5, 0.7], "f_s": [5.0, 1.0],
        "f_tau": [100.0, 20.0], "f_q": 0.5}}
    same = write_yaml(tmp_path / "same.yaml", data)
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert run_script(["verify", str(same), "--json", str(a)]).code == 0
    assert run_script(["verify", "--duration", "2", "--json", str(b)]).code == 0
    # The paper's friction written out equals the one built from the datasheet ranges.
    assert [j["max_abs_error"] for j in json.loads(a.read_text())["joints"]] == \
        [j["max_abs_error"] for j in json.loads(b.read_text())["joints"]]
    data["scenario"]["friction"]["f_s"] = [9.0, 1.0]
    outside = write_yaml(tmp_path / "outside.yaml", data)
    r = run_script(["verify", str(outside)])
    assert r.code == 1 and "true f_s varies over [8, 10]" in r.out


def test_verify_report_writes_the_report_of_the_same_run(tmp_path, capsys):
    out, v = tmp_path / "rep", tmp_path / "v.json"
    assert main(["verify", "--duration", "1", "--json", str(v), "--report", str(out)]) == 0
    capsys.readouterr()
    report = json.loads((out / "report.json").read_text())
    verdict = json.loads(v.read_text())
    for a, b in zip(report["verify"]["joints"], verdict["joints"]):
        assert a["max_abs_error"] == b["max_abs_error"]
    assert (out / "report.html").is_file() and (out / "report.md").is_file()


def test_the_spatial_arm_runs_but_is_not_certified():
    """Its sensors carry loads comparable to their rotors' reflected inertia, read one sample
    late: the envelope's fixed point does not close at 1 kHz. The run is made and checked, and
    the verdict says plainly that no certificate covers it (exit 3), never "pass"."""
    r = run_script(["verify", "spatial_arm6", "--duration", "2", "--sensor-noise", "0",
                    "--sensor-ripple", "0", "--sensor-nonlinearity", "0", "--sensor-delay", "0",
                    "--sensor-resolution", "0"])
    assert r.code == 3, r.out
    assert "verdict: NOT CERTIFIED" in r.out and "no certificate" in r.out
    assert "PASS" not in r.out


def test_a_urdf_is_not_a_configuration(tmp_path):
    urdf = tmp_path / "r.urdf"
    assert run_script(["build", "-o", str(urdf)]).code == 0
    _one_line_error(run_script(["verify", str(urdf)]), str(urdf), "is a URDF")
