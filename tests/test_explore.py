"""`mrr-config explore`: the space, the screening against a brute-force loop over the bounds,
the Pareto front against a pairwise check, resuming a killed run, bad specs, the CLI."""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import signal
import subprocess
import time

import pytest
import yaml

from conftest import mrr_config_exe, run_script

SMALL = {
    "name": "tiny",
    "base": "base_standard",
    "tool": "gripper",
    "slots": [
        {"types": ["act_large", "act_medium"]},
        {"types": ["act_medium", "act_small"],
         "mounts": [{"rpy": [1.5707963267948966, 0, 0]}, {"rpy": [0, 0, 0]}],
         "overrides": [{"gear_ratio": 100}, {"gear_ratio": 160}]},
    ],
    "payload": {"mass": 0.5, "com": [0.04, 0, 0],
                "inertia": {"ixx": 2e-4, "iyy": 2e-4, "izz": 2e-4}},
    "task": {"target_error": 1.0e-3, "duration": 3.0,
             "trajectory": {"type": "cosine", "amplitude": 1.0, "omega": 1.0471975511965976}},
    "constraints": {"max_mass": 6.5, "min_sensor_margin": 0.1},
    "verify": {"certify": 0, "best": 0},
}


def write_spec(tmp_path, data, name="spec.yaml"):
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def read_table(path) -> list[dict]:
    return list(csv.DictReader(io.StringIO(path.read_text(encoding="utf-8"))))


def run_local(tmp_path, data, workers=1, folder="out"):
    from mrr_toolkit.executor import LocalExecutor
    from mrr_toolkit.explore.run import explore
    from mrr_toolkit.explore.spec import load_spec

    spec = load_spec(write_spec(tmp_path, data))
    out = tmp_path / folder
    out.mkdir()
    with LocalExecutor(workers) as ex:
        return explore(spec, out, ex)


def test_exhaustive_space_against_a_brute_force_loop_over_the_bounds(tmp_path):
    """Every candidate of a small space, each built here from the spec's meaning (its own
    configuration, model and a plain derive_bounds call, no shared Property 1): the same set
    of arms, the same feasibility, joint and term, the same screening bound, bit for bit."""
    from mrr_toolkit.bounds import derive_bounds
    from mrr_toolkit.catalog import load_catalog
    from mrr_toolkit.config import parse_config
    from mrr_toolkit.errors import InfeasibleError
    from mrr_toolkit.model import RobotModel
    from mrr_toolkit.explore.evaluate import LOAD_STEP
    from mrr_toolkit.scenario import parse_scenario
    from mrr_toolkit.sensor_load import reference_sensor_load

    result = run_local(tmp_path, SMALL, workers=2)
    assert result.method == "enumerate"
    s0, s1 = SMALL["slots"]
    combos = list(itertools.product(s0["types"], s1["types"], s1["mounts"], s1["overrides"]))
    rows = list(result.rows())
    assert len(rows) == len(combos) == 16
    catalog = load_catalog()
    seen = set()
    for t0, t1, mount, over in combos:
        data = {"name": "brute", "modules": [
            {"type": "base_standard"},
            {"type": t0, "id": "j1"},
            {"type": t1, "id": "j2", "mount": {"rpy": mount["rpy"]}, "overrides": over},
            {"type": "gripper", "id": "tool"}],
            "payload": SMALL["payload"],
            "scenario": {"gains": {"preset": "auto", "target_error": 1e-3}, "duration": 3.0,
                         "trajectory": SMALL["task"]["trajectory"]}}
        cfg = parse_config(data, "brute", catalog)
        robot = RobotModel.from_config(cfg)
        s = parse_scenario(cfg)
        row = next(r for r in rows if r.types == f"{t0}/{t1}"
                   and r.mounts == f"0/{s1['mounts'].index(mount)}"
                   and r.overrides == f"0/{s1['overrides'].index(over)}")
        seen.add(row.number)
        mass = sum(m.datasheet.link.mass + m.datasheet.rotor.mass
                   if hasattr(m.datasheet, "rotor") else m.datasheet.inertial.mass
                   for m in cfg.modules[1:])
        assert row.mass == pytest.approx(mass, rel=1e-12)
        if mass > SMALL["constraints"]["max_mass"]:
            assert (row.feasible, row.term) == (False, "mass") and math.isnan(row.bound)
            continue
        load = reference_sensor_load(robot, s.trajectories, 3.0, step=LOAD_STEP)
        margin = min(1 - x.max_torque / x.full_scale for x in load)
        assert row.sensor_margin == pytest.approx(margin, rel=1e-9, abs=1e-12)
        if margin < 0.1:
            assert (row.feasible, row.term) == (False, "sensor_full_scale")
            continue
        try:
            b = derive_bounds(robot, s.trajectories, preset="auto", target_error=1e-3,
                              rate=1000.0)
        except InfeasibleError as exc:
            assert (row.feasible, row.joint, row.term) == (False, exc.joint, exc.term)
            continue
        assert row.feasible and row.term == ""
        assert row.bound == max(j.ultimate_bound for j in b.joints)
        assert row.accuracy_margin >= 1.0
        # the smallest target found is itself feasible
        derive_bounds(robot, s.trajectories, preset="auto", target_error=row.smallest_target,
                      rate=1000.0)
    assert len(seen) == 16
    terms = {r.term for r in rows if not r.feasible}
    assert "mass" in terms and any(r.feasible for r in rows)


