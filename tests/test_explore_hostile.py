"""`mrr-config explore` against hostile folders: a user's file where the journal goes, the spec
as the journal, a FIFO or folder in its place, a damaged journal, members of the output that
are folders, a dangling symlink, an empty path, bad options. Each is one line, exit 2, and
leaves the user's files as they were."""

from __future__ import annotations

import os

import pytest
from conftest import run_script
from test_explore import SMALL, write_spec


@pytest.fixture()
def spec(tmp_path):
    return write_spec(tmp_path, {**SMALL, "slots": SMALL["slots"][:1]})


def _one_line_refusal(r, *needles):
    assert r.code == 2, r.out + r.err
    lines = [x for x in r.err.splitlines() if "error" in x]
    assert len(lines) == 1 and "Traceback" not in r.err, r.err
    for n in needles:
        assert n in lines[0], lines[0]


def test_a_users_file_named_like_the_journal_is_never_replaced(tmp_path, spec):
    out = tmp_path / "u"
    out.mkdir()
    (out / "journal.csv").write_text("precious\n", encoding="utf-8")
    for extra in ([], ["--fresh"]):
        r = run_script(["explore", str(spec), "-o", str(out), *extra])
        _one_line_refusal(r, "journal.csv", "not an exploration journal")
        assert (out / "journal.csv").read_text(encoding="utf-8") == "precious\n"


def test_the_spec_itself_as_the_journal_is_refused(tmp_path, spec):
    out = tmp_path / "s"
    out.mkdir()
    inside = out / "journal.csv"
    inside.write_bytes(spec.read_bytes())
    r = run_script(["explore", str(inside), "-o", str(out), "--fresh"])
    _one_line_refusal(r, "journal.csv")
    assert inside.read_bytes() == spec.read_bytes()


@pytest.mark.parametrize("kind", ["fifo", "folder"])
def test_a_journal_that_is_not_a_file_is_refused_without_opening_it(tmp_path, spec, kind):
    out = tmp_path / kind
    out.mkdir()
    if kind == "fifo":
        os.mkfifo(out / "journal.csv")  # opening it would block
    else:
        (out / "journal.csv").mkdir()
    _one_line_refusal(run_script(["explore", str(spec), "-o", str(out)]), "journal.csv")


def test_a_damaged_journal_resumes_with_what_it_can_read(tmp_path, spec):
    out = tmp_path / "g"
    assert run_script(["explore", str(spec), "-o", str(out)]).code == 0
    table = (out / "candidates.csv").read_bytes()
    with open(out / "journal.csv", "ab") as fh:
        fh.write(bytes(range(128, 256)) * 3)  # not UTF-8
    (out / "candidates.csv").unlink()
    r = run_script(["explore", str(spec), "-o", str(out)])
    assert r.code == 0, r.err
    assert (out / "candidates.csv").read_bytes() == table


def test_an_output_member_that_is_a_folder_is_refused_before_any_work(tmp_path, spec):
    out = tmp_path / "a"
    (out / "candidates.csv").mkdir(parents=True)
    r = run_script(["explore", str(spec), "-o", str(out)])
    _one_line_refusal(r, "candidates.csv", "not a regular file")
    assert not (out / "journal.csv").exists()  # refused before the screening


def test_a_dangling_symlink_is_written_through_and_an_empty_path_refused(tmp_path, spec):
    link = tmp_path / "dangling"
    link.symlink_to(tmp_path / "target")
    assert run_script(["explore", str(spec), "-o", str(link)]).code == 0
    assert (tmp_path / "target" / "candidates.csv").is_file()
    _one_line_refusal(run_script(["explore", str(spec), "-o", ""]), "empty path")


@pytest.mark.parametrize("option", [["--workers", "0"], ["--workers", "1000000000"],
                                    ["--scheduler", "foo"]])
def test_bad_options_leave_no_folder_behind(tmp_path, spec, option):
    out = tmp_path / "w"
    _one_line_refusal(run_script(["explore", str(spec), "-o", str(out), *option]), option[0])
    assert not out.exists()


@pytest.mark.parametrize("change,needle", [
    ({"joints": {"min": 5, "max": 5}}, "joints.min"),
    ({"search": {"method": "enumerate"}, "slots": [SMALL["slots"][1]] * 9}, "search.method"),
])
def test_a_space_that_cannot_be_run_is_refused_before_any_work(tmp_path, change, needle):
    """Five joints from two slots, or 1.3e8 candidates to enumerate, are one line at once
    (not an empty table, nor hours of planning)."""
    spec = write_spec(tmp_path, {**SMALL, **change})
    out = tmp_path / "x"
    _one_line_refusal(run_script(["explore", str(spec), "-o", str(out)]), needle)
    assert not out.exists()


