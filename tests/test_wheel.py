"""A wheel built from the repository, installed in a fresh venv, builds the default robot when run
from another folder, and finds its templates inside its own installation.

How the fresh venv gets its dependencies, and why: downloading Pinocchio and friends would make the
test slow and dependent on the network, and ``--system-site-packages`` would also show it the
editable install of this repository, which is what the test must not see. So the venv is created
empty (no pip either, which saves seconds), the wheel is installed into it with ``--no-deps`` by
the running pip (``pip --python``), and one ``.pth`` file makes the running environment's
site-packages importable *after* the venv's own, replaying that environment's ``.pth`` files (such
as the one that puts Pinocchio's ``cmeel.prefix`` on the path) except the editable install's.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest
from conftest import REPO

pytestmark = pytest.mark.slow


def _run(args, **kwargs) -> subprocess.CompletedProcess:
    proc = subprocess.run(args, capture_output=True, text=True, timeout=300, **kwargs)
    assert proc.returncode == 0, f"{args}\n{proc.stdout}\n{proc.stderr}"
    return proc


def _is_editable_hook(pth: Path) -> bool:
    """A .pth file of an editable install: by name, or because it points into this repository."""
    if "editable" in pth.name.lower():
        return True
    text = pth.read_text(encoding="utf-8", errors="replace")
    return str(REPO) in text


def _dependency_pth() -> str:
    """Lines of a .pth file that make the running environment's packages importable."""
    lines, seen = [], set()
    for key in ("purelib", "platlib"):
        site = Path(sysconfig.get_paths()[key])
        if site in seen or not site.is_dir():
            continue
        seen.add(site)
        lines.append(str(site))
        for pth in sorted(site.glob("*.pth")):
            if not _is_editable_hook(pth):
                lines += [line for line in pth.read_text(encoding="utf-8").splitlines()
                          if line.strip() and not line.startswith("#")]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(venv python, venv mrr-config, site-packages) of a fresh venv holding only the wheel."""
    root = tmp_path_factory.mktemp("wheel")
    dist = root / "dist"
    if importlib.util.find_spec("hatchling") is not None:  # offline, with the installed backend
        isolation = ["--no-build-isolation", "--no-index"]
    else:  # pip fetches the build backend into an isolated build environment
        isolation = []
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", *isolation, "--wheel-dir", str(dist),
          str(REPO)])
    (wheel,) = dist.glob("mrr_toolkit-*.whl")

    venv = root / "venv"
    _run([sys.executable, "-m", "venv", "--without-pip", str(venv)])
    bindir = venv / ("Scripts" if os.name == "nt" else "bin")
    python = bindir / ("python.exe" if os.name == "nt" else "python")
    _run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps",
          "--no-index", "--no-compile", str(wheel)])
    site = Path(_run([str(python), "-c", "import sysconfig; print(sysconfig.get_paths()"
                                          "['purelib'])"]).stdout.strip())
    (site / "zz_test_dependencies.pth").write_text(_dependency_pth(), encoding="utf-8")
    exe = bindir / ("mrr-config.exe" if os.name == "nt" else "mrr-config")
    assert exe.is_file()
    return python, exe, site


def test_wheel_holds_the_templates(installed):
    _, _, site = installed
    for rel in ("mrr_toolkit/urdf/catalog.yaml", "mrr_toolkit/urdf/robots/paper_planar3.yaml",
                "mrr_toolkit/urdf/modules/joint_module.urdf.xacro", "mrr_config.py"):
        assert (site / rel).is_file(), rel


def test_installed_package_is_the_wheel_not_the_repository(installed, tmp_path):
    python, _, site = installed
    code = ("import sys, mrr_toolkit, mrr_config\n"
            "from mrr_toolkit.resources import urdf_dir\n"
            "print(mrr_toolkit.__file__); print(mrr_config.__file__); print(urdf_dir())\n"
            f"print(any(p.rstrip('/') in ({str(REPO)!r}, {str(REPO / 'cli')!r}) "
            "for p in sys.path))\n")
    lines = _run([str(python), "-c", code], cwd=tmp_path).stdout.splitlines()
    package, script, templates, repo_on_path = lines
    for p in (package, script, templates):
        assert Path(p).resolve().is_relative_to(site.resolve()), p
    assert Path(templates).resolve() == (site / "mrr_toolkit" / "urdf").resolve()
    assert repo_on_path == "False"


def test_wheel_builds_the_default_robot_from_another_folder(installed, tmp_path):
    pin = pytest.importorskip("pinocchio")
    _, exe, _ = installed
    proc = _run([str(exe), "build", "-o", "robot.urdf"], cwd=tmp_path)
    assert proc.stdout == "" and proc.stderr == ""
    path = tmp_path / "robot.urdf"
    model = pin.buildModelFromUrdf(str(path), mimic=True)
    assert (model.nq, model.nv) == (3, 3)
    # the same bytes as the development install gives
    from mrr_toolkit.commands import build_command

    assert path.read_text(encoding="utf-8") == build_command(None, None, None)
    # and a bad input still gives exit code 2 and one line
    bad = subprocess.run([str(exe), "build", "nothing.yaml"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=60)
    assert bad.returncode == 2 and bad.stderr.count("\n") == 1
