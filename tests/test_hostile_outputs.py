"""Hostile inputs found by a second review: outputs that were replaced, lost or half-written,
inputs that were believed unchecked, URDF edits that went unnoticed."""

from __future__ import annotations

import hashlib
import sys
import os
from pathlib import Path

import pytest

from conftest import robot_data, write_yaml


def _digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _one_line(run, *needles):
    assert run.code == 2, (run.out, run.err)
    lines = run.err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.err, run.err
    for n in needles:
        assert n in lines[0], lines[0]


def test_a_failing_device_output_replaces_no_file(cli, tmp_path):
    """--save to a full device fails; the JSON written beside it must not have replaced the
    old one (devices are written first, before any rename)."""
    old = tmp_path / "pre.json"
    old.write_text("old\n")
    if not Path("/dev/full").exists():
        pytest.skip("no /dev/full on this system")
    _one_line(cli(["verify", "--duration", "0.2", "--json", str(old), "--save", "/dev/full"]),
              "/dev/full", "no space")
    assert old.read_text() == "old\n"


def test_a_fifo_in_the_report_folder_is_not_replaced(cli, tmp_path):
    out = tmp_path / "r"
    out.mkdir()
    os.mkfifo(out / "report.json")
    _one_line(cli(["report", "-o", str(out), "--duration", "0.2"]), "report.json",
              "not a regular file")
    assert (out / "report.json").is_fifo()
    assert sorted(p.name for p in out.iterdir()) == ["report.json"]  # nothing else written


def test_a_symlink_in_the_report_folder_is_written_through(cli, tmp_path):
    target = tmp_path / "elsewhere.md"
    target.write_text("# Bound report: an older one\n")
    out = tmp_path / "r"
    out.mkdir()
    (out / "report.md").symlink_to(target)
    assert cli(["report", "-o", str(out), "--duration", "0.2"]).code == 0
    assert (out / "report.md").is_symlink()
    assert target.read_text().startswith("# Bound report: paper_planar3")


