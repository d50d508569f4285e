"""``mrr-config build`` and ``mrr-config modules`` through the real entry points.

Every bad input of the issue is written into a temporary folder from a valid built-in
configuration and run both through ``main(argv)`` and the installed console script. Each must give
exactly one line on stderr naming the file, the field path, the bad value and what is allowed;
exit code 2; no traceback; nothing on stdout; and with ``-o`` no output file, an existing one left
byte for byte as it was.
"""

from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml
from conftest import REPO, Run, mrr_config_exe, robot_data, run_script, write_yaml

from mrr_toolkit.catalog import load_catalog
from mrr_toolkit.resources import catalog_path

EXIT_BAD_INPUT = 2


# ------------------------------------------------------------------------------ good input
def test_build_without_argument_prints_the_paper_robot(cli):
    result = cli(["build"])
    assert result.code == 0
    assert result.err == ""
    assert result.out.startswith('<?xml version="1.0"?>\n')
    assert '<robot name="paper_planar3">' in result.out
    for j in ("j1", "j2", "j3"):
        assert f'<joint name="{j}" type="revolute">' in result.out


def test_build_to_file_writes_the_same_bytes_as_stdout(cli, tmp_path):
    out = tmp_path / "robot.urdf"
    to_file = cli(["build", "spatial_arm6", "-o", str(out)])
    assert to_file.code == 0 and to_file.out == "" and to_file.err == ""
    to_stdout = cli(["build", "spatial_arm6"])
    assert out.read_bytes() == to_stdout.out.encode("utf-8")
    # the SRDF (MoveIt's adjacent-pair exclusions) beside it, and no temporary left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot.srdf", "robot.urdf"]


def test_build_is_byte_identical_across_processes(tmp_path, cli):
    config = str(REPO / "urdf" / "robots" / "spatial_arm7.yaml")
    first = run_script(["build", config, "-o", str(tmp_path / "a.urdf")], cwd=tmp_path)
    second = run_script(["build", config], cwd=tmp_path)
    assert first.code == second.code == 0, first.err + second.err
    in_process = cli(["build", config])
    assert (tmp_path / "a.urdf").read_bytes() == second.out.encode("utf-8") \
        == in_process.out.encode("utf-8")


def test_build_by_name_and_by_path_agree(cli):
    by_name = cli(["build", "spatial_arm6"])
    by_path = cli(["build", str(REPO / "urdf" / "robots" / "spatial_arm6.yaml")])
    assert by_name.code == by_path.code == 0
    assert by_name.out == by_path.out


def test_modules_lists_every_catalog_type(cli):
    result = cli(["modules"])
    assert result.code == 0 and result.err == ""
    catalog = load_catalog()
    assert len(catalog.names()) >= 10
    first_column = [line.split()[0] for line in result.out.splitlines()[1:]]
    assert first_column == catalog.names()
    rows = {line.split()[0]: line.split() for line in result.out.splitlines()[1:]}
    # Table 1's M_i = I_m gamma (kg m^2) is in the table
    assert [rows[f"paper_joint_{i}"][5] for i in (1, 2, 3)] == ["40", "20", "10"]


def test_modules_through_the_console_script():
    result = run_script(["modules"])
    assert result.code == 0, result.err
    for name in load_catalog().names():
        assert re.search(rf"^{name}\s", result.out, re.MULTILINE), name


