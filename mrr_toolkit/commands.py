"""The library side of each ``mrr-config`` command: everything but argument parsing and printing.

Each function takes the command's arguments as plain values and returns what the command shows,
so that the CLI stays thin and the same work is callable from Python.
"""

from __future__ import annotations

import os
import sys

from .catalog import JointModule, load_catalog
from .config import RobotConfig, load_config
from .errors import InputFileError, OutputFileError
from .limits import current
from .resources import builtin_robots, resolve_config


def load_robot(config: str | None, catalog: str | None = None) -> RobotConfig:
    """The robot configuration named by a CLI argument (a file or a built-in robot name)."""
    path = resolve_config(config)
    if not path.exists():
        raise InputFileError(path, f"no such file, nor a built-in robot of that name; built-in "
                                   f"robots: {', '.join(builtin_robots())}")
    if path.suffix.lower() == ".urdf":
        also = ("`mrr-config bounds` also reads URDFs" if current().surface == "cli" else
                "bounds_for takes a RobotModel of it as model=robot_model(urdf)")
        raise InputFileError(path, "is a URDF: this needs the robot configuration (YAML) it "
                                   f"was built from; {also}")
    return load_config(path, load_catalog(catalog) if catalog else None)


def build_command(config: str | None, catalog: str | None, output: str | None) -> str:
    """``mrr-config build``: the URDF text; written to ``output`` when given (``-``: stdout),
    by the rules of :class:`~mrr_toolkit.files.Outputs`, with the SRDF (MoveIt's adjacent-pair
    collision exclusions) beside a URDF file as ``<stem>.srdf``."""
    from .assemble import build_urdf  # noqa: PLC0415
    from .export.srdf import srdf_path_for, srdf_text  # noqa: PLC0415
    from .files import Outputs, is_stream  # noqa: PLC0415

    with Outputs([resolve_config(config), catalog]) as outputs:
        slot = outputs.file(current().spelled("-o", "path"), output, "URDF")
        srdf = None
        if output is not None and not is_stream(output):  # nothing beside a stream
            beside = srdf_path_for(output)
            if os.path.abspath(beside) == os.path.abspath(output):
                raise OutputFileError(output, f"{current().spelled('-o', 'path')}: the URDF's "
                                              f"SRDF is written beside it as {beside.name}, the "
                                              f"same name: give the URDF a name ending in "
                                              f".urdf")
            if _foreign(beside):
                print(f"mrr-config build: note: {beside} exists and was not written by "
                      "mrr-config: left as it is (no SRDF written)", file=sys.stderr)
            else:
                srdf = outputs.file(current().spelled("-o", "path"), str(beside), "SRDF")
        robot = load_robot(config, catalog)
        # The file's scenario is not built into the URDF, but a mistake in it is the file's
        # mistake: it is named now, as bounds and verify would name it
        from .scenario import parse_scenario  # noqa: PLC0415

        parse_scenario(robot)
        text = build_urdf(robot)
        if slot is not None:
            outputs.put(slot, text)
            if srdf is not None:
                outputs.put(srdf, srdf_text(robot))
            outputs.commit()
    return text


def _foreign(path) -> bool:
    """Whether ``path`` exists and is not an SRDF this toolkit wrote (then it is left alone)."""
    from pathlib import Path  # noqa: PLC0415

    p = Path(path)
    if not p.exists() and not p.is_symlink():
        return False
    try:
        with open(p, "rb") as fh:
            head = fh.read(400)
    except OSError:
        return True
    return b"exported by mrr-toolkit" not in head


def modules_table(catalog: str | None = None) -> str:
    """``mrr-config modules``: the catalog as a fixed-width table."""
    cat = load_catalog(catalog)
    head = ("type", "kind", "mass[kg]", "I_m[kg m^2]", "gear", "M_i[kg m^2]", "sensor FS[N m]",
            "description")
    rows = []
    for name in cat.names():
        d = cat.datasheet(name)
        if isinstance(d, JointModule):
            rows.append((name, d.kind.value, f"{d.link.mass:g}", f"{d.rotor.inertia:.3g}",
                         f"{d.gear_ratio:g}", f"{d.M:.4g}", f"{d.sensor.full_scale:g}",
                         d.description))
        else:
            rows.append((name, d.kind.value, f"{d.inertial.mass:g}", "-", "-", "-", "-",
                         d.description))
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head) - 1)]
    lines = []
    for r in [head, *rows]:
        lines.append("  ".join(c.ljust(w) for c, w in zip(r[:-1], widths)) + "  " + r[-1])
    return "\n".join(lines) + "\n"