@pytest.mark.parametrize("name, text", [
    ("report.md", "my notes\n"), ("view.html", "<html>"), ("report.json", '{"mine": 1}\n'),
    ("figures/tracking.svg", "<svg/>"),
    ("report.md", 'My notes.\nA report starts with "# Bound report:".\n'),  # quoted, not at 0
    ("report.json", '{"mine": {"report_version": 1}}\n'),
    ("figures/tracking.svg", '<svg>\n <g id="figure_1">\n </g>\n</svg>\n'),  # a user's plot
])
def test_a_users_file_of_a_report_name_is_refused_not_replaced(cli, tmp_path, name, text):
    """A file in the report folder that a report did not write (its first bytes say so: a
    signature quoted further in is not one) is never replaced: the command refuses in one
    line, before any work, and writes nothing, not even a temporary beside the folder."""
    out = tmp_path / "r"
    (out / "figures").mkdir(parents=True)
    (out / name).write_text(text)
    for args in (["verify", "--duration", "0.2", "--report", str(out)],
                 ["report", "-o", str(out), "--duration", "0.2"]):
        _one_line(cli(args), name, "was not written by mrr-config")
        assert (out / name).read_text() == text
        assert sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()) == [name]
        assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_two_outputs_that_are_hard_links_of_one_file_are_refused(cli, tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.npz"
    a.write_text("x\n")
    os.link(a, b)
    _one_line(cli(["verify", "--duration", "0.2", "--json", str(a), "--save", str(b)]),
              "same file")
    assert a.read_text() == "x\n"


@pytest.mark.parametrize("path", ["newdir/", "a" * 300 + ".urdf"])
def test_an_output_path_that_cannot_be_a_file_name_is_refused(cli, tmp_path, path):
    _one_line(cli(["build", "-o", f"{tmp_path}{os.sep}{path}"]), "-o")
    assert list(tmp_path.iterdir()) == []


def test_no_command_may_overwrite_the_toolkits_own_files(cli):
    from mrr_toolkit.resources import catalog_path

    catalog = catalog_path()
    before = _digest(catalog)
    _one_line(cli(["export", "--format", "mjcf", "-o", str(catalog)]), "also an input")
    _one_line(cli(["build", "-o", str(catalog)]), "also an input")
    assert _digest(catalog) == before


@pytest.mark.parametrize("options, needle", [
    (["--duration", "1e-9"], "shorter than one control period"),
    (["--sensor-resolution", "1e6"], "coarser than the smallest sensor full scale"),
])
def test_runs_that_would_check_nothing_are_refused(cli, options, needle):
    _one_line(cli(["verify", *options]), needle)


@pytest.mark.parametrize("initial, needle", [({"q": [4.0, 0.0, 0.0]}, "outside joint j1"),
                                             ({"qd": [1000.0, 0.0, 0.0]}, "velocity limit")])
def test_an_impossible_initial_state_is_bad_input_not_a_failed_run(cli, tmp_path, initial,
                                                                   needle):
    data = robot_data("paper_planar3")
    data["scenario"]["initial"] = initial
    _one_line(cli(["verify", str(write_yaml(tmp_path / "c.yaml", data))]), needle)


def test_a_negative_start_delay_is_refused(cli, tmp_path):
    data = robot_data("paper_planar3")
    data["scenario"]["trajectory"] = {"type": "quintic", "start": 0, "goal": 1, "duration": 1,
                                      "delay": -5}
    _one_line(cli(["verify", str(write_yaml(tmp_path / "c.yaml", data))]), "delay")


def test_a_file_too_large_says_so(cli, tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("a" * 2_000_000)
    _one_line(cli(["build", str(big)]), "larger than")


@pytest.fixture(scope="module")
def built_urdf(tmp_path_factory):
    from mrr_config import main

    path = tmp_path_factory.mktemp("urdf") / "p3.urdf"
    assert main(["build", "-o", str(path)]) == 0
    return path.read_text()


@pytest.mark.parametrize("old, new, needle", [
    ("<mechanical_reduction>100.0</mechanical_reduction>",
     "<mechanical_reduction>50</mechanical_reduction>", "mechanical_reduction"),
    ('damping="120.0"', 'damping="9999"', "dynamics damping"),
    ("</robot>", '<?php system("id"); ?><![CDATA[ junk ]]></robot>', "URDF parser refuses"),
])
def test_an_edited_urdf_body_is_refused_in_one_line(cli, tmp_path, built_urdf, old, new, needle):
    assert old in built_urdf
    path = tmp_path / "edited.urdf"
    path.write_text(built_urdf.replace(old, new, 1))
    _one_line(cli(["bounds", str(path)]), needle)


def test_an_envelope_that_would_not_fit_in_memory_is_refused_before_allocating(cli):
    _one_line(cli(["verify", "--max-steps", "1000000000000", "--duration", "1e6", "--rate",
                   "1e6"]), "free memory")


def test_an_over_long_configuration_path_is_one_line(cli, tmp_path):
    _one_line(cli(["build", str(tmp_path / ("a" * 5000 + ".yaml"))]), "too long")


def test_build_leaves_an_srdf_it_did_not_write(cli, tmp_path):
    mine = tmp_path / "robot.srdf"
    mine.write_text("<robot name='hand-written'/>\n")
    r = cli(["build", "-o", str(tmp_path / "robot.urdf")])
    assert r.code == 0 and "left as it is" in r.err
    assert mine.read_text() == "<robot name='hand-written'/>\n"
    mine.unlink()  # once gone, the SRDF is written, and replaced by the next build
    assert cli(["build", "-o", str(tmp_path / "robot.urdf")]).code == 0
    assert "exported by mrr-toolkit" in mine.read_text()
    assert cli(["build", "-o", str(tmp_path / "robot.urdf")]).err == ""


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="needs Linux's /dev/full")
@pytest.mark.parametrize("options", [["--duration", "0.2"],
                                     ["--duration", "0.2", "--json", "-", "-q"]])
def test_standard_output_closed_or_full_is_one_line(options):
    """Standard output closed (`>&-`) or on a full device: one line naming it, exit 2."""
    import subprocess

    from conftest import mrr_config_exe

    for stdout in ("closed", "full"):
        if stdout == "closed":
            proc = subprocess.run([mrr_config_exe(), "bounds", *options], stdout=None,
                                  stderr=subprocess.PIPE, text=True, timeout=120,
                                  pass_fds=(), close_fds=True,
                                  preexec_fn=lambda: os.close(1))
        else:
            with open("/dev/full", "w") as full:
                proc = subprocess.run([mrr_config_exe(), "bounds", *options], stdout=full,
                                      stderr=subprocess.PIPE, text=True, timeout=120)
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2, proc.stderr
        assert len(lines) == 1 and "standard output" in lines[0], proc.stderr
        assert "internal error" not in proc.stderr


def test_quiet_with_standard_output_closed_runs_when_nothing_goes_there(tmp_path):
    """`-q` with standard output closed: a command that writes only its files runs (exit 0,
    the file written); one that was asked for data there still says it is closed."""
    import subprocess

    from conftest import mrr_config_exe

    out = tmp_path / "robot.urdf"
    for args, code in ((["-q", "build", "-o", str(out)], 0), (["-q", "build"], 2)):
        proc = subprocess.run([mrr_config_exe(), *args], stderr=subprocess.PIPE, text=True,
                              timeout=120, close_fds=True, preexec_fn=lambda: os.close(1))
        assert proc.returncode == code, proc.stderr
        if code:
            assert "standard output" in proc.stderr
            assert len(proc.stderr.strip().splitlines()) == 1
    assert out.read_text(encoding="utf-8").startswith("<?xml")


def test_an_interrupt_during_the_renames_waits_until_they_are_done():
    """A Ctrl-C that lands while the outputs are renamed into place is delivered after the last
    rename: the outputs are all old or all new, never a mix."""
    import signal
    import threading
    import time

    from mrr_toolkit.interrupts import signals_held

    busy = threading.Event()  # another thread of the process, as a progress bar's would be
    other = threading.Thread(target=busy.wait, args=(5.0,), daemon=True)
    other.start()
    done = []
    try:
        with pytest.raises(KeyboardInterrupt):
            with signals_held():
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.05)
                done.append("first rename")
                done.append("second rename")
    finally:
        busy.set()
    assert done == ["first rename", "second rename"]


