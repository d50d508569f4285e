"""The hostile inputs of the robustness issue, through ``main(argv)``: one line, the right exit code,
no pre-existing file changed, no temporary left behind.

Exit codes: 0 success, 1 verification failed, 2 bad input or any other failure, 3 not certified,
130 interrupted.
"""

from __future__ import annotations

import errno
import os
import types
import zipfile
from pathlib import Path

import numpy as np
import pytest
from conftest import robot_data, run_script, write_yaml

from mrr_toolkit.errors import MRRError

BAD, INTERRUPTED, UNCERTIFIED = 2, 130, 3
_CAPSYS = {}


@pytest.fixture(autouse=True)
def _remember_capsys(capsys):
    _CAPSYS["capsys"] = capsys


def _captured(code):
    from conftest import Run

    out = _CAPSYS["capsys"].readouterr()
    return Run(code, out.out, out.err)


def _one_line(result, code=BAD, *needles):
    assert result.code == code, result.err
    assert result.err.count("\n") == 1 and "Traceback" not in result.err, result.err
    for needle in needles:
        assert needle in result.err, result.err


def _listing(folder: Path) -> dict:
    return {p.name: (p.read_bytes() if p.is_file() and not p.is_symlink() else None)
            for p in folder.iterdir()}


# ------------------------------------------------------------------------------- YAML files
def test_deeply_nested_yaml(cli, tmp_path):
    path = tmp_path / "deep.yaml"
    path.write_text("name: x\nmodules: " + "[" * 600 + "]" * 600 + "\n", encoding="utf-8")
    _one_line(cli(["build", str(path)]), BAD, "nested more than 64")


def test_yaml_alias_bomb(cli, tmp_path):
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]" for k in range(1, 9)]
    path = tmp_path / "bomb.yaml"
    path.write_text("\n".join(lines) + "\nname: *a8\nmodules: []\n", encoding="utf-8")
    _one_line(cli(["build", str(path)]), BAD, "alias")


def test_recursive_alias(cli, tmp_path):
    path = tmp_path / "loop.yaml"
    path.write_text("name: &a [*a]\nmodules: []\n", encoding="utf-8")
    _one_line(cli(["build", str(path)]), BAD, "recursive")


@pytest.mark.parametrize("change,needle", [
    (lambda d: d.update(payload={"mass": 1.0, "inertia": {"ixx": 1e308, "iyy": 1e308,
                                                          "izz": 1e308}}), "payload.inertia"),
    (lambda d: d["modules"][1].update(overrides={"gear_ratio": 1e300}), "gear_ratio"),
    (lambda d: d["modules"][2].update(mount={"xyz": [1e300, 0, 0]}), "mount.xyz"),
    (lambda d: d["modules"][1].update(overrides={"friction": {"nominal": {"b": 5.0}}}),
     "outside its range"),
    (lambda d: d.update(gravity=[0, 0, -1e12]), "gravity"),
    (lambda d: d["modules"][1].update(overrides={"sensor": {"delay": 1e6}}), "sensor.delay"),
    (lambda d: d.update(name="x" * 100_000 + "-"), "name = 'xxxx"),
    (lambda d: d["modules"][1].update(overrides={"rotor": {"inertia": 1e-300}}),
     "rotor.inertia = 1e-300: must be >= 1e-12"),
    (lambda d: d["modules"][1].update(overrides={"link": {"mass": 1e-320}}),
     "link.mass = 1e-320: must be >= 1e-09 kg"),
])
def test_values_outside_physical_ranges(cli, tmp_path, change, needle):
    data = robot_data("paper_planar3")
    change(data)
    path = write_yaml(tmp_path / "arm.yaml", data)
    out = tmp_path / "arm.urdf"
    out.write_text("old\n", encoding="utf-8")
    result = cli(["build", str(path), "-o", str(out)])
    _one_line(result, BAD, needle)
    assert len(result.err) < 1500  # a message never formats an unbounded value
    assert out.read_text(encoding="utf-8") == "old\n"


