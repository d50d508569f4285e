"""Play a run in Meshcat: a ``meshcat.animation.Animation`` with a time slider.

The run is resampled at ``fps`` frames per second, whose clock is the run's time shifted to start
at 0; its time slider is under "Open Controls > Animations > default > time". With the tracking
error given, each output link blends from its URDF colour (no error) to red: at its certified
envelope when the run carries one (``|e_i| / E_i(t)``), else at the largest ``|e|`` of the run,
over all joints.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .axes import DEFAULT_EXAGGERATION, axis_arrows
from .camera import frame_camera, style_scene
from .runfile import MAX_FRAMES, Run, check_run_matches
from .scene import (JOINT_AXES_NODE, ROBOT_NODE, ROTOR_AXES_NODE, RobotScene, legend_html,
                    scene_points, show_robot)
from .server import is_own_viewer
from .shapes import pose

DEFAULT_FPS = 30.0
ERROR_COLOR = (1.0, 0.0, 0.0)  # links blend towards this at the run's largest tracking error


def animate_run(vis, robot, run: Run, color_by_error: bool = True,
                exaggeration: float = DEFAULT_EXAGGERATION, fps: float = DEFAULT_FPS,
                play: bool = True) -> RobotScene:
    """Play ``run`` as a Meshcat animation (time slider); colour links by tracking error.

    The run is resampled at ``fps`` [1/s] (fewer if it would exceed MAX_FRAMES frames) by linear
    interpolation; animation time 0 is ``run.t[0]``. Each frame moves every visual geometry and
    arrow; with ``color_by_error`` and ``run.e`` given, each output link's colour goes from its URDF
    colour (|e_i| = 0) to red (the largest |e| of the run).
    """
    import meshcat.animation as ma  # noqa: PLC0415
    import pinocchio as pin  # noqa: PLC0415

    check_run_matches(run, robot)
    if not (math.isfinite(fps) and fps > 0):
        raise ConfigError(None, "fps", fps, "a positive frame rate [1/s]")
    duration = run.duration
    frames = min(int(math.ceil(duration * fps)) + 1, MAX_FRAMES) if duration > 0 else 1
    rate = (frames - 1) / duration if frames > 1 else fps
    times = run.t[0] + np.arange(frames) / rate
    times[-1] = min(times[-1], run.t[-1])
    qs = np.column_stack([np.interp(times, run.t, run.q[:, j]) for j in range(robot.n)])

    scene = show_robot(vis, robot, qs[0], exaggeration, camera=False)
    style_scene(vis)
    frame_camera(vis, scene_points(robot, qs[:: max(1, frames // 60)], scene.style))
    error_scale = 0.0
    by_envelope = color_by_error and run.e is not None and run.envelope is not None
    if color_by_error and run.e is not None:
        es = np.column_stack([np.interp(times, run.t, np.abs(run.e[:, j]))
                              for j in range(robot.n)])
        error_scale = float(np.max(np.abs(run.e)))
        if by_envelope:  # |e_i| / E_i(t): 1 (red) is the certified envelope
            env = np.column_stack([np.interp(times, run.t, run.envelope[:, j])
                                   for j in range(robot.n)])
            es = es / np.maximum(env, 1e-300)
            error_scale = 1.0
    viz = scene.visualizer
    geom_model, geom_data = viz.visual_model, viz.visual_data
    anim = ma.Animation(default_framerate=rate)
    for k, q in enumerate(qs):
        pin.forwardKinematics(robot.model, viz.data, q)
        pin.updateGeometryPlacements(robot.model, viz.data, geom_model, geom_data)
        arrows = axis_arrows(robot, q, exaggeration)
        with anim.at_frame(vis, k) as frame:
            for g_id, g in enumerate(geom_model.geometryObjects):
                T = geom_data.oMg[g_id].homogeneous @ np.diag([*g.meshScale, 1.0])
                frame[f"{ROBOT_NODE}/visuals/{g.name}"].set_transform(T)
            for i, name in enumerate(robot.joint_names):
                frame[JOINT_AXES_NODE][name].set_transform(
                    pose(arrows.joint_origin[i], arrows.joint_axis[i]))
                frame[ROTOR_AXES_NODE][name].set_transform(
                    pose(arrows.rotor_origin[i], arrows.rotor_axis[i]))
            if error_scale > 0:
                for i, names in enumerate(scene.link_geometries):
                    s = min(1.0, es[k, i] / error_scale)
                    for g in names:
                        rgb = (1 - s) * np.array(scene.base_colors[g]) + s * np.array(ERROR_COLOR)
                        frame[f"{ROBOT_NODE}/visuals/{g}/<object>"].set_property(
                            "material.color", "color", [float(c) for c in rgb])
    vis.set_animation(anim, play=play, repetitions=1)
    if is_own_viewer(vis):
        vis.legend = legend_html(robot, scene, run, error_scale, rate, by_envelope)
        vis.title = f"{robot.name}: run of {run.duration:g} s - mrr-toolkit viewer"
    return scene