def test_a_ctrl_c_during_the_viewers_imports_stops_the_viewer(tmp_path):
    """trimesh (which pinocchio.visualize imports) wraps its optional imports in ``except
    BaseException``: a Ctrl-C landing there became a stored exception and the viewer served on
    for ever. The import is now held: the interrupt stops the command, exit 130. The Ctrl-C is
    sent from inside that import, swallowed the way trimesh swallows it."""
    import signal
    import subprocess

    script = tmp_path / "interrupt_in_import.py"
    script.write_text(
        "import builtins, os, signal, sys\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "real = builtins.__import__\n"
        "def fake(name, *args, **kwargs):\n"
        "    if name == 'pinocchio.visualize':\n"
        "        try:\n"
        "            os.kill(os.getpid(), signal.SIGINT)\n"
        "        except BaseException:  # as trimesh's optional imports do\n"
        "            pass\n"
        "    return real(name, *args, **kwargs)\n"
        "builtins.__import__ = fake\n"
        "from mrr_config import main\n"
        "sys.exit(main(['view', '--no-open', '--port', '0']))\n", encoding="utf-8")
    try:
        proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                              timeout=60)
    except subprocess.TimeoutExpired:
        pytest.fail("the Ctrl-C was swallowed: the viewer kept serving")
    assert proc.returncode == 128 + signal.SIGINT, proc.stderr
    assert proc.stderr.strip().splitlines() == ["mrr-config view: interrupted"]
    assert "Traceback" not in proc.stderr


@pytest.mark.parametrize("kind", ["file", "in folder"])
def test_a_read_only_output_is_never_replaced(tmp_path, kind):
    """A file marked read-only (no write bit) is refused in one line, exit 2, and kept, also
    for root, whose access check would allow the write; in a report folder too."""
    from conftest import run_script

    if kind == "file":
        target = tmp_path / "robot.urdf"
        args = ["build", "paper_planar3", "-o", str(target)]
    else:
        (tmp_path / "rep").mkdir()
        target = tmp_path / "rep" / "report.md"
        args = ["report", "--duration", "0.2", "-o", str(tmp_path / "rep")]
    # an earlier report's (one the toolkit wrote: else refused as not its own, before this)
    text = "# Bound report: an earlier one\n" if kind != "file" else "the user's own\n"
    target.write_text(text, encoding="utf-8")
    target.chmod(0o444)
    try:
        r = run_script(args)
        assert r.code == 2, r.err
        assert "read-only" in r.err and len(r.err.strip().splitlines()) == 1
        assert target.read_text(encoding="utf-8") == text
        assert not [p for p in target.parent.iterdir() if p.name.startswith(".")]
    finally:
        target.chmod(0o644)