def test_a_robot_of_49_modules_is_refused_with_its_cost_unless_raised(cli, tmp_path):
    data = robot_data("paper_planar3")
    data["modules"] = [data["modules"][0]] + [{"type": "paper_joint_3", "id": f"m{k}"}
                                              for k in range(48)]
    path = write_yaml(tmp_path / "long.yaml", data)
    result = cli(["build", str(path)])
    _one_line(result, BAD, "at most 24 modules", "--max-modules", "bounds would take about")
    assert cli(["build", str(path), "--max-modules", "60"]).code == 0


# ----------------------------------------------------------------------------- CLI options
@pytest.mark.parametrize("argv,needle", [
    (["verify", "--duration", "1e9"], "--duration"),
    (["verify", "--rate", "1e9"], "--rate"),
    (["verify", "--rate", "1e5", "--duration", "18"], "--max-steps"),
    (["verify", "--rate", "1e-300"], "--rate"),
    (["verify", "--samples", "1000000000"], "--samples"),
    (["verify", "--target-error", "1e300"], "--target-error"),
    (["verify", "--seed", str(2 ** 70)], "--seed"),
    (["verify", "--sensor-delay", "1e6"], "--sensor-delay"),
    (["verify", "--duration", "nan"], "--duration"),
    (["verify", "--port", "70000"], "--port"),
    (["bounds", "--target-error", "1e300"], "--target-error"),
    (["bounds", "--rate", "inf"], "--rate"),
    (["report", "-o", "x", "--samples", "-1"], "--samples"),
    (["verify", "--duration"], "expected one argument"),
    (["verify", "--substeps", "x"], "invalid"),
    (["build", "--max-modules", "0"], "--max-modules"),
    (["build", "--max-modules", "2.5"], "invalid integer"),
    (["build", "--max-modules", "1e13"], "--max-modules"),  # taken as 10^13: past the limit
])
def test_bad_options_are_one_line(cli, tmp_path, monkeypatch, argv, needle):
    monkeypatch.chdir(tmp_path)
    try:
        result = cli(argv)
    except SystemExit as exc:  # argparse's own usage errors leave main() this way
        result = _captured(exc.code)
    _one_line(result, BAD, needle)
    assert list(tmp_path.iterdir()) == []


def test_usage_errors_are_one_line_through_the_script(tmp_path):
    from conftest import run_script

    result = run_script(["verify", "--substeps", "x"], cwd=tmp_path)
    _one_line(result, BAD, "--substeps")


# ------------------------------------------------------------------------------ outputs
def test_output_that_is_the_input_is_refused(cli, tmp_path):
    path = write_yaml(tmp_path / "arm.yaml", robot_data("paper_planar3"))
    before = path.read_bytes()
    _one_line(cli(["build", str(path), "-o", str(path)]), BAD, "also an input")
    assert path.read_bytes() == before
    link = tmp_path / "link.urdf"
    link.symlink_to(path)
    _one_line(cli(["build", str(path), "-o", str(link)]), BAD, "also an input")
    assert path.read_bytes() == before


def test_two_outputs_on_one_file_are_refused_before_the_run(cli, tmp_path, monkeypatch):
    monkeypatch.setattr("mrr_toolkit.verify_command.verify",
                        lambda *a, **k: pytest.fail("the run started"))
    same = tmp_path / "x"
    _one_line(cli(["verify", "--json", str(same), "--save", str(same)]), BAD, "same file")
    (tmp_path / "r").mkdir()
    _one_line(cli(["verify", "--json", str(tmp_path / "r" / "report.json"), "--report",
                   str(tmp_path / "r")]), BAD, "same file")
    _one_line(cli(["verify", "--json", "-", "--save", "-"]), BAD, "standard output")
    assert _listing(tmp_path) == {"r": None} and list((tmp_path / "r").iterdir()) == []


def test_dash_is_stdout_and_the_table_goes_to_stderr(cli, tmp_path, monkeypatch):
    import json

    monkeypatch.chdir(tmp_path)
    result = cli(["bounds", "--json", "-"])
    assert result.code == 0
    assert json.loads(result.out)["robot"] == "paper_planar3"
    assert "Property 1" in result.err
    assert list(tmp_path.iterdir()) == []  # no file named '-'
    built = cli(["build", "-o", "-"])
    assert built.code == 0 and built.out.startswith("<?xml")