def test_the_front_is_the_set_no_feasible_candidate_dominates(tmp_path):
    from mrr_toolkit.explore.pareto import OBJECTIVES

    result = run_local(tmp_path, {**SMALL, "constraints": {}})
    feasible = [r for r in result.rows() if r.feasible]

    def better_or_equal(a, b):
        return all(sign * getattr(a, k) >= sign * getattr(b, k) for k, sign in OBJECTIVES)

    def dominated(b):
        return any(better_or_equal(a, b) and any(getattr(a, k) != getattr(b, k)
                                                 for k, _ in OBJECTIVES)
                   for a in feasible if a is not b)

    expected = {r.number for r in feasible if not dominated(r)}
    assert set(result.front) == expected and expected
    margins = [next(r for r in feasible if r.number == n).accuracy_margin for n in result.front]
    assert margins == sorted(margins, reverse=True)


def test_sampling_is_seeded_and_lists_whole_structures(tmp_path):
    from mrr_toolkit.explore.space import decode, encode, structures
    from mrr_toolkit.explore.spec import parse_spec

    data = {**SMALL, "search": {"method": "sample", "samples": 5, "seed": 7}}
    spec = parse_spec(data, "spec")
    joints = frozenset({"act_large", "act_medium", "act_small"})
    a = list(structures(spec, joints))
    b = list(structures(spec, joints))
    assert a == b
    listed = [n for s in a for n in s.candidates]
    assert len(listed) == len(set(listed)) == 6 and len(a) == 3  # 2 gear variants each
    for s in a:
        layouts = {tuple(None if c is None else c[:2] for c in decode(spec, n))
                   for n in s.candidates}
        assert len(layouts) == 1 and len(s.candidates) == 2
    for n in range(16):
        assert encode(spec, decode(spec, n)) == n


def test_cli_writes_the_table_page_and_configs_that_verify_reads(tmp_path):
    spec = write_spec(tmp_path, {**SMALL, "constraints": {},
                                 "task": {**SMALL["task"], "target_error": 3e-3},
                                 "verify": {"certify": 2, "best": 1, "samples": 1}})
    out = tmp_path / "run"
    run = run_script(["explore", str(spec), "-o", str(out), "--workers", "2"], timeout=300)
    assert run.code in (0, 1), run.err
    assert "enumerate: the space holds 16 candidates" in run.err
    rows = read_table(out / "candidates.csv")
    assert len(rows) == 16 and [int(r["number"]) for r in rows] == sorted(
        int(r["number"]) for r in rows)
    page = (out / "explore.html").read_text(encoding="utf-8")
    assert "data:image/png;base64," in page and "Pareto front" in page
    summary = json.loads((out / "explore.json").read_text())
    assert summary["candidates"] == 16 and summary["evaluated_this_run"] == 16
    best = out / "configs" / "best1.yaml"
    assert best.exists()
    front1 = next(r for r in rows if r["verdict"])
    assert yaml.safe_load(best.read_text()) == yaml.safe_load(front1["config"])
    verified = run_script(["verify", str(best), "--json", str(tmp_path / "v.json")],
                          timeout=300)
    assert verified.code in (0, 3), verified.err
    assert json.loads((tmp_path / "v.json").read_text())["verdict"] == front1["verdict"]