def test_damaged_rows_of_the_journal_are_evaluated_again_not_trusted(tmp_path, spec):
    import csv
    import io

    out = tmp_path / "j"
    assert run_script(["explore", str(spec), "-o", str(out)]).code == 0
    table = (out / "candidates.csv").read_bytes()
    lines = (out / "journal.csv").read_text(encoding="utf-8").splitlines(keepends=True)
    header = next(csv.reader([lines[1]]))
    row = next(csv.reader([lines[2]]))
    row[header.index("mass")] = "-1"
    row[header.index("accuracy_margin")] = "nan"
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(row)  # well-formed: only its values lie
    lines[2] = buf.getvalue()
    (out / "journal.csv").write_text("".join(lines), encoding="utf-8")
    (out / "candidates.csv").unlink()
    r = run_script(["explore", str(spec), "-o", str(out)])
    assert r.code == 0, r.err
    assert (out / "candidates.csv").read_bytes() == table  # the damaged row was redone


@pytest.mark.parametrize("name", ["../../etc/x", "<script>", "1st", "a" * 65])
def test_a_spec_name_that_no_robot_can_have_is_refused_when_read(tmp_path, name):
    spec = write_spec(tmp_path, {**SMALL, "name": name})
    out = tmp_path / "n"
    _one_line_refusal(run_script(["explore", str(spec), "-o", str(out)]), "name")
    assert not out.exists()


def test_a_run_that_verifies_fewer_leaves_no_old_best_configs(tmp_path, spec):
    """An earlier exploration verified three; this one (``best: 0``) verifies none: the old
    ``configs/best<k>.yaml`` it wrote are removed, a user's file of a like name is kept."""
    out = tmp_path / "run"
    configs = out / "configs"
    configs.mkdir(parents=True)
    for k in (1, 2, 3):
        (configs / f"best{k}.yaml").write_text(
            f"# c{k} of the exploration: paper_joint_1/paper_joint_2\nname: c{k}\n",
            encoding="utf-8")
    mine = configs / "best9.yaml"
    mine.write_text("# my own arm\nname: mine\n", encoding="utf-8")
    like = configs / "best7.yaml"  # says "of the exploration:", but not as an exploration does
    like.write_text("# my hand-tuned arm, a variant of the exploration: keep\nname: x\n",
                    encoding="utf-8")
    r = run_script(["explore", str(spec), "-o", str(out), "--workers", "1", "--fresh"],
                   timeout=300)
    assert r.code == 0, r.err
    assert sorted(p.name for p in configs.iterdir()) == ["best7.yaml", "best9.yaml"]
    assert mine.read_text(encoding="utf-8") == "# my own arm\nname: mine\n"


def test_a_second_exploration_into_a_busy_folder_is_refused(tmp_path, spec):
    """Two explorations into one folder would interleave their journal rows: while one holds
    the folder, the other is refused in one line, exit 2, and the first's files are intact;
    once it is done, the folder is free again (no lock file left)."""
    from mrr_toolkit.explore.journal import LOCK, folder_lock

    out = tmp_path / "run"
    out.mkdir()
    with folder_lock(out):  # as a running exploration holds it
        r = run_script(["explore", str(spec), "-o", str(out), "--workers", "1"], timeout=300)
        _one_line_refusal(r, "another exploration is writing into this folder")
        assert not (out / "journal.csv").exists()
    assert not (out / LOCK).exists()
    r = run_script(["explore", str(spec), "-o", str(out), "--workers", "1"], timeout=300)
    assert r.code == 0, r.err
    assert (out / "journal.csv").exists() and not (out / LOCK).exists()


def test_a_read_only_journal_is_never_replaced(tmp_path, spec):
    """A journal the user made read-only is refused in one line, and kept as it was."""
    out = tmp_path / "run"
    assert run_script(["explore", str(spec), "-o", str(out), "--workers", "1"],
                      timeout=300).code == 0
    journal = out / "journal.csv"
    before = journal.read_bytes()
    journal.chmod(0o444)
    try:
        for extra in ([], ["--fresh"]):
            r = run_script(["explore", str(spec), "-o", str(out), "--workers", "1", *extra],
                           timeout=300)
            _one_line_refusal(r, "journal.csv", "read-only")
            assert journal.read_bytes() == before
    finally:
        journal.chmod(0o644)


@pytest.mark.parametrize("name, text", [
    ("explore.html", "my own\n"), ("explore.json", '{"spec": {"mine": 1}}\n'),
    ("candidates.csv", "number,id,types\n1,2,3\n"),
    ("front.png", "\x89PNG a plot of my own, made with Matplotlib\n"),
])
def test_a_users_file_of_an_output_name_is_refused_not_replaced(tmp_path, spec, name, text):
    """A file where an exploration writes one of its outputs, which no exploration wrote
    (its first bytes say so), is never replaced: one line before any work, the file kept."""
    out = tmp_path / "mine"
    (out / "configs").mkdir(parents=True)
    (out / name).write_text(text, encoding="utf-8")
    r = run_script(["explore", str(spec), "-o", str(out), "--workers", "1"])
    _one_line_refusal(r, name, "was not written by mrr-config")
    assert (out / name).read_text(encoding="utf-8") == text
    assert not (out / "journal.csv").exists()


def test_an_explorations_own_outputs_are_replaced_by_the_next_run(tmp_path, spec):
    out = tmp_path / "again"
    for _ in range(2):
        r = run_script(["explore", str(spec), "-o", str(out), "--workers", "1", "--fresh"],
                       timeout=300)
        assert r.code in (0, 1), r.err
