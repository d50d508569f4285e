"""`mrr-config bounds` through the real entry points: table, JSON contract, bad input."""

from __future__ import annotations

import json

import pytest

from mrr_config import main
from conftest import robot_data, run_script, write_yaml

JOINT_KEYS = {"name", "M", "coupling", "accel_bound", "vel_bound", "rho", "gains",
              "predicted_bound"}


def test_default_robot_table_and_json(tmp_path, capsys):
    out = tmp_path / "bounds.json"
    assert main(["bounds", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "paper_planar3" in text and "Property 1 holds" in text
    for name in ("j1", "j2", "j3"):
        assert f"\n{name} " in text
    data = json.loads(out.read_text())
    assert data["robot"] == "paper_planar3"
    assert [j["name"] for j in data["joints"]] == ["j1", "j2", "j3"]
    assert [j["M"] for j in data["joints"]] == pytest.approx([40.0, 20.0, 10.0])
    for j in data["joints"]:
        assert JOINT_KEYS <= set(j)
        assert j["predicted_bound"] > 0 and j["gains"]["lambda"] == 100.0
        for term in j["coupling"]["dot"]:
            assert term["certified"] == [1.0, 1.0]
        for term in j["coupling"]["triple"]:
            assert term["certified"] == [0.0, 0.0]
        # the predicted bound printed in the table is the JSON's
        assert f"{j['predicted_bound']:.3e}" in text


def test_bounds_of_a_built_urdf_equal_those_of_its_config(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    assert main(["build", "paper_planar3", "-o", str(urdf)]) == 0
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    for source, out in (("paper_planar3", a), (str(urdf), b)):  # one reversal of the reference
        assert main(["bounds", source, "--target-error", "2e-4", "--duration", "3.5",
                     "--json", str(out)]) == 0
    capsys.readouterr()
    assert json.loads(a.read_text())["joints"] == json.loads(b.read_text())["joints"]


def _one_line_error(run, *needles):
    assert run.code == 2, run.err
    lines = run.err.strip().splitlines()
    assert len(lines) == 1, run.err
    assert "Traceback" not in run.err
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_unreachable_target_accuracy(tmp_path):
    out = tmp_path / "b.json"
    run = run_script(["bounds", "spatial_arm6", "--target-error", "1e-7", "--duration", "1",
                      "--json", str(out)])
    _one_line_error(run, "joint j1", "1e-07")
    assert not out.exists()


def test_zero_sample_rate(tmp_path):
    _one_line_error(run_script(["bounds", "--rate", "0"]), "--rate", "> 0")


def test_auto_without_target():
    _one_line_error(run_script(["bounds", "--preset", "auto"]), "--target-error")


def test_urdf_without_rotor_data(tmp_path):
    plain = tmp_path / "plain.urdf"
    plain.write_text('<?xml version="1.0"?>\n<robot name="r"><link name="a"/></robot>\n')
    _one_line_error(run_script(["bounds", str(plain)]), str(plain), "rotor")


def test_inverted_friction_range_in_an_override(tmp_path):
    data = robot_data("paper_planar3")
    data["modules"][2]["overrides"] = {"friction": {"range": {"f_c": [4.2, 2.8]}}}
    cfg = write_yaml(tmp_path / "bad.yaml", data)
    _one_line_error(run_script(["bounds", str(cfg)]), str(cfg),
                    "modules[2].overrides.friction.range.f_c", "inverted")


def test_existing_json_is_left_alone_on_error(tmp_path):
    out = tmp_path / "b.json"
    out.write_text("keep me")
    run = run_script(["bounds", "--rate", "-1", "--json", str(out)])
    assert run.code == 2
    assert out.read_text() == "keep me"


def test_bounds_follow_the_scenario_that_verify_runs(tmp_path, capsys):
    """spatial_arm6's scenario asks for auto gains with a 1 mrad target: both commands use it."""
    b, v = tmp_path / "b.json", tmp_path / "v.json"
    # no certificate covers the spatial arm at 1 kHz (exit 3); the gains are still designed
    assert main(["bounds", "spatial_arm6", "--duration", "1", "--json", str(b)]) == 3
    # 0 verified or 3 not certified (what the run's certificate covers is not this test's topic)
    assert main(["verify", "spatial_arm6", "--duration", "1", "--json", str(v)]) in (0, 3)
    capsys.readouterr()
    bounds, verdict = json.loads(b.read_text()), json.loads(v.read_text())
    assert bounds["preset"] == "auto" and bounds["target_error"] == 1e-3
    # The reason says what failed: a joint's envelope that closes but misses the target is
    # not called one that does not close.
    reason = bounds["certificate"]["reasons"][0]
    closes, misses = "its envelope closes at lambda", "above the target 0.001 rad"
    assert (closes in reason and misses in reason) or "does not close" in reason, reason
    assert [j["predicted_bound"] for j in bounds["joints"]] == \
        [j["predicted_bound"] for j in verdict["joints"]]


def test_a_built_urdf_carries_the_friction_spatial_frequency(tmp_path, capsys):
    """The datasheet's spatial frequency rides in the URDF's module data and is checked there:
    the URDF's bounds are its configuration's, and a bad value is one line."""
    data = robot_data("paper_planar3")
    for m in data["modules"][1:]:
        m["overrides"] = {"friction": {"spatial_frequency": 500.0}}
    cfg = write_yaml(tmp_path / "fast.yaml", data)
    urdf = tmp_path / "fast.urdf"
    assert main(["build", str(cfg), "-o", str(urdf)]) == 0
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    assert main(["bounds", str(cfg), "--duration", "1", "--json", str(a)]) == 0
    assert main(["bounds", str(urdf), "--duration", "1", "--json", str(b)]) == 0
    capsys.readouterr()
    assert json.loads(a.read_text())["joints"] == json.loads(b.read_text())["joints"]
    from mrr_toolkit.api import robot_model

    assert {m.friction.spatial_frequency for m in robot_model(str(urdf)).modules} == {500.0}
    bad = tmp_path / "bad.urdf"
    text = urdf.read_text()
    assert text.count("spatial_frequency&quot;:500.0") == 3
    bad.write_text(text.replace("spatial_frequency&quot;:500.0", "spatial_frequency&quot;:-5.0"))
    _one_line_error(run_script(["bounds", str(bad)]), "spatial_frequency", ">= 0")


def test_the_smallest_target_quoted_without_a_certificate_is_one_every_joint_meets(tmp_path):
    """spatial_arm6 has no certificate at 1 kHz: its joints are designed from their own
    continuous-time bounds, and the target the refusal quotes is met by every joint at once
    (it was each joint's alone: five rounds of asking before one was accepted)."""
    import re

    first = run_script(["bounds", "spatial_arm6", "--duration", "1", "--target-error", "1e-9"])
    _one_line_error(first, "the smallest target every joint reaches")
    quoted = re.search(r"every joint reaches at 1000 Hz is ([0-9.e-]+) rad", first.err).group(1)
    again = run_script(["bounds", "spatial_arm6", "--duration", "1", "--target-error", quoted])
    assert again.code == 3, again.err  # designed, and said to have no certificate


def test_a_wrong_preset_in_the_file_is_refused_even_where_an_option_overrides_it(tmp_path):
    """The file's own gains.preset is checked: an option given on top does not hide a typo in
    the file (it was ignored without a word)."""
    data = robot_data("paper_planar3")
    data["scenario"] = {"gains": {"preset": "fast"}}
    cfg = write_yaml(tmp_path / "typo.yaml", data)
    _one_line_error(run_script(["bounds", str(cfg), "--preset", "paper", "--duration", "1"]),
                    "scenario.gains.preset = 'fast'")


def test_an_auto_design_shows_its_trials_on_one_status_line():
    """An auto design cannot count its trials ahead: it shows the joint and lambda it is trying
    on one line that each trial rewrites, cleared at the end; nothing when quiet, nothing
    outside a command that asks for it."""
    import io

    import mrr_toolkit as mrr
    from mrr_toolkit.progress import design_status

    scenario = mrr.scenario_for("paper_planar3", target_error=2e-4, duration=2.0)
    shown = io.StringIO()
    with design_status(stream=shown):
        mrr.bounds_for(scenario)
    text = shown.getvalue()
    assert "designing j1: lambda = " in text and "designing j3: lambda = " in text
    assert "\n" not in text and text.endswith("\r")  # one line, cleared
    quiet = io.StringIO()
    with design_status(quiet=True, stream=quiet):
        mrr.bounds_for(scenario)
    assert quiet.getvalue() == ""
