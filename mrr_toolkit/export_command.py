"""``mrr-config export``: the robot for other tools (MuJoCo, Drake, ROS 2, MoveIt).

Formats: ``mjcf`` (rotors as bodies and gear equalities), ``mjcf-armature`` (rotors as armature),
``urdf-armature`` (Drake's rotor tags), ``ros2_control`` (the URDF with its ``<ros2_control>``
block, and beside it ``<stem>_controllers.yaml`` with one section per module), ``srdf``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from .errors import ConfigError
from .limits import TIMESTEP_MIN, current

FORMATS = ("mjcf", "mjcf-armature", "urdf-armature", "ros2_control", "srdf")


def add_export_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``mrr-config export``."""
    parser.add_argument("config", nargs="?", default=None,
                        help="robot configuration (YAML) or built-in name (default paper_planar3)")
    parser.add_argument("--format", required=True, choices=FORMATS, help="what to write")
    parser.add_argument("-o", "--output", required=True,
                        help="output file ('-' = stdout; ros2_control needs a file: it writes two)")
    parser.add_argument("--catalog", default=None, help="module catalog (default: built-in)")
    parser.add_argument("--timestep", type=float, default=None,
                        help="MuJoCo time step [s] (default: 1 / (rate x substeps) of the "
                             "robot's scenario)")


def controllers_path_for(path: Path | str) -> Path:
    """Where the controller YAML of a ros2_control export goes."""
    p = Path(path)
    return p.with_name(f"{p.stem}_controllers.yaml")


def export_text(config_arg: str | None, fmt: str, catalog: str | None = None,
                timestep: float | None = None) -> dict[str, str]:
    """The exported files as {suffix role: text}: ``main`` always, ``controllers`` for
    ros2_control."""
    from .commands import load_robot  # noqa: PLC0415

    if fmt not in FORMATS:
        raise ConfigError(None, current().spelled("--format", "fmt"), fmt,
                          f"expected one of {', '.join(FORMATS)}")
    if timestep is not None and not (TIMESTEP_MIN <= timestep < 1.0):
        raise ConfigError(None, "--timestep", timestep,
                          f"must be a number in [{TIMESTEP_MIN:g}, 1) s")
    if fmt in ("mjcf", "mjcf-armature"):
        from .export.mjcf import mjcf_text  # noqa: PLC0415

        if timestep is None:
            from .scenario import load_scenario  # noqa: PLC0415

            s = load_scenario(config_arg, {}, catalog)
            config, timestep = s.config, 1.0 / (s.rate * s.substeps)
        else:
            config = load_robot(config_arg, catalog)
        return {"main": mjcf_text(config, "exact" if fmt == "mjcf" else "armature", timestep)}
    config = load_robot(config_arg, catalog)
    if fmt == "urdf-armature":
        from .export.urdf_armature import urdf_armature_text  # noqa: PLC0415

        return {"main": urdf_armature_text(config)}
    if fmt == "srdf":
        from .export.srdf import srdf_text  # noqa: PLC0415

        return {"main": srdf_text(config)}
    from .bounds_command import bounds_command  # noqa: PLC0415
    from .export.ros2_control import controllers_yaml, urdf_with_ros2_control  # noqa: PLC0415

    bounds = bounds_command(config_arg, catalog, None, None, None, None).as_dict()
    return {"main": urdf_with_ros2_control(config),
            "controllers": controllers_yaml(config, json.loads(json.dumps(bounds)))}


def export_command(args) -> int:
    """Run ``mrr-config export`` from parsed arguments; returns the exit code."""
    import sys  # noqa: PLC0415

    from .files import Outputs, is_stream  # noqa: PLC0415
    from .resources import resolve_config  # noqa: PLC0415

    to_stdout = args.output == "-"
    if is_stream(args.output) and args.format == "ros2_control":
        raise ConfigError(None, current().spelled("-o", "path"), args.output,
                          "ros2_control writes two files (the URDF and its controllers YAML): "
                          "give a file name, not a stream")
    with Outputs([resolve_config(args.config), args.catalog]) as outputs:
        main = outputs.file(current().spelled("-o", "path"), args.output, "export")
        extra = (outputs.file(current().spelled("-o", "path"),
                              str(controllers_path_for(args.output)), "controllers YAML")
                 if args.format == "ros2_control" else None)
        files = export_text(args.config, args.format, args.catalog, args.timestep)
        if to_stdout:
            sys.stdout.write(files["main"])
            return 0
        outputs.put(main, files["main"])
        if extra is not None:
            outputs.put(extra, files["controllers"])
        outputs.commit()
    return 0