@pytest.mark.parametrize("kind", ["file", "folder", "subfolder"])
def test_nothing_is_written_into_a_read_only_folder(tmp_path, kind):
    """A folder without write bits (mode 555) refuses a new output in one line, exit 2, also
    for root, whose access check would allow it; nothing is left in it."""
    from conftest import run_script

    folder = tmp_path / "ro"
    folder.mkdir()
    if kind == "file":
        args = ["build", "paper_planar3", "-o", str(folder / "robot.urdf")]
    elif kind == "folder":
        args = ["report", "--duration", "0.2", "-o", str(folder / "rep")]
    else:  # the report's own figures folder, inside a writable report folder
        folder = tmp_path / "rep" / "figures"
        folder.mkdir(parents=True)
        args = ["report", "--duration", "0.2", "-o", str(tmp_path / "rep")]
    folder.chmod(0o555)
    try:
        r = run_script(args)
        assert r.code == 2, r.err
        assert "read-only" in r.err or "cannot write" in r.err, r.err
        assert len(r.err.strip().splitlines()) == 1
        assert list(folder.iterdir()) == []
    finally:
        folder.chmod(0o755)


def test_dev_stdout_redirected_to_a_file_is_refused_not_replaced(tmp_path):
    """`--json /dev/stdout >> log` resolves to the log itself: replacing it would lose what
    it held. Refused in one line naming '-'; the log keeps its content."""
    import subprocess

    from conftest import mrr_config_exe

    log = tmp_path / "log.txt"
    log.write_text("KEEP\n", encoding="utf-8")
    (tmp_path / "out").symlink_to("/dev/stdout")
    for spelling in ("/dev/stdout", "//dev/stdout", "/dev/./fd/1", "out"):  # any spelling
        with open(log, "a", encoding="utf-8") as out:
            proc = subprocess.run([mrr_config_exe(), "build", "-o", spelling], stdout=out,
                                  stderr=subprocess.PIPE, text=True, timeout=60, cwd=tmp_path)
        assert proc.returncode == 2, (spelling, proc.stderr)
        assert "give '-'" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
        assert log.read_text(encoding="utf-8") == "KEEP\n"
    # A stream has nothing beside it: no SRDF next to /dev/null.
    proc = subprocess.run([mrr_config_exe(), "build", "-o", "/dev/null"], timeout=60,
                          capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert not Path("/dev/null.srdf").exists()


def test_a_ctrl_c_after_the_command_ended_does_not_kill_the_teardown(tmp_path):
    """Run as the program, a Ctrl-C that comes once the outputs are in place (the
    interpreter's teardown takes up to half a second) leaves the exit code as the command set
    it: the process is not killed by the signal. Called with an argv (a test, an embedding
    program), main leaves the signal alone."""
    import subprocess

    out = tmp_path / "robot.urdf"
    script = tmp_path / "late.py"
    script.write_text(
        "import os, signal, sys, time\n"
        "from mrr_config import main\n"
        "handler = signal.getsignal(signal.SIGINT)\n"
        "main(['--version'])\n"
        "assert signal.getsignal(signal.SIGINT) is handler\n"
        f"sys.argv = ['mrr-config', 'build', 'paper_planar3', '-o', {str(out)!r}]\n"
        "code = main()\n"
        "os.kill(os.getpid(), signal.SIGINT)\n"
        "time.sleep(0.2)\n"
        "sys.exit(code)\n", encoding="utf-8")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 0, (proc.returncode, proc.stderr)
    assert out.read_text(encoding="utf-8").startswith("<?xml")


def test_a_ctrl_c_a_library_swallows_still_stops_the_command_and_writes_nothing(tmp_path):
    """llvmlite's callbacks (numba compiling on a cold cache) print and drop a
    KeyboardInterrupt, and the command ran on, wrote its outputs and exited 0. A Ctrl-C is now
    remembered as well as raised: the command stops with exit 130 and one line, nothing is
    written. The Ctrl-C is sent from inside the certificate and swallowed there."""
    import signal
    import subprocess

    out = tmp_path / "b.json"
    script = tmp_path / "swallow.py"
    script.write_text(
        "import os, signal, sys\n"
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "from mrr_toolkit import envelope\n"
        "real = envelope.EnvelopeProblem.certify\n"
        "def certify(self, loops, *args, **kwargs):\n"
        "    try:\n"
        "        os.kill(os.getpid(), signal.SIGINT)\n"
        "    except BaseException:  # as a ctypes callback does\n"
        "        pass\n"
        "    return real(self, loops, *args, **kwargs)\n"
        "envelope.EnvelopeProblem.certify = certify\n"
        "from mrr_config import main\n"
        f"sys.exit(main(['bounds', '--duration', '1', '--json', {str(out)!r}]))\n",
        encoding="utf-8")
    proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                          timeout=120)
    assert proc.returncode == 128 + signal.SIGINT, proc.stderr
    assert proc.stderr.strip().splitlines() == ["mrr-config bounds: interrupted"]
    assert not out.exists() and not list(tmp_path.glob(".*mrr-tmp"))


