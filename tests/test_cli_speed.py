"""A conventional, fast command line: --help loads no numerics, -V, --quiet."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from mrr_config import build_parser, main

HEAVY = ("numpy", "numba", "pinocchio", "matplotlib", "scipy", "meshcat", "yaml")
COMMANDS = sorted(build_parser()._subparsers._group_actions[0].choices)


@pytest.mark.parametrize("argv", [["--help"], *[[c, "--help"] for c in COMMANDS]],
                         ids=lambda a: " ".join(a))
def test_help_imports_no_numerics(argv):
    code = ("import sys, mrr_config\n"
            "try:\n    mrr_config.main(sys.argv[1:])\nexcept SystemExit as exc:\n"
            "    assert exc.code == 0, exc.code\n"
            f"print(sorted(m for m in {HEAVY!r} if m in sys.modules))")
    proc = subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.strip().splitlines()
    assert lines[0].startswith("usage: mrr-config") and lines[-1] == "[]", proc.stdout[-300:]


def test_every_command_is_listed_and_takes_quiet_before_or_after_it():
    assert {"build", "bounds", "verify", "report", "view", "export", "modules",
            "robots"} <= set(COMMANDS)
    commands = build_parser()._subparsers._group_actions[0].choices
    for name, sub in commands.items():
        assert any("--quiet" in a.option_strings for a in sub._actions), name
    assert build_parser().parse_args(["-q", "robots"]).quiet is True
    assert build_parser().parse_args(["robots", "--quiet"]).quiet is True
    assert build_parser().parse_args(["robots"]).quiet is False


@pytest.mark.parametrize("flag", ["-V", "--version"])
def test_version(flag, capsys):
    from mrr_toolkit import __version__

    assert main([flag]) == 0
    assert capsys.readouterr().out == f"mrr-config {__version__}\n"


def test_quiet_bounds_prints_nothing_and_keeps_the_exit_code(capsys):
    assert main(["-q", "bounds", "--duration", "0.3"]) == 0
    assert capsys.readouterr() == ("", "")


def test_quiet_verify_writes_only_its_json(capsys):
    assert main(["verify", "--quiet", "--duration", "0.3", "--json", "-"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert json.loads(out)["verdict"] == "pass"
    assert main(["verify", "--duration", "0.3", "--json", "-"]) == 0
    assert "verdict: PASS" in capsys.readouterr().err  # without --quiet the table is there


def test_verify_samples_bar_moves_to_the_end_on_a_terminal_only(monkeypatch, capsys):
    argv = ["verify", "--duration", "0.3", "--samples", "2"]
    assert main(argv) == 0
    assert capsys.readouterr().err == ""  # not a terminal: no bar
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert "3.0/3 runs" in err and "100%" in err
    assert main([*argv, "--quiet"]) == 0
    assert capsys.readouterr() == ("", "")
