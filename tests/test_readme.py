"""The README stays honest: its commands are the CI's, its documented JSON keys exist."""

from __future__ import annotations

import json
import re
from pathlib import Path

from mrr_config import main

REPO = Path(__file__).resolve().parent.parent
README = (REPO / "README.md").read_text(encoding="utf-8")


def _section(title: str) -> str:
    start = README.index(title)
    end = README.index("\n#", start + len(title))
    return README[start:end]


def test_readme_starts_with_the_two_commands_and_ci_runs_the_second():
    first_block = README.split("```bash\n", 1)[1].split("```", 1)[0].strip().splitlines()
    assert README.index("```bash") < README.index("\n## ")
    assert len(first_block) == 2
    assert first_block[0].endswith("mrr-config verify")
    test_command = first_block[1].split("&&")[-1].strip()
    assert test_command in (REPO / ".ci" / "run").read_text()


def test_every_documented_bounds_key_exists(tmp_path, capsys):
    out = tmp_path / "b.json"
    assert main(["bounds", "--json", str(out)]) == 0
    capsys.readouterr()
    data = json.loads(out.read_text())
    section = _section("### `bounds --json` keys")
    top, table = section.split("| key | meaning |")
    for key in re.findall(r"`([a-z_0-9]+)`", top.split("Per joint")[0]):
        if key not in ("paper", "auto"):
            assert key in data, key
    joint = data["joints"][1]  # j2 has lower joints, so coupling and rho lists are filled
    for row in table.strip().splitlines()[1:]:
        for path in re.findall(r"`([A-Za-z_0-9.\[\]]+)`", row.split("|")[1]):
            node = joint
            for part in path.replace("[]", "").split("."):
                node = node[part]
            assert node is not None, path
    for key in re.findall(r"`([a-z_A-Z]+)`", table.split("`gains`")[1].split("|")[1]):
        assert key in joint["gains"], key


def test_every_documented_verify_key_exists(tmp_path, capsys):
    out, run = tmp_path / "v.json", tmp_path / "r.npz"
    assert main(["verify", "--duration", "0.5", "--json", str(out), "--save", str(run)]) == 0
    capsys.readouterr()
    data = json.loads(out.read_text())
    section = _section("### `verify --json` keys")
    scenario_part = section.split("`scenario` (")[1].split("), and `joints`")[0]
    joint_part = section.split("per joint (worst over the samples):")[1].split("`--save`")[0]
    npz_part = section.split("`--save` writes an npz with")[1].split(";")[0]
    for key in ("robot", "verdict", "reasons", "samples", "wall_time_s", "simulated_s"):
        assert key in data
    for key in re.findall(r"`([a-z_]+)`", scenario_part):
        assert key in data["scenario"], key
    for key in re.findall(r"`([a-z_]+)`", joint_part):
        if key != "transient":
            assert key in data["joints"][0], key
    import numpy as np

    saved = np.load(run)
    for key in re.findall(r"`([a-z_]+)`", npz_part):
        assert key in saved.files, key
