"""Shared fixtures: the repository's robot configurations, the CLI entry points, built URDFs.

Two ways into the program are used on purpose: ``main(argv)`` in-process (fast, with capsys) and
the installed ``mrr-config`` console script in a subprocess (the real thing a user runs: its
stderr, its exit code, no traceback).
"""

from __future__ import annotations

import copy
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parent.parent
ROBOTS = REPO / "urdf" / "robots"


@dataclass(frozen=True)
class Run:
    """The outcome of one run of ``mrr-config``."""

    code: int
    out: str
    err: str


def robot_data(name: str) -> dict:
    """A fresh, mutable copy of the built-in robot configuration ``name`` as plain YAML data."""
    return copy.deepcopy(yaml.safe_load((ROBOTS / f"{name}.yaml").read_text(encoding="utf-8")))


def write_yaml(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def mrr_config_exe() -> str:
    """The ``mrr-config`` console script of the interpreter running the tests."""
    name = "mrr-config.exe" if os.name == "nt" else "mrr-config"
    candidate = Path(sys.executable).parent / name
    if candidate.is_file():
        return str(candidate)
    found = shutil.which("mrr-config")
    if found is None:
        pytest.fail("the mrr-config console script is not installed next to the test interpreter")
    return found


def run_script(args: list[str], cwd: Path | None = None, timeout: float = 60) -> Run:
    """Run the installed ``mrr-config`` with ``args`` in a subprocess."""
    proc = subprocess.run([mrr_config_exe(), *args], capture_output=True, text=True, cwd=cwd,
                          timeout=timeout)
    return Run(proc.returncode, proc.stdout, proc.stderr)


@pytest.fixture
def cli(capsys):
    """Call ``mrr_config.main(argv)`` in-process; returns a :class:`Run`."""
    from mrr_config import main

    def call(argv: list[str]) -> Run:
        capsys.readouterr()  # drop anything printed before
        code = main(argv)
        captured = capsys.readouterr()
        return Run(code, captured.out, captured.err)

    return call


@pytest.fixture(scope="session")
def built_urdf(tmp_path_factory):
    """``built_urdf(name)``: path of the URDF of built-in robot ``name``, built once per session
    through the library's build command."""
    from mrr_toolkit.commands import build_command

    folder = tmp_path_factory.mktemp("urdf")
    cache: dict[str, Path] = {}

    def get(name: str) -> Path:
        if name not in cache:
            path = folder / f"{name}.urdf"
            build_command(name, None, str(path))
            cache[name] = path
        return cache[name]

    return get