def test_a_file_made_read_only_while_the_command_runs_is_not_replaced(tmp_path):
    """The mode is checked again at the renames: a file the user marks read-only after the
    command declared it keeps its contents, and no other output of the command is put in
    place either (all old or all new)."""
    from mrr_toolkit.errors import OutputFileError
    from mrr_toolkit.files import Outputs

    a, b = tmp_path / "a.json", tmp_path / "b.json"
    a.write_text("old a\n", encoding="utf-8")
    b.write_text("old b\n", encoding="utf-8")
    with Outputs() as out:
        slot_a = out.file("--json", str(a), "JSON")
        slot_b = out.file("--save", str(b), "run file")
        b.chmod(0o444)  # while the command runs
        try:
            out.put(slot_a, "new a\n")
            out.put(slot_b, "new b\n")
            with pytest.raises(OutputFileError, match="read-only"):
                out.commit()
        finally:
            b.chmod(0o644)
    assert a.read_text(encoding="utf-8") == "old a\n"
    assert b.read_text(encoding="utf-8") == "old b\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.json", "b.json"]


def test_a_folder_merge_that_fails_midway_puts_every_member_back(tmp_path, monkeypatch):
    """A member that cannot be replaced (made immutable, the disk full) after others were: the
    members moved before it are put back as they were, contents and modes, and nothing is left
    behind. A replaced member keeps its permission bits."""
    from mrr_toolkit import files
    from mrr_toolkit.errors import OutputFileError

    folder = tmp_path / "rep"
    folder.mkdir()
    for name, mode in (("a.md", 0o600), ("b.md", 0o640), ("c.md", 0o644)):
        (folder / name).write_text(f"old {name}\n", encoding="utf-8")
        (folder / name).chmod(mode)
    real_replace = os.replace

    def failing(src, dst):
        if Path(dst).name == "c.md":
            raise PermissionError(1, "Operation not permitted")
        real_replace(src, dst)

    with files.Outputs() as out:
        slot = out.folder("-o", str(folder), "report",
                          owned={"a.md", "b.md", "c.md", "new.md", "figures/f.svg"})
        out.put(slot, {n: f"new {n}\n" for n in ("a.md", "b.md", "c.md", "new.md",
                                                  "figures/f.svg")})
        monkeypatch.setattr(files.os, "replace", failing)
        with pytest.raises(OutputFileError, match="cannot be written"):
            out.commit()
    monkeypatch.setattr(files.os, "replace", real_replace)
    assert sorted(p.name for p in folder.iterdir()) == ["a.md", "b.md", "c.md"]
    for name, mode in (("a.md", 0o600), ("b.md", 0o640), ("c.md", 0o644)):
        assert (folder / name).read_text(encoding="utf-8") == f"old {name}\n"
        assert (folder / name).stat().st_mode & 0o777 == mode
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]

    with files.Outputs() as out:  # and when it succeeds, the modes stay
        slot = out.folder("-o", str(folder), "report", owned={"a.md", "b.md", "new.md"})
        out.put(slot, {n: f"new {n}\n" for n in ("a.md", "b.md", "new.md")})
        out.commit()
    assert (folder / "a.md").read_text(encoding="utf-8") == "new a.md\n"
    assert (folder / "a.md").stat().st_mode & 0o777 == 0o600
    assert (folder / "b.md").stat().st_mode & 0o777 == 0o640
    assert (folder / "c.md").read_text(encoding="utf-8") == "old c.md\n"
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


def _folder_outputs(folder, names):
    from mrr_toolkit import files

    out = files.Outputs()
    slot = out.folder("-o", str(folder), "report", owned=set(names))
    return out, slot