def test_help_works_and_imports_no_heavy_library():
    code = (
        "import sys\n"
        "import mrr_config\n"
        "try:\n"
        "    mrr_config.main(['--help'])\n"
        "except SystemExit as exc:\n"
        "    code = exc.code\n"
        "else:\n"
        "    code = 'no exit'\n"
        "heavy = sorted(m for m in ('pinocchio', 'xacro', 'yourdfpy', 'meshcat', 'matplotlib')\n"
        "               if m in sys.modules)\n"
        "print(code, heavy)\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    last = proc.stdout.strip().splitlines()[-1]
    assert last == "0 []", last
    assert "build" in proc.stdout and "modules" in proc.stdout


def test_help_through_the_console_script():
    result = run_script(["--help"])
    assert result.code == 0 and result.err == ""
    assert "mrr-config" in result.out and "build" in result.out
    build = run_script(["build", "--help"])
    assert build.code == 0 and "-o" in build.out


# ------------------------------------------------------------------------------- bad input
@dataclass(frozen=True)
class Bad:
    """A bad configuration: how to make it and what its error must say.

    ``field`` None: an error about the whole file (missing, empty, not YAML), the line reads
    ``<file>: <reason>``; ``value`` and ``allowed`` are fragments the line must hold.
    """

    name: str
    make: object  # (tmp_path) -> path of the bad config
    field: str | None
    value: str
    allowed: str


def _from(robot: str, change) -> object:
    def make(tmp_path: Path) -> Path:
        data = robot_data(robot)
        change(data)
        return write_yaml(tmp_path / "bad.yaml", data)
    return make


def _text(text: str) -> object:
    def make(tmp_path: Path) -> Path:
        path = tmp_path / "bad.yaml"
        path.write_text(text, encoding="utf-8")
        return path
    return make


def _override(index: int, overrides: dict):
    def change(d):
        d["modules"][index]["overrides"] = overrides
    return change


def _set(*keys_and_value):
    *keys, value = keys_and_value

    def change(d):
        node = d
        for k in keys[:-1]:
            node = node[k]
        node[keys[-1]] = value
    return change


def _missing(tmp_path: Path) -> Path:
    return tmp_path / "no_such_robot.yaml"


BAD = [
    Bad("file missing", _missing, None, "no such file", "built-in robots: paper_planar3"),
    Bad("empty file", _text(""), None, "is empty", "expected a YAML mapping"),
    Bad("blank file", _text("\n   \n"), None, "is empty", "expected a YAML mapping"),
    Bad("yaml syntax error", _text("name: x\nmodules: [\n  - type: a\n"), None,
        "YAML syntax error", "line 3"),
    Bad("yaml duplicate key", _text("name: a\nname: b\nmodules: []\n"), None,
        "duplicate key 'name'", "line 2"),
    Bad("top level not a mapping", _text("- 1\n- 2\n"), None, "top level is a list",
        "expected a mapping"),
    Bad("unknown top-level field", _from("paper_planar3", _set("gravty", [0, 0, -9.81])),
        "gravty", "[0, 0, -9.81]", "unknown field; known fields here: description, gravity"),
    # the scenario is not in the URDF, but a mistake in it is the file's: named by build too
    Bad("unknown scenario field", _from("paper_planar3", _set("scenario", "duraton", 5)),
        "scenario.duraton", "5", "unknown field; known fields here: duration, friction"),
    Bad("unknown module field", _from("spatial_arm6", _set("modules", 3, "mout", {})),
        "modules[3].mout", "{}", "unknown field; known fields here: id, mount, overrides, type"),
    Bad("unknown field in a mount", _from("spatial_arm6",
                                          _set("modules", 3, "mount", "ryp", [0, 0, 0])),
        "modules[3].mount.ryp", "[0, 0, 0]", "unknown field"),
    Bad("wrong type", _from("spatial_arm6", _set("modules", 3, "mount", "rpy", "flat")),
        "modules[3].mount.rpy", "'flat'", "expected a list of 3 numbers [rad]"),
    Bad("wrong length", _from("spatial_arm6", _set("modules", 3, "mount", "rpy", [0, 1])),
        "modules[3].mount.rpy", "[0, 1]", "expected a list of 3 numbers [rad]"),
    Bad("wrong type of an override", _from("paper_planar3", _override(2, {"gear_ratio": "high"})),
        "modules[2].overrides.gear_ratio", "'high'", "expected a number"),
    Bad("missing required field", _from("paper_planar3",
                                         lambda d: d["modules"][2].pop("type")),
        "modules[2].type", "None", "required field is missing"),
    Bad("missing robot name", _from("paper_planar3", lambda d: d.pop("name")),
        "name", "None", "required field is missing"),
    Bad("unknown module type", _from("paper_planar3", _set("modules", 2, "type", "paper_joint_9")),
        "modules[2].type", "'paper_joint_9'", "unknown module type; the catalog has: act_large"),
    Bad("override of a parameter the module lacks",
        _from("paper_planar3", _override(2, {"gear_ration": 50})),
        "modules[2].overrides.gear_ration", "50", "the module has no such parameter"),
    Bad("nested override of a parameter the module lacks",
        _from("paper_planar3", _override(2, {"rotor": {"inertiaa": 0.3}})),
        "modules[2].overrides.rotor.inertiaa", "0.3", "the module has no such parameter"),
    Bad("duplicate module ids", _from("paper_planar3", _set("modules", 3, "id", "j2")),
        "modules[3].id", "'j2'", "duplicate module id: modules[2] has it already"),
    Bad("empty module list", _from("paper_planar3", _set("modules", [])),
        "modules", "[]", "the module list is empty"),
    Bad("first module not a base", _from("paper_planar3", lambda d: d["modules"].pop(0)),
        "modules[0].type", "'paper_joint_1'", "the first module must be a base"),
    Bad("zero mass", _from("paper_planar3", _override(2, {"link": {"mass": 0}})),
        "modules[2].overrides.link.mass", "0", "must be > 0 [kg]"),
    Bad("negative mass", _from("spatial_arm6", _override(4, {"link": {"mass": -2.0}})),
        "modules[4].overrides.link.mass", "-2.0", "must be > 0 [kg]"),
    Bad("inertia not positive definite",
        _from("paper_planar3", _override(2, {"link": {"inertia": {
            "ixx": 1.0, "iyy": 1.0, "izz": 1.0, "ixy": 2.0}}})),
        "modules[2].overrides.link.inertia", "'ixy': 2.0", "not positive definite"),
    Bad("inertia violating the triangle inequality",
        _from("paper_planar3", _override(2, {"link": {"inertia": {
            "ixx": 0.1, "iyy": 0.1, "izz": 1.0}}})),
        "modules[2].overrides.link.inertia", "'izz': 1.0", "violates the triangle inequality"),
    Bad("rotor inertia violating the triangle inequality",
        _from("paper_planar3", _override(2, {"rotor": {"inertia_transverse": 0.01}})),
        "modules[2].overrides.rotor.inertia_transverse", "0.01",
        "violates the triangle inequality"),
    Bad("rotor inertia against the catalog's transverse inertia",
        _from("paper_planar3", _override(2, {"rotor": {"inertia": 10.0}})),
        "modules[2].overrides.rotor.inertia", "10.0", "violates the triangle inequality"),
    Bad("gear ratio below 1", _from("paper_planar3", _override(2, {"gear_ratio": 0.5})),
        "modules[2].overrides.gear_ratio", "0.5", "must be >= 1"),
    Bad("zero rotor axis", _from("spatial_arm6", _override(4, {"rotor": {"axis": [0, 0, 0]}})),
        "modules[4].overrides.rotor.axis", "[0.0, 0.0, 0.0]", "must be a non-zero vector"),
    Bad("inverted joint limits",
        _from("paper_planar3", _override(2, {"joint": {"lower": 1.0, "upper": -1.0}})),
        "modules[2].overrides.joint.lower", "1.0", "lower = 1 must be < upper = -1"),
    Bad("upper limit below the catalog's lower limit",
        _from("paper_planar3", _override(2, {"joint": {"upper": -5.0}})),
        "modules[2].overrides.joint.upper", "-5.0", "must be < upper = -5"),
    Bad("inverted friction range",
        _from("paper_planar3", _override(3, {"friction": {"range": {"f_c": [4.2, 2.8]}}})),
        "modules[3].overrides.friction.range.f_c", "[4.2, 2.8]", "inverted range"),
    Bad("mount on the base",
        _from("paper_planar3", _set("modules", 0, "mount", {"xyz": [0, 0, 1]})),
        "modules[0].mount", "{'xyz': [0, 0, 1]}", "a base is not mounted on anything"),
    Bad("id that clashes with a URDF link name",
        _from("paper_planar3",
              lambda d: d["modules"].insert(3, {"type": "link_tube_300", "id": "j2_link"})),
        "modules[3].id", "'j2_link'", "reserved for the URDF's own names"),
    Bad("negative payload mass", _from("spatial_arm6", _set("payload", "mass", -0.5)),
        "payload.mass", "-0.5", "must be >= 0 [kg]"),
]


def _check_line(err: str, path: Path, case: Bad) -> None:
    """Exactly one line: ``mrr-config build: error: <file>: <field> = <value>: <allowed>``."""
    assert "Traceback" not in err
    assert err.endswith("\n") and err.count("\n") == 1, err
    line = err.rstrip("\n")
    prefix = f"mrr-config build: error: {path}: "
    assert line.startswith(prefix), line
    rest = line[len(prefix):]
    if case.field is None:
        assert case.value in rest and case.allowed in rest, line
        return
    assert rest.startswith(f"{case.field} = "), line
    at = rest.find(case.value, len(case.field) + 3)
    assert at >= 0, line
    assert f": {case.allowed}" in rest[at + len(case.value):] or \
        case.allowed in rest[at + len(case.value):].partition(": ")[2], line


@pytest.mark.parametrize("case", BAD, ids=[c.name for c in BAD])
def test_bad_input_in_process(cli, tmp_path, case):
    path = case.make(tmp_path)
    work = tmp_path / "out"
    work.mkdir()

    result = cli(["build", str(path)])
    assert result.code == EXIT_BAD_INPUT
    assert result.out == ""
    _check_line(result.err, path, case)

    new = work / "new.urdf"
    result = cli(["build", str(path), "-o", str(new)])
    assert result.code == EXIT_BAD_INPUT
    _check_line(result.err, path, case)
    assert list(work.iterdir()) == []  # no output file, no temporary file

    old = work / "old.urdf"
    old.write_bytes(b"<robot name='previous'/>\n")
    before = old.stat()
    result = cli(["build", str(path), "-o", str(old)])
    assert result.code == EXIT_BAD_INPUT
    _check_line(result.err, path, case)
    assert old.read_bytes() == b"<robot name='previous'/>\n"
    assert old.stat().st_mtime_ns == before.st_mtime_ns
    assert [p.name for p in work.iterdir()] == ["old.urdf"]


@pytest.fixture(scope="module")
def script_runs(tmp_path_factory):
    """Every bad case run once through the console script, all processes started together (each
    costs a Python start-up; running them side by side keeps the suite fast). Each case gets its
    own folder holding the config and an existing ``old.urdf``; returns name -> (folder, path,
    Run)."""
    started = {}
    for i, case in enumerate(BAD):
        folder = tmp_path_factory.mktemp(f"script{i}")
        path = case.make(folder)
        (folder / "old.urdf").write_bytes(b"previous")
        proc = subprocess.Popen([mrr_config_exe(), "build", str(path), "-o",
                                 str(folder / "old.urdf")], cwd=folder, stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True)
        started[case.name] = (folder, path, proc)
    runs = {}
    for name, (folder, path, proc) in started.items():
        out, err = proc.communicate(timeout=120)
        runs[name] = (folder, path, Run(proc.returncode, out, err))
    return runs


@pytest.mark.parametrize("case", BAD, ids=[c.name for c in BAD])
def test_bad_input_through_the_console_script(script_runs, case):
    folder, path, result = script_runs[case.name]
    assert result.code == EXIT_BAD_INPUT
    assert result.out == ""
    _check_line(result.err, path, case)
    assert (folder / "old.urdf").read_bytes() == b"previous"
    expected = {"old.urdf"} | ({path.name} if path.exists() else set())
    assert {p.name for p in folder.iterdir()} == expected


def test_the_valid_base_configs_do_build(cli, tmp_path):
    """The bad configs above differ from these in one place only; these build."""
    for robot in ("paper_planar3", "spatial_arm6"):
        path = write_yaml(tmp_path / f"{robot}.yaml", robot_data(robot))
        result = cli(["build", str(path)])
        assert result.code == 0, result.err


# -------------------------------------------------------------------------------- catalogs
def _bad_catalog(tmp_path: Path, change) -> Path:
    data = yaml.safe_load(catalog_path().read_text(encoding="utf-8"))
    change(data)
    return write_yaml(tmp_path / "catalog.yaml", data)


BAD_CATALOG = [
    ("negative mass", lambda d: d["modules"]["paper_joint_2"]["link"].__setitem__("mass", -5.0),
     "modules.paper_joint_2.link.mass", "-5.0", "must be > 0"),
    ("typo in a datasheet", lambda d: d["modules"]["act_small"]["rotor"].__setitem__("inertai", 1),
     "modules.act_small.rotor.inertai", "1", "unknown field"),
    ("gear below 1", lambda d: d["modules"]["act_large"].__setitem__("gear_ratio", 0.9),
     "modules.act_large.gear_ratio", "0.9", "must be >= 1"),
    ("zero joint axis", lambda d: d["modules"]["act_medium"]["joint"].__setitem__("axis",
                                                                               [0, 0, 0]),
     "modules.act_medium.joint.axis", "[0.0, 0.0, 0.0]", "non-zero vector"),
    ("triangle inequality", lambda d: d["modules"]["gripper"].__setitem__(
        "inertia", {"ixx": 0.001, "iyy": 0.001, "izz": 0.01}),
     "modules.gripper.inertia", "'izz': 0.01", "triangle inequality"),
    ("unknown kind", lambda d: d["modules"]["gripper"].__setitem__("kind", "hand"),
     "modules.gripper.kind", "'hand'", "expected one of base, joint, link, tool"),
]


@pytest.mark.parametrize("change, field, value, allowed", [c[1:] for c in BAD_CATALOG],
                         ids=[c[0] for c in BAD_CATALOG])
def test_bad_catalog_blames_the_catalog(cli, tmp_path, change, field, value, allowed):
    catalog = _bad_catalog(tmp_path, change)
    out = tmp_path / "robot.urdf"
    for argv in (["build", "--catalog", str(catalog), "-o", str(out)],
                 ["modules", "--catalog", str(catalog)]):
        result = cli(argv)
        assert result.code == EXIT_BAD_INPUT
        assert result.out == ""
        assert result.err.count("\n") == 1 and "Traceback" not in result.err
        line = result.err.rstrip("\n")
        assert line == line.strip()
        _, _, rest = line.partition(f"error: {catalog}: ")
        assert rest.startswith(f"{field} = "), line
        assert value in rest and allowed in rest, line
    assert not out.exists()


def test_bad_override_blames_the_config_even_with_another_catalog(cli, tmp_path):
    catalog = _bad_catalog(tmp_path, lambda d: None)  # a valid copy of the catalog
    data = robot_data("paper_planar3")
    data["modules"][1]["overrides"] = {"rotor": {"inertia_transverse": 0.1}}  # < 0.4 / 2
    config = write_yaml(tmp_path / "robot.yaml", data)
    result = cli(["build", str(config), "--catalog", str(catalog)])
    assert result.code == EXIT_BAD_INPUT
    assert f"error: {config}: modules[1].overrides.rotor.inertia_transverse = 0.1: " in result.err
    assert str(catalog) not in result.err


def test_missing_catalog_through_the_console_script(tmp_path):
    result = run_script(["build", "--catalog", str(tmp_path / "none.yaml")], cwd=tmp_path)
    assert result.code == EXIT_BAD_INPUT and result.out == ""
    assert result.err == f"mrr-config build: error: {tmp_path / 'none.yaml'}: no such file\n"


# --------------------------------------------------------------------------- bad -o target
def test_output_into_a_missing_folder(cli, tmp_path):
    result = cli(["build", "-o", str(tmp_path / "nowhere" / "robot.urdf")])
    assert result.code == EXIT_BAD_INPUT and result.out == ""
    assert result.err.count("\n") == 1 and "does not exist" in result.err
    assert not (tmp_path / "nowhere").exists()


def test_output_onto_a_folder(cli, tmp_path):
    result = cli(["build", "-o", str(tmp_path)])
    assert result.code == EXIT_BAD_INPUT and result.out == ""
    assert result.err.count("\n") == 1 and "is a directory" in result.err
    assert list(tmp_path.iterdir()) == []
