"""The Meshcat viewer: a robot with its joint axes z_j and rotor axes z_mi, runs played back.

One module per job: :mod:`.runfile` (the run-file format), :mod:`.axes` (where the axis arrows
go), :mod:`.shapes` (the Meshcat objects drawn), :mod:`.scene` (:func:`show_robot` and the
legend), :mod:`.playback` (:func:`animate_run`), :mod:`.camera`, :mod:`.page` (the HTML page),
:mod:`.server` (:func:`open_viewer`, on 127.0.0.1) and :mod:`.command` (``mrr-config view``).
Meshcat and Pinocchio are imported on first use.
"""

from __future__ import annotations

from ..cli_args import DEFAULT_PORT, HOST, add_view_arguments
from .axes import DEFAULT_EXAGGERATION, ArrowStyle, AxisArrows, axis_arrows
from .camera import CAMERA_DIRECTION, CAMERA_FOV_DEG, frame_camera, set_camera, style_scene
from .command import view_command
from .page import static_page
from .playback import DEFAULT_FPS, ERROR_COLOR, animate_run
from .runfile import (MAX_FRAMES, RUN_KEYS, RUN_OPTIONAL_KEYS, Run, check_run_matches, load_run,
                      run_file_bytes, save_run)
from .scene import (JOINT_AXES_NODE, ROBOT_NODE, ROTOR_AXES_NODE, RobotScene, legend_html,
                    show_robot)
from .server import ViewerError, check_port, export_html, open_viewer
from .shapes import JOINT_AXIS_COLOR, ROTOR_AXIS_COLOR

__all__ = [
    "ArrowStyle", "AxisArrows", "CAMERA_DIRECTION", "CAMERA_FOV_DEG", "DEFAULT_EXAGGERATION",
    "DEFAULT_FPS", "DEFAULT_PORT", "ERROR_COLOR", "HOST", "JOINT_AXES_NODE", "JOINT_AXIS_COLOR",
    "MAX_FRAMES", "ROBOT_NODE", "ROTOR_AXES_NODE", "ROTOR_AXIS_COLOR", "RUN_KEYS",
    "RUN_OPTIONAL_KEYS", "RobotScene", "Run", "ViewerError", "add_view_arguments", "animate_run",
    "axis_arrows", "check_port", "check_run_matches", "export_html", "frame_camera",
    "legend_html", "load_run", "open_viewer", "run_file_bytes", "save_run", "set_camera",
    "show_robot", "static_page", "style_scene", "view_command",
]