def test_a_killed_exploration_resumes_without_repeating_finished_candidates(tmp_path):
    # 24 candidates in 12 structures; a 12 s task keeps each candidate busy for a while
    data = {**SMALL, "slots": [SMALL["slots"][0], {**SMALL["slots"][1], "types": [
        "act_large", "act_medium", "act_small"]}],
        "task": {**SMALL["task"], "duration": 12.0}}
    spec = write_spec(tmp_path, data)
    out = tmp_path / "run"
    proc = subprocess.Popen([mrr_config_exe(), "explore", str(spec), "-o", str(out),
                             "--workers", "1"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    journal = out / "journal.csv"
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:
            if journal.exists() and len(journal.read_text().splitlines()) >= 2 + 4:
                break
            time.sleep(0.05)
        else:
            pytest.fail("the exploration wrote no journal rows in 120 s")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not (out / "candidates.csv").exists()  # nothing final from the killed run
    finished = len(read_table_lines(journal))
    assert 4 <= finished < 24
    run = run_script(["explore", str(spec), "-o", str(out), "--workers", "1"], timeout=300)
    assert run.code == 0, run.err
    assert f"resuming: {finished} finished candidates" in run.err
    summary = json.loads((out / "explore.json").read_text())
    assert summary["evaluated_this_run"] == 24 - finished and summary["resumed"] == finished
    numbers = [int(r["number"]) for r in read_table_lines(journal)]
    assert sorted(numbers) == sorted(set(numbers)) and len(numbers) == 24
    fresh = tmp_path / "fresh"
    assert run_script(["explore", str(spec), "-o", str(fresh), "--workers", "2"],
                      timeout=300).code == 0
    assert (out / "candidates.csv").read_bytes() == (fresh / "candidates.csv").read_bytes()


def read_table_lines(journal) -> list[dict]:
    lines = journal.read_text(encoding="utf-8").splitlines(keepends=True)[1:]
    return list(csv.DictReader(io.StringIO("".join(lines))))


def test_a_journal_of_another_spec_is_refused_and_fresh_starts_over(tmp_path, cli):
    one = {**SMALL, "slots": [SMALL["slots"][0]]}
    spec = write_spec(tmp_path, one)
    out = tmp_path / "run"
    assert cli(["explore", str(spec), "-o", str(out)]).code == 0
    changed = write_spec(tmp_path, {**one, "task": {**one["task"], "target_error": 2e-3}})
    run = cli(["explore", str(changed), "-o", str(out)])
    assert run.code == 2 and "another spec" in run.err and "--fresh" in run.err
    run = cli(["explore", str(changed), "-o", str(out), "--fresh"])
    assert run.code == 0 and json.loads((out / "explore.json").read_text())[
        "evaluated_this_run"] == 2


@pytest.mark.parametrize("change, needle", [
    ({"slots": [{"types": ["act_huge"]}]}, "slots[0].types[0] = 'act_huge'"),
    ({"slots": [{"types": ["act_large"], "mount": [{}]}]}, "slots[0].mount"),
    ({"slots": [{"types": ["act_large"], "overrides": [{"gear_ratio": 0.5}]}]},
     "slots[0].overrides[0].gear_ratio"),
    ({"slots": [{"types": ["act_large"], "mounts": [{"rpy": [0, 0]}]}]},
     "slots[0].mounts[0].rpy"),
    ({"task": {"target_error": -1.0}}, "task.target_error"),
    ({"task": {"target_error": 1e-3, "trajectory": {"type": "zigzag"}}}, "task.trajectory"),
    ({"search": {"method": "guess"}}, "search.method"),
    ({"joints": {"min": 3, "max": 2}}, "joints.max"),
    ({"colour": "red"}, "colour"),
    ({"verify": {"best": 5, "certify": 2}}, "verify.certify"),
])
def test_bad_specs_exit_2_with_one_line_naming_the_field(tmp_path, change, needle):
    spec = write_spec(tmp_path, {**SMALL, **change})
    out = tmp_path / "run"
    run = run_script(["explore", str(spec), "-o", str(out)])
    assert run.code == 2, run.err
    lines = run.err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "Traceback" not in run.err
    assert not out.exists()


def test_an_output_that_is_a_file_is_refused_before_any_work(tmp_path):
    spec = write_spec(tmp_path, SMALL)
    target = tmp_path / "file"
    target.write_text("x")
    run = run_script(["explore", str(spec), "-o", str(target)])
    assert run.code == 2 and "folder" in run.err and target.read_text() == "x"


def test_smallest_target_against_a_fine_bisection(tmp_path):
    """The accuracy margin's smallest target is feasible and within 12 % of the smallest one a
    fine bisection (14 steps on log(target), independent of the hints the search uses) finds."""
    from mrr_toolkit.bounds import derive_bounds
    from mrr_toolkit.catalog import load_catalog
    from mrr_toolkit.config import parse_config
    from mrr_toolkit.errors import InfeasibleError
    from mrr_toolkit.explore import evaluate as ev
    from mrr_toolkit.model import RobotModel
    from mrr_toolkit.scenario import parse_scenario

    result = run_local(tmp_path, {**SMALL, "slots": [SMALL["slots"][0]], "constraints": {}})
    rows = list(result.rows())
    assert all(r.feasible for r in rows)
    for row in rows:
        cfg = parse_config(yaml.safe_load(row.config), "row", load_catalog())
        robot, s = RobotModel.from_config(cfg), parse_scenario(cfg)

        def feasible(t):
            try:
                derive_bounds(robot, s.trajectories, preset="auto", target_error=t, rate=1000.0)
                return True
            except InfeasibleError:
                return False

        assert feasible(row.smallest_target)
        lo, hi = math.log(1e-3 / ev.MARGIN_CAP), math.log(1e-3)
        if feasible(math.exp(lo)):
            assert row.accuracy_margin == ev.MARGIN_CAP
            continue
        for _ in range(14):
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if feasible(math.exp(mid)) else (mid, hi)
        assert math.exp(lo) <= row.smallest_target <= 1.12 * math.exp(hi)
        assert math.isclose(row.accuracy_margin, 1e-3 / row.smallest_target)


def test_the_table_merged_from_sorted_runs_is_the_journal_sorted_bit_for_bit(tmp_path,
                                                                            monkeypatch):
    """candidates.csv made by the external merge (runs of 3 rows, 2 workers) is the same file
    as the one sorted in one run (1 worker), and each of its rows is the journal's line of
    that candidate, followed by the front's columns, by ascending number."""
    from mrr_toolkit.explore import table
    from mrr_toolkit.explore.page import output_files

    data = {**SMALL, "constraints": {}, "verify": {"certify": 0, "best": 0}}
    one = run_local(tmp_path, data, workers=1, folder="one")
    whole = output_files(one)["candidates.csv"].read_bytes()
    monkeypatch.setattr(table, "RUN_ROWS", 3)
    two = run_local(tmp_path, data, workers=2, folder="two")
    merged = output_files(two)["candidates.csv"].read_bytes()
    assert merged == whole
    journal = {int(line.split(",", 1)[0]): line for line in
               (tmp_path / "two" / "journal.csv").read_text().splitlines()[2:]}
    lines = merged.decode().splitlines()[1:]
    assert len(lines) == len(journal) == 16
    numbers = [int(line.split(",", 1)[0]) for line in lines]
    assert numbers == sorted(journal)
    front = set(two.front)
    for n, line in zip(numbers, lines):
        rank = two.front.index(n) + 1 if n in front else ""
        assert line == journal[n] + f",{'true' if n in front else 'false'},{rank},,"


def _screening_peak_bytes(tmp_path, mounts: int, folder: str) -> tuple[int, int]:
    """(candidates, peak bytes traced in this process while exploring) mounts x 16
    one-candidate structures that all fail on mass (cheap to evaluate)."""
    import tracemalloc

    from mrr_toolkit.executor import LocalExecutor
    from mrr_toolkit.explore.run import explore
    from mrr_toolkit.explore.spec import load_spec

    data = {**SMALL, "slots": [
        {"types": ["act_small"], "mounts": [{"rpy": [0, 0, 0.01 * k]} for k in range(mounts)]},
        {"types": ["act_small"], "mounts": [{"rpy": [0, 0, 0.01 * k]} for k in range(16)]}],
        "constraints": {"max_mass": 0.01}}
    spec = load_spec(write_spec(tmp_path, data, f"{folder}.yaml"))
    out = tmp_path / folder
    out.mkdir()
    with LocalExecutor(1) as ex:
        tracemalloc.start()
        try:
            result = explore(spec, out, ex)
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    assert result.tally.count == 16 * mounts and result.tally.feasible == 0
    assert len(read_table_lines(out / "journal.csv")) == 16 * mounts
    return result.tally.count, peak


def test_the_parents_memory_does_not_grow_with_the_rows_while_screening(tmp_path):
    """16 times the candidates cost the parent less than 100 bytes per extra candidate (a row
    in memory is about 1.3 KB): the rows stay in the journal on disk."""
    _screening_peak_bytes(tmp_path, 1, "warm")  # imports and caches made once
    n_small, small = _screening_peak_bytes(tmp_path, 4, "small")
    n_big, big = _screening_peak_bytes(tmp_path, 64, "big")
    per_candidate = (big - small) / (n_big - n_small)
    assert per_candidate < 100, (small, big, per_candidate)


def _table_peak_bytes(tmp_path, count: int, folder: str) -> tuple[int, list[int]]:
    """(peak bytes traced while writing the table, its numbers) of a journal of ``count``
    rows with 1 KB configurations, written in a shuffled order."""
    import random
    import tracemalloc

    from mrr_toolkit.explore.evaluate import CandidateResult
    from mrr_toolkit.explore.journal import Journal
    from mrr_toolkit.explore.table import front_extras, write_table

    out = tmp_path / folder
    out.mkdir()
    numbers = list(range(0, 3 * count, 3))
    random.Random(count).shuffle(numbers)
    journal = Journal(out, "digest")
    nan = math.nan
    for k in range(0, count, 100):
        journal.add(CandidateResult(n, f"c{n}", 0, 2, 2, "a/b", "0/0", "0/0", False, "mass",
                                    "", "mass", 1.0 + n, nan, nan, nan, nan, nan, nan,
                                    "{x: " + "y" * 1000 + "}") for n in numbers[k:k + 100])
    journal.close()
    tracemalloc.start()
    try:
        path = write_table(out, front_extras((), ()))
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    rows = read_table(path)
    assert all(r["config"] == "{x: " + "y" * 1000 + "}" and float(r["mass"]) == 1.0 +
               int(r["number"]) for r in rows)
    return peak, [int(r["number"]) for r in rows]


def test_the_table_is_sorted_from_disk_in_memory_that_does_not_grow_with_the_rows(
        tmp_path, monkeypatch):
    """A journal of 2000 then 20000 shuffled rows, sorted in runs of 500: every row once, by
    number, and less than 100 bytes of memory per extra row (each is 1.1 KB)."""
    from mrr_toolkit.explore import table

    monkeypatch.setattr(table, "RUN_ROWS", 500)
    small, numbers = _table_peak_bytes(tmp_path, 2000, "small")
    assert numbers == list(range(0, 6000, 3))
    big, numbers = _table_peak_bytes(tmp_path, 20000, "big")
    assert numbers == list(range(0, 60000, 3))
    per_row = (big - small) / 18000
    assert per_row < 100, (small, big, per_row)


@pytest.mark.parametrize("name", ["arm5_2kg", "planar_10kg"])
def test_the_example_specs_load_and_list_at_least_ten_thousand_candidates(name):
    """The README's examples: each spec is valid, and its plan (sampled, whole structures)
    lists at least 10^4 distinct candidates of its space."""
    from mrr_toolkit.explore.space import space_size, structures
    from mrr_toolkit.explore.spec import load_spec
    from mrr_toolkit.resources import urdf_dir

    spec = load_spec(urdf_dir() / "explore" / f"{name}.yaml")
    joints = frozenset(n for n in spec.catalog().names()
                       if spec.catalog().raw(n).get("kind") == "joint")
    listed = [n for s in structures(spec, joints) for n in s.candidates]
    assert len(listed) == len(set(listed)) >= 10 ** 4
    assert all(0 <= n < space_size(spec) for n in listed)