def test_a_symlink_is_written_through(cli, tmp_path):
    target = tmp_path / "real.urdf"
    target.write_text("old\n", encoding="utf-8")
    link = tmp_path / "robot.urdf"
    link.symlink_to(target)
    assert cli(["build", "-o", str(link)]).code == 0
    assert link.is_symlink() and target.read_text(encoding="utf-8").startswith("<?xml")


def test_a_fifo_is_refused_and_a_character_device_written_in_place(cli, tmp_path):
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    _one_line(cli(["build", "-o", str(fifo)]), BAD, "FIFO")
    assert fifo.is_fifo()
    assert cli(["build", "-o", os.devnull]).code == 0
    assert Path(os.devnull).is_char_device()
    if Path("/dev/full").exists():
        _one_line(cli(["build", "-o", "/dev/full"]), BAD, "no space")
        assert Path("/dev/full").is_char_device()


def test_an_unwritable_folder_fails_before_the_work(cli, tmp_path, monkeypatch):
    import tempfile

    def refuse(*a, **k):
        raise OSError(errno.EROFS, "Read-only file system")

    out = tmp_path / "b.json"
    out.write_text("old\n", encoding="utf-8")
    monkeypatch.setattr(tempfile, "mkstemp", refuse)
    monkeypatch.setattr("mrr_toolkit.verify.scenario_bounds",
                        lambda *a, **k: pytest.fail("the work started"))
    _one_line(cli(["bounds", "--json", str(out)]), BAD, "Read-only file system")
    assert _listing(tmp_path) == {"b.json": b"old\n"}


def test_a_stale_temporary_of_a_killed_run_is_cleaned(cli, tmp_path):
    stale = tmp_path / ".robot.urdf.999999999.abc.mrr-tmp"
    stale.write_bytes(b"x" * 100)
    live = tmp_path / f".robot.urdf.{os.getppid()}.abc.mrr-tmp"
    live.write_bytes(b"y")
    assert cli(["build", "-o", str(tmp_path / "robot.urdf")]).code == 0
    assert not stale.exists() and live.exists()


# ------------------------------------------------------------------ interrupts and errors
def test_ctrl_c_exits_130_and_leaves_every_output_as_it_was(cli, tmp_path, monkeypatch):
    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr("mrr_toolkit.verify_command.verify", interrupted)
    (tmp_path / "v.json").write_text("old json\n", encoding="utf-8")
    (tmp_path / "run.npz").write_bytes(b"old run")
    result = cli(["verify", "--json", str(tmp_path / "v.json"), "--save",
                  str(tmp_path / "run.npz")])
    assert result.code == INTERRUPTED and result.out == ""
    assert result.err.strip().splitlines() == ["mrr-config verify: interrupted"]
    assert _listing(tmp_path) == {"v.json": b"old json\n", "run.npz": b"old run"}


def test_an_internal_error_is_one_line_naming_its_traceback_file(cli, tmp_path, monkeypatch):
    def broken(*a, **k):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr("mrr_toolkit.verify.scenario_bounds", broken)
    monkeypatch.setattr("tempfile.tempdir", str(tmp_path))
    result = cli(["bounds"])
    _one_line(result, BAD, "internal error: ZeroDivisionError", "full traceback in")
    trace = Path(result.err.split("full traceback in ")[1].split(";")[0])
    assert trace.is_file() and "ZeroDivisionError" in trace.read_text(encoding="utf-8")


def test_not_certified_exits_3(cli, monkeypatch):
    from mrr_toolkit import verify_command

    fake = types.SimpleNamespace(
        robot="r", passed=True, status="not-certified", reasons=("the delay is not covered",),
        joints=(), scenario={"duration": 1.0, "rate": 1000.0, "variant": "paper",
                             "preset": "paper"}, samples=0, wall_time_s=0.1, sim_time_s=1.0)
    monkeypatch.setattr(verify_command, "verify_command", lambda *a: (fake, None))
    result = cli(["verify"])
    assert result.code == UNCERTIFIED and "verdict: NOT CERTIFIED" in result.out
    fake.status, fake.passed = "fail", False
    assert cli(["verify"]).code == 1