def test_members_of_an_output_folder_that_are_one_file_are_refused(tmp_path):
    """Two members that are the same file (a symlink to the other, or both to one file) would
    have one report replace the other: refused in one line naming both, nothing written; so is
    a member linked into a folder that does not exist (no folder is made outside the output)."""
    from mrr_toolkit.errors import OutputFileError

    folder = tmp_path / "rep"
    folder.mkdir()
    (folder / "report.json").write_text("{}\n", encoding="utf-8")
    (folder / "report.md").symlink_to("report.json")
    with pytest.raises(OutputFileError, match="report.md and report.json in it are the same"):
        _folder_outputs(folder, ["report.md", "report.json"])
    (folder / "report.md").unlink()
    (folder / "report.md").symlink_to("../nowhere/deep/x.md")
    with pytest.raises(OutputFileError, match="symbolic link into a folder that does not exist"):
        _folder_outputs(folder, ["report.md", "report.json"])
    assert not (tmp_path / "nowhere").exists()
    assert (folder / "report.json").read_text(encoding="utf-8") == "{}\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # no temporaries either


def test_a_folder_member_and_another_output_that_would_be_one_file_are_refused(tmp_path):
    """A report member linked to where --json will write (not there yet): the two are one
    file, refused before any work, whichever is declared first."""
    from mrr_toolkit import files
    from mrr_toolkit.errors import OutputFileError

    folder = tmp_path / "rep"
    folder.mkdir()
    (folder / "report.json").symlink_to("../v.json")
    for first in ("file", "folder"):
        with files.Outputs() as out:
            with pytest.raises(OutputFileError, match="same file as the output of"):
                if first == "file":
                    out.file("--json", str(tmp_path / "v.json"), "verdict")
                    out.folder("--report", str(folder), "report", owned={"report.json"})
                else:
                    out.folder("--report", str(folder), "report", owned={"report.json"})
                    out.file("--json", str(tmp_path / "v.json"), "verdict")
    assert not (tmp_path / "v.json").exists()


def test_an_output_folder_on_another_file_system_is_merged(tmp_path):
    """The output folder is a mount point (a volume, a stick): its members are copied beside
    their destinations, then moved, so the report is written (once failed on a move across
    devices). Needs a tmpfs mount."""
    import subprocess

    from conftest import run_script

    mnt = tmp_path / "mnt"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=8m", "tmpfs", str(mnt)],
                      capture_output=True).returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root in a namespace that allows it)")
    try:
        for _ in range(2):  # into the empty mount point, then over its own report
            r = run_script(["report", "-q", "--duration", "0.2", "-o", str(mnt)])
            assert r.code == 0, r.err
        assert (mnt / "report.md").is_file() and (mnt / "figures").is_dir()
        assert not [p for p in mnt.rglob(".*")]
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)


def test_a_users_file_written_into_an_output_folder_while_the_command_ran_is_kept(tmp_path):
    """The test of who wrote a member runs again at the commit: a file a user put there
    meanwhile is refused in one line and kept, and nothing of the folder is replaced."""
    from mrr_toolkit.errors import OutputFileError
    from mrr_toolkit.files import Outputs
    from mrr_toolkit.report import owned_files, written_by_report

    out = tmp_path / "r"
    out.mkdir()
    (out / "report.json").write_text('{"report_version": 1}\n')
    with Outputs() as outputs:
        slot = outputs.folder("-o", str(out), "report", owned_files(), written_by_report)
        (out / "report.md").write_text("written by the user meanwhile\n")
        outputs.put(slot, {"report.md": b"# Bound report: x\n", "report.json": b"{}\n"})
        with pytest.raises(OutputFileError, match="report.md in it was written while"):
            outputs.commit()
    assert (out / "report.md").read_text() == "written by the user meanwhile\n"
    assert (out / "report.json").read_text() == '{"report_version": 1}\n'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


def test_an_output_path_with_a_nul_character_is_refused_in_one_line():
    from mrr_toolkit.errors import OutputFileError
    from mrr_toolkit.files import Outputs
    from mrr_toolkit.report import owned_files, written_by_report

    with Outputs() as outputs:
        with pytest.raises(OutputFileError, match="NUL character"):
            outputs.file("--json", "a\x00.json", "JSON")
        with pytest.raises(OutputFileError, match="NUL character"):
            outputs.folder("-o", "r\x00", "report", owned_files(), written_by_report)
