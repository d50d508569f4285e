"""mrr-toolkit from Python: compose a robot, derive its bounds, verify it, plot the run.

Run it with ``python examples/quickstart.py [OUT_DIR]``; the figures go to OUT_DIR (default: a new
temporary folder). It composes a 4-module arm from the default planar robot by adding one joint
module on top (what a reconfiguration does) and halving the reference's amplitude (with the
paper's one, the base joint's torque sensor would pass its full scale), prints how the certified
bound of every lower joint moves, then verifies the new arm and plots its run.
"""

from __future__ import annotations

import copy
import sys
import tempfile
from pathlib import Path

import yaml

import mrr_toolkit as mrr


def main(out_dir: Path) -> int:
    base = mrr.load_robot("paper_planar3")
    data = yaml.safe_load(Path(base.source).read_text(encoding="utf-8"))  # the YAML as a dict
    data["name"] = "planar4"
    top = copy.deepcopy(data["modules"][-1])
    top["id"] = "j4"
    data["modules"].append(top)
    data["scenario"]["trajectory"]["amplitude"] = 0.5  # [rad]
    four = mrr.load_robot(data)
    print(f"{four.name}: joints {', '.join(four.joint_names)}")

    data["modules"].pop()
    data["name"] = "planar3_half"
    three = mrr.load_robot(data)  # the same reference on the three modules, for comparison
    before = mrr.bounds_for(mrr.scenario_for(three, duration=1.0))
    after = mrr.bounds_for(mrr.scenario_for(four, duration=1.0))
    print(after)
    for jb, ja in zip(before.joints, after.joints):
        print(f"{jb.name}: |e| bound {jb.predicted_bound:.3e} rad with 3 modules, "
              f"{ja.predicted_bound:.3e} rad with 4")

    verdict = mrr.verify_scenario(mrr.scenario_for(four, duration=1.0), samples=1)
    print(verdict)
    out_dir.mkdir(parents=True, exist_ok=True)
    verdict.plot().savefig(out_dir / "planar4_verify.png", dpi=80)
    after.plot().savefig(out_dir / "planar4_envelope.png", dpi=80)
    print(f"figures in {out_dir}")
    return 0 if verdict.status == "pass" else 1


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp())))