def test_help_text_names_every_exit_code():
    from mrr_config import build_parser

    text = build_parser().format_help()
    for code in ("0 success", "1 verification failed", "2 bad input", "3 not certified",
                 "130 interrupted"):
        assert code in text


# ---------------------------------------------------------------------------- run files
def _npz_with_header(path: Path, key: str, shape: tuple) -> Path:
    import io

    from numpy.lib import format as npy_format

    head = io.BytesIO()
    npy_format.write_array_header_1_0(head, {"descr": "<f8", "fortran_order": False,
                                             "shape": shape})
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("robot.npy", _npy(np.array("paper_planar3")))
        z.writestr("joint_names.npy", _npy(np.array(["j1", "j2", "j3"])))
        z.writestr(f"{key}.npy", head.getvalue() + b"\0" * 64)
        z.writestr("q.npy", _npy(np.zeros((2, 3))))
    return path


def _npy(a):
    import io

    buffer = io.BytesIO()
    np.save(buffer, a)
    return buffer.getvalue()


def test_a_run_file_that_would_decompress_to_gigabytes_is_refused(tmp_path):
    from mrr_toolkit.view import load_run

    path = _npz_with_header(tmp_path / "bomb.npz", "t", (10 ** 9, 3))
    with pytest.raises(MRRError, match="decompress to 24 GB"):
        load_run(path)


def test_a_run_file_that_is_a_fifo_is_refused(tmp_path):
    from mrr_toolkit.view import load_run

    fifo = tmp_path / "run.npz"
    os.mkfifo(fifo)
    with pytest.raises(MRRError, match="not a regular file"):
        load_run(fifo)


@pytest.mark.parametrize("text, value", [
    ("7", 7), ("+2e+0", 2), ("2E0", 2), ("12.5e1", 125), ("10e-1", 1), ("1e23", 10 ** 23),
    ("-3e0", -3), ("1.5e0", None), ("2.0000000000000001e0", None), ("1e30", None),
    ("1e99999999", None), ("\uff12", None), ("1_0", None), ("0x10", None), ("nan", None),
])
def test_integer_options_are_read_exactly(text, value):
    """An integer option takes ASCII digits or a whole number in exponent form, read exactly
    (no float in between: 2.0000000000000001e0 is not whole, 1e23 is 10^23), and nothing
    that only looks like one (full-width digits, underscores)."""
    import argparse

    from mrr_toolkit.cli_args import int_option

    if value is None:
        with pytest.raises(argparse.ArgumentTypeError):
            int_option(text)
    else:
        assert int_option(text) == value


@pytest.mark.parametrize("args, message", [
    (["--substeps", "-1e0"], "--substeps = -1: must be >= 1"),
    (["--rate", "-2.5E-3"], "--rate = -0.0025: must be > 0"),
    (["--rate", "-inf"], "--rate = -inf: expected a finite number"),
])
def test_a_negative_number_in_any_spelling_is_an_options_value(cli, args, message):
    """``-1e0`` is a value, not an unknown option: the range check names it."""
    _one_line(cli(["verify", *args]), BAD, message)


def test_a_minus_before_any_digit_is_an_options_value():
    """``-0x10`` is not a number, but it is no option either: the type check names it (it was
    called a missing argument)."""
    _one_line(run_script(["verify", "--rate", "-0x10"]), BAD,
              "argument --rate: invalid float value: '-0x10'")


def test_a_robot_configuration_given_to_explore_is_named_as_such(cli, tmp_path):
    from mrr_toolkit.resources import resolve_config

    _one_line(cli(["explore", str(resolve_config("paper_planar3")), "-o",
                   str(tmp_path / "x")]), BAD, "is a robot configuration, not an exploration spec")
    assert not (tmp_path / "x").exists()


def test_a_urdf_named_like_its_own_srdf_is_refused(cli, tmp_path):
    _one_line(cli(["build", "-o", str(tmp_path / "robot.srdf")]), BAD,
              "the URDF's SRDF is written beside it as robot.srdf")
    assert list(tmp_path.iterdir()) == []
