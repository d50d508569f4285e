"""Show a robot in Meshcat: its URDF's visual geometry, its joint axes z_j and rotor axes z_mi.

The scene, under Meshcat's root ``/meshcat``:

* ``robot/visuals/<geometry>``: the URDF's visual cylinders in their URDF material colours, from
  Pinocchio's visual geometry model (``pinocchio.visualize.MeshcatVisualizer``);
* ``joint axes/<joint>``: one arrow per joint module along its joint axis ``z_j``, from the joint's
  origin (thick, green), with the joint's name beyond the tips of the arrows;
* ``rotor axes/<joint>``: one arrow per joint module along its rotor axis ``z_mi``, from the rotor's
  origin (thinner, longer, magenta, so that it shows past the tip of the joint arrow it overlaps).

Rotor tilts are drawn exaggerated (see :mod:`.axes`). The page carries a legend naming the colours
and the exaggeration in use; the parts of an arrow hidden inside the robot show faintly through it.
Meshcat's control panel (Open Controls > Scene > meshcat) toggles each group.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from ..interrupts import signals_held
from .axes import DEFAULT_EXAGGERATION, ArrowStyle, AxisArrows, axis_arrows, check_q
from .camera import frame_camera, style_scene
from .server import is_own_viewer
from .shapes import JOINT_AXIS_COLOR, ROTOR_AXIS_COLOR, draw_arrow, label_class, pose

if TYPE_CHECKING:
    from .runfile import Run

ROBOT_NODE = "robot"
JOINT_AXES_NODE = "joint axes"
ROTOR_AXES_NODE = "rotor axes"


@dataclass(frozen=True)
class RobotScene:
    """What :func:`show_robot` drew, to move it later (animation) or describe it (legend).

    Attributes:
        visualizer: Pinocchio's MeshcatVisualizer holding the visual geometry.
        style: the arrow sizes.
        exaggeration: the factor applied to rotor misalignments.
        link_geometries: per joint, the names of the visual geometries of its output link.
        base_colors: RGB (0-1) URDF colour of each visual geometry, by name.
        misalignment_deg: per joint, angle between designed and actual rotor axis [deg].
    """

    visualizer: object
    style: ArrowStyle
    exaggeration: float
    link_geometries: tuple[tuple[str, ...], ...]
    base_colors: dict
    misalignment_deg: tuple[float, ...]


def show_robot(vis, robot, q=None, exaggeration: float = DEFAULT_EXAGGERATION,
               camera: bool = True) -> RobotScene:
    """Draw ``robot`` (a :class:`~mrr_toolkit.model.RobotModel`) at ``q`` (n,) [rad] (default 0).

    Replaces whatever :func:`show_robot` drew before into ``vis``. With ``camera``, frames the robot
    and its arrows. On a viewer from :func:`open_viewer`, also sets the page's legend.
    """
    import pinocchio as pin  # noqa: PLC0415

    with signals_held():  # trimesh, which this imports, would swallow a Ctrl-C
        from pinocchio.visualize import MeshcatVisualizer  # noqa: PLC0415

    q = np.zeros(robot.n) if q is None else check_q(robot, q)
    arrows = axis_arrows(robot, q, exaggeration)
    for node in (ROBOT_NODE, JOINT_AXES_NODE, ROTOR_AXES_NODE):
        vis[node].delete()
    geom = pin.buildGeomFromUrdfString(robot.model, robot.urdf, pin.GeometryType.VISUAL)
    viz = MeshcatVisualizer(robot.model, None, geom)
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName=ROBOT_NODE)
    viz.display(q)

    style = ArrowStyle.for_robot(robot)
    for name in robot.joint_names:
        draw_arrow(vis[JOINT_AXES_NODE][name], style.joint_length, style.joint_radius,
                    JOINT_AXIS_COLOR)
        label = vis[JOINT_AXES_NODE][name]["label"]
        label.set_object(label_class()(name, style.label_size))
        label.set_transform(pose([0.0, 0.0, style.label_height()], [0.0, 0.0, 1.0]))
        draw_arrow(vis[ROTOR_AXES_NODE][name], style.rotor_length, style.rotor_radius,
                    ROTOR_AXIS_COLOR)
    _place_arrows(vis, robot, arrows)

    link_geoms = tuple(tuple(g.name for g in geom.geometryObjects
                             if robot.model.frames[g.parentFrame].name == f"{name}_link")
                       for name in robot.joint_names)
    colors = {g.name: tuple(float(c) for c in g.meshColor[:3]) for g in geom.geometryObjects}
    tilt = axis_arrows(robot, q, 0.0)  # exaggeration 0: the designed rotor axes
    truth = arrows if exaggeration == 1 else axis_arrows(robot, q, 1.0)
    mis = tuple(math.degrees(math.acos(np.clip(a @ b, -1.0, 1.0)))
                for a, b in zip(tilt.rotor_axis, truth.rotor_axis))
    scene = RobotScene(viz, style, float(exaggeration), link_geoms, colors, mis)
    if camera:
        style_scene(vis)
        frame_camera(vis, scene_points(robot, q[None, :], style))
    if is_own_viewer(vis):
        vis.legend = legend_html(robot, scene)
        vis.title = f"{robot.name} - mrr-toolkit viewer"
    return scene


def _place_arrows(vis, robot, arrows: AxisArrows) -> None:
    for i, name in enumerate(robot.joint_names):
        vis[JOINT_AXES_NODE][name].set_transform(pose(arrows.joint_origin[i],
                                                       arrows.joint_axis[i]))
        vis[ROTOR_AXES_NODE][name].set_transform(pose(arrows.rotor_origin[i],
                                                       arrows.rotor_axis[i]))


def scene_points(robot, qs: np.ndarray, style: ArrowStyle) -> np.ndarray:
    """Points the camera must see: every frame origin and arrow tip over the configurations."""
    import pinocchio as pin  # noqa: PLC0415

    data = robot.model.createData()
    points = []
    for q in qs:
        pin.framesForwardKinematics(robot.model, data, q)
        points.extend(f.translation.copy() for f in data.oMf)
        a = axis_arrows(robot, q, 1.0)
        points.extend(a.joint_origin + style.joint_length * a.joint_axis)
        points.extend(a.rotor_origin + style.rotor_length * a.rotor_axis)
        points.extend(a.joint_origin + (style.label_height() + style.label_size / 4)
                      * a.joint_axis)
    return np.array(points)


def legend_html(robot, scene: RobotScene, run: Run | None = None, error_scale: float = 0.0,
                fps: float = 0.0, by_envelope: bool = False) -> str:
    """The legend overlaid on the page: colours of the arrows, exaggeration, error colouring."""
    e = html.escape

    def swatch(color: int) -> str:
        return (f'<span style="display:inline-block;width:22px;height:6px;margin-right:6px;'
                f'vertical-align:middle;background:#{color:06x}"></span>')

    lines = [f"<b>{e(robot.name)}</b>",
             f"{swatch(JOINT_AXIS_COLOR)}joint axes z<sub>j</sub> &nbsp; "
             f"{swatch(ROTOR_AXIS_COLOR)}rotor axes z<sub>mi</sub>",
             "faint where hidden by the robot"]
    tilted = [f"{n} {d:.2g}&deg;" for n, d in zip(robot.joint_names, scene.misalignment_deg)
              if d > 1e-9]
    if tilted:
        lines.append(f"rotor tilt from design drawn &times;{scene.exaggeration:g}: "
                     f"{', '.join(tilted)}")
    if run is not None:
        lines.append(f"run {run.duration:g} s at {fps:.3g} frames/s; time slider in<br>"
                     "Open Controls &gt; Animations &gt; default &gt; time")
        if error_scale > 0:
            bar = ('<span style="display:inline-block;width:60px;height:8px;margin:0 6px;'
                   'vertical-align:middle;background:linear-gradient(90deg,#bfc7d1,#ff0000)">'
                   '</span>')
            if by_envelope:
                lines.append(f"link colour: |e<sub>i</sub>| 0{bar}its certified envelope")
            else:
                lines.append(f"link colour: |e<sub>i</sub>| 0{bar}{error_scale * 1e3:.3g} mrad")
    body = "<br>".join(lines)
    return (f'<div id="mrr-legend" style="position:absolute;left:10px;top:10px;z-index:10;'
            f'padding:6px 9px;background:rgba(255,255,255,0.85);border-radius:4px;'
            f'font:12px/1.4 sans-serif;color:#222;pointer-events:none">{body}</div>')
