"""Show a robot in Meshcat: its URDF's visual geometry, its joint axes z_j and rotor axes z_mi.

The scene, under Meshcat's root ``/meshcat``:

* ``robot/visuals/<geometry>``: the URDF's visual cylinders in their URDF material colours, from
  Pinocchio's visual geometry model (``pinocchio.visualize.MeshcatVisualizer``);
* ``joint axes/<joint>``: one arrow per joint module along its joint axis ``z_j``, from the joint's
  origin (thick, green), with the joint's name beyond the tips of the arrows;
* ``rotor axes/<joint>``: one arrow per joint module along its rotor axis ``z_mi``, from the rotor's
  origin (thinner, longer, magenta, so that it shows past the tip of the joint arrow it overlaps).

A rotor mounted off its designed axis by an angle ``alpha`` is drawn tilted by
``exaggeration * alpha`` (about the same tilt axis), so that a misalignment of a degree, invisible at
true scale, can be seen; ``exaggeration = 1`` draws the true axis. The page carries a legend naming
the colours and the exaggeration in use; the parts of an arrow hidden inside the robot show faintly
through it. Meshcat's control panel (Open Controls > Scene > meshcat) toggles each group.

Run files
---------
A run (a simulated or measured motion) is a NumPy ``.npz`` archive, read with
``allow_pickle=False``, holding:

===============  ===========  ==========================================================
key              shape        meaning
===============  ===========  ==========================================================
``robot``        ()  str      name of the robot the run belongs to (its configuration name)
``joint_names``  (n,) str     joint module ids, base to tip, as in the robot's URDF
``t``            (N,) float   sample times [s], strictly increasing, N >= 1
``q``            (N, n) float joint angles [rad]
``e``            (N, n) float optional: tracking error q - q_ref [rad]
``envelope``     (N, n) float optional: the certified bound on |e| at each sample [rad]
===============  ===========  ==========================================================

Other keys are allowed and ignored (a simulator may store velocities or torques beside them). All
numbers must be finite. :func:`save_run` writes this format; :func:`load_run` checks it and raises
:class:`~mrr_toolkit.errors.InputFileError` naming the file and what is wrong, including a run of
another robot (robot name or joint names differ).

Playback is a ``meshcat.animation.Animation`` resampled at ``fps`` frames per second, whose clock is
the run's time shifted to start at 0; its time slider is under "Open Controls > Animations >
default > time". With the tracking error given, each output link blends from its URDF colour
(no error) to red: at its certified envelope when the run carries one (``|e_i| / E_i(t)``), else at
the largest ``|e|`` of the run, over all joints.

Camera: Meshcat 0.3.2's orbit controls always turn about the scene's origin, so :func:`set_camera`
shifts the whole scene (robot, grid, world axes) by ``-target`` and places the camera relative to
that; the camera node is ``/Cameras/default/rotated/<object>`` (Pinocchio 4.1's
``setCameraPosition`` does not work against Meshcat 0.3.2).

Server: :func:`open_viewer` runs Meshcat's ZMQ/websocket bridge in a thread of this process,
listening on 127.0.0.1 only; the page it serves adds the legend to Meshcat's own viewer page.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import errno
import functools
import html
import io
import math
import os
import socket
import sys
import threading
import time
import warnings
import webbrowser
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .cli_args import DEFAULT_PORT, HOST, add_view_arguments  # noqa: F401 - the options
from .errors import ConfigError, InputFileError, MRRError
from .files import Outputs, write_atomic_bytes
from .limits import PORT_MAX, PORT_MIN, RUN_BYTES_MAX, current, human_bytes
PORT_TRIES = 100
DEFAULT_EXAGGERATION = 10.0
DEFAULT_FPS = 30.0
MAX_FRAMES = 3600

JOINT_AXIS_COLOR = 0x1FAA3C  # green
ROTOR_AXIS_COLOR = 0xE0148C  # magenta, the family of the rotors' own URDF colour
ERROR_COLOR = (1.0, 0.0, 0.0)  # links blend towards this at the run's largest tracking error
BACKGROUND_TOP = (0.93, 0.95, 0.97)  # RGB 0-1, the background gradient of the page
BACKGROUND_BOTTOM = (0.60, 0.64, 0.70)
CAMERA_DIRECTION = (0.45, -1.0, 1.05)  # from the target towards the camera, world frame
CAMERA_FOV_DEG = 35.0
HIDDEN_ARROW_OPACITY = 0.35  # the faint copy of each arrow, seen through the links

RUN_KEYS = ("robot", "joint_names", "t", "q")
RUN_OPTIONAL_KEYS = ("e", "envelope")

ROBOT_NODE = "robot"
JOINT_AXES_NODE = "joint axes"
ROTOR_AXES_NODE = "rotor axes"


class ViewerError(MRRError, OSError):
    """The viewer's server cannot start (the port is taken or not allowed).

    Attributes:
        host: the address it tried to listen on.
        port: the port it tried.
        reason: what went wrong.
    """

    def __init__(self, host: str, port: int, reason: str):
        self.host = host
        self.port = port
        self.reason = reason
        super().__init__(f"cannot serve the viewer on http://{host}:{port}/: {reason}")


# --------------------------------------------------------------------------------------- run file
@dataclass(frozen=True)
class Run:
    """A recorded motion of a robot (see the module docstring for the file format).

    Attributes:
        robot: robot name.
        joint_names: (n,) joint module ids, base to tip.
        t: (N,) sample times [s], strictly increasing.
        q: (N, n) joint angles [rad].
        e: (N, n) tracking errors [rad], or ``None``.
        source: the file it was read from (``""`` if built in code).
        envelope: (N, n) certified bounds on |e| [rad], or ``None``.
    """

    robot: str
    joint_names: tuple[str, ...]
    t: np.ndarray
    q: np.ndarray
    e: np.ndarray | None = None
    source: str = ""
    envelope: np.ndarray | None = None

    @property
    def duration(self) -> float:
        """t[-1] - t[0] [s]."""
        return float(self.t[-1] - self.t[0])


def save_run(path: Path | str, robot: str, joint_names, t, q, e=None,
             extra: dict | None = None) -> Path:
    """Write a run file (by the rules of :class:`~mrr_toolkit.files.Outputs`: a temporary file in
    the same folder, then ``os.replace``).

    Args:
        robot: robot name.
        joint_names: (n,) joint module ids.
        t: (N,) sample times [s].
        q: (N, n) joint angles [rad].
        e: optional (N, n) tracking errors [rad].
        extra: further arrays to store by name (the viewer ignores them), e.g. torques.
    """
    path = Path(path)
    write_atomic_bytes(path, run_file_bytes(robot, joint_names, t, q, e, extra))
    return path


def run_file_bytes(robot: str, joint_names, t, q, e=None, extra: dict | None = None) -> bytes:
    """The contents of a run file (arguments as :func:`save_run`)."""
    arrays = {"robot": np.array(str(robot)), "joint_names": np.array([str(n) for n in joint_names]),
              "t": np.asarray(t, dtype=float), "q": np.asarray(q, dtype=float)}
    if e is not None:
        arrays["e"] = np.asarray(e, dtype=float)
    for key, value in (extra or {}).items():
        arrays[key] = np.asarray(value, dtype=float)
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


def load_run(path: Path | str, robot=None) -> Run:
    """Read and check a run file; with ``robot`` (a :class:`~mrr_toolkit.model.RobotModel` or
    :class:`~mrr_toolkit.config.RobotConfig`), also check that the run belongs to it."""
    path = Path(path)
    if not path.exists():
        raise InputFileError(path, "no such file, expected a run file (.npz)")
    if path.is_dir():
        raise InputFileError(path, "is a directory, expected a run file (.npz)")
    expected = (f"a run file holds {', '.join(RUN_KEYS)} and optionally "
                f"{', '.join(RUN_OPTIONAL_KEYS)}")
    if not path.is_file():
        raise InputFileError(path, "is not a regular file (a FIFO, device or socket), expected a "
                                   "run file (.npz)")
    if not zipfile.is_zipfile(path):
        raise InputFileError(path, f"is not an .npz archive (no zip directory: empty, truncated or "
                                   f"another format); {expected}")
    data = {}
    try:
        _check_run_size(path)
        with np.load(path, allow_pickle=False) as archive:
            present = set(archive.files)
            missing = [k for k in RUN_KEYS if k not in present]
            if missing:
                raise InputFileError(path, f"missing key{'s' if len(missing) > 1 else ''} "
                                           f"{', '.join(missing)}; {expected}")
            for key in (*RUN_KEYS, *RUN_OPTIONAL_KEYS):
                if key not in present:
                    continue
                try:
                    data[key] = archive[key]
                except ValueError as exc:
                    if "allow_pickle" not in str(exc):
                        raise
                    raise InputFileError(path, f"key {key} holds Python objects, which are not "
                                               f"read (no pickles); store a NumPy string or "
                                               f"number array") from None
    except InputFileError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError, OSError, ValueError, KeyError, TypeError,
            NotImplementedError, RuntimeError) as exc:  # RuntimeError: an encrypted member
        detail = str(exc).splitlines()[0] if str(exc) else exc.__class__.__name__
        raise InputFileError(path, f"is a corrupt .npz archive ({detail})") from None
    run = _check_run(path, data)
    if robot is not None:
        check_run_matches(run, robot)
    return run


def _check_run_size(path: Path) -> None:
    """Refuse a run file whose arrays the viewer reads would decompress to more than
    :data:`~mrr_toolkit.limits.RUN_BYTES_MAX`, from the zip directory and each array's header
    (before anything is allocated)."""
    from numpy.lib import format as npy_format  # noqa: PLC0415

    total = 0
    with zipfile.ZipFile(path) as archive:
        names = set(archive.namelist())
        for key in (*RUN_KEYS, *RUN_OPTIONAL_KEYS):
            member = f"{key}.npy"
            if member not in names:
                continue
            info = archive.getinfo(member)
            with archive.open(info) as fh:
                version = npy_format.read_magic(fh)
                if version == (1, 0):
                    shape, _, dtype = npy_format.read_array_header_1_0(fh)
                else:
                    shape, _, dtype = npy_format.read_array_header_2_0(fh)
            count = 1
            for dim in shape:
                count *= int(dim)
            total += max(count * dtype.itemsize, info.file_size)
    if total > RUN_BYTES_MAX:
        raise InputFileError(path, f"its arrays {', '.join(RUN_KEYS)} decompress to "
                                   f"{human_bytes(total)}: at most {human_bytes(RUN_BYTES_MAX)} "
                                   f"are read (the viewer plays at most {MAX_FRAMES} frames)")


def _check_run(path: Path, data: dict) -> Run:
    def fail(reason: str):
        raise InputFileError(path, reason)

    name = data["robot"]
    if name.dtype.kind != "U" or name.ndim != 0:
        fail(f"key robot must be one string, found {_describe(name)}")
    names = data["joint_names"]
    if names.dtype.kind != "U" or names.ndim != 1 or names.size == 0:
        fail(f"key joint_names must be a non-empty 1-D array of strings, found {_describe(names)}")
    n = names.size
    if n > current().max_modules:
        fail(f"key joint_names lists {n} joints: at most {current().max_modules} modules "
             f"(raise it with --max-modules N)")
    arrays = {}
    for key in ("t", "q", "e", "envelope"):
        if key not in data:
            continue
        a = data[key]
        if a.dtype.kind not in "fiu":
            fail(f"key {key} must hold numbers, found {_describe(a)}")
        arrays[key] = a.astype(float)
    t = arrays["t"]
    if t.ndim != 1 or t.size == 0:
        fail(f"key t must be a non-empty 1-D array of times [s], found shape {t.shape}")
    N = t.size
    for key in ("q", "e", "envelope"):
        if key in arrays and arrays[key].shape != (N, n):
            fail(f"key {key} has shape {arrays[key].shape}, expected (N, n) = ({N}, {n}) from t "
                 f"and joint_names")
    for key, a in arrays.items():
        if not np.all(np.isfinite(a)):
            bad = np.argwhere(~np.isfinite(a))[0]
            fail(f"key {key} holds a non-finite value at index {tuple(int(i) for i in bad)}")
    if N > 1 and not np.all(np.diff(t) > 0):
        k = int(np.argmax(np.diff(t) <= 0))
        fail(f"key t must be strictly increasing, but t[{k + 1}] = {t[k + 1]:g} s follows "
             f"t[{k}] = {t[k]:g} s")
    if "envelope" in arrays and np.any(arrays["envelope"] < 0):
        fail("key envelope holds a negative bound")
    return Run(str(name), tuple(str(x) for x in names), t, arrays["q"], arrays.get("e"),
               str(path), arrays.get("envelope"))


def check_run_matches(run: Run, robot) -> None:
    """Raise :class:`InputFileError` unless ``run`` belongs to ``robot`` (name and joint names)."""
    names = tuple(robot.joint_names)
    if run.robot != robot.name:
        raise InputFileError(run.source, f"is a run of robot {run.robot!r}, but the robot shown is "
                                         f"{robot.name!r}")
    if run.joint_names != names:
        raise InputFileError(run.source, f"has joint names {list(run.joint_names)}, but robot "
                                         f"{robot.name!r} has {list(names)}")


def _describe(a: np.ndarray) -> str:
    return f"dtype {a.dtype} shape {a.shape}"


# ----------------------------------------------------------------------------------- axis arrows
@dataclass(frozen=True)
class AxisArrows:
    """Where the joint and rotor axis arrows are drawn, in the world frame, at one configuration.

    Attributes:
        joint_origin: (n, 3) origin of each joint frame [m].
        joint_axis: (n, 3) unit joint axes z_j.
        rotor_origin: (n, 3) origin of each rotor frame [m].
        rotor_axis: (n, 3) unit rotor axes as drawn: the actual z_mi with its tilt from the designed
            axis multiplied by ``exaggeration``.
        exaggeration: that factor (1 = the actual axis).
    """

    joint_origin: np.ndarray
    joint_axis: np.ndarray
    rotor_origin: np.ndarray
    rotor_axis: np.ndarray
    exaggeration: float


def axis_arrows(robot, q, exaggeration: float = DEFAULT_EXAGGERATION) -> AxisArrows:
    """The arrows of joint axes z_j and rotor axes z_mi of ``robot`` at ``q`` (n,) [rad].

    From Pinocchio's frames: ``z_j = R_world_housing @ axis_j`` (the joint axis is given in the
    housing frame), the actual rotor axis is the z axis of the rotor's joint frame, and the designed
    rotor axis is ``R_world_housing @ rotor.axis``. The drawn rotor axis is the designed one turned
    towards the actual one by ``exaggeration`` times the angle between them.
    """
    import pinocchio as pin  # noqa: PLC0415

    if not (math.isfinite(exaggeration) and exaggeration >= 0):
        raise ConfigError(None, "exaggeration", exaggeration, "a finite factor >= 0 (1 = true "
                                                              "scale)")
    q = _check_q(robot, q)
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    n = robot.n
    joint_origin, joint_axis = np.empty((n, 3)), np.empty((n, 3))
    rotor_origin, rotor_axis = np.empty((n, 3)), np.empty((n, 3))
    for i, (ix, module) in enumerate(zip(robot.index, robot.modules)):
        R_world_housing = data.oMf[ix.housing_frame].rotation
        joint_origin[i] = data.oMf[ix.housing_frame].translation
        joint_axis[i] = _unit(R_world_housing @ np.asarray(module.joint.axis, float))
        world_rotor = data.oMi[ix.rotor_joint_id]
        rotor_origin[i] = world_rotor.translation
        actual = _unit(world_rotor.rotation[:, 2])
        designed = _unit(R_world_housing @ np.asarray(module.rotor.axis, float))
        rotor_axis[i] = _exaggerate_tilt(designed, actual, exaggeration)
    return AxisArrows(joint_origin, joint_axis, rotor_origin, rotor_axis, float(exaggeration))


def _exaggerate_tilt(designed: np.ndarray, actual: np.ndarray, factor: float) -> np.ndarray:
    """``designed`` turned towards ``actual`` (both unit) by ``factor`` times their angle."""
    cross = np.cross(designed, actual)
    s, c = np.linalg.norm(cross), float(designed @ actual)
    angle = math.atan2(s, c)
    if s < 1e-12:  # aligned (or exactly opposite: nothing to exaggerate)
        return actual.copy()
    from .catalog import axis_angle_to_matrix  # noqa: PLC0415

    return _unit(axis_angle_to_matrix(cross / s, factor * angle) @ designed)


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _check_q(robot, q) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    if q.shape != (robot.n,) or not np.all(np.isfinite(q)):
        raise ConfigError(None, "q", q.tolist(), f"{robot.n} finite joint angles [rad] for "
                                                 f"{', '.join(robot.joint_names)}")
    return q


@dataclass(frozen=True)
class ArrowStyle:
    """Sizes of the axis arrows [m], scaled to the robot.

    Attributes:
        joint_length, rotor_length: arrow lengths, head included.
        joint_radius, rotor_radius: shaft radii.
        label_size: side of the square holding a joint's name, beyond the arrows' tips.
    """

    joint_length: float
    rotor_length: float
    joint_radius: float
    rotor_radius: float
    label_size: float

    def label_height(self) -> float:
        """Where a joint's name sits on its joint axis, from the joint's origin [m]."""
        return self.rotor_length + 0.12 * self.joint_length

    @classmethod
    def for_robot(cls, robot) -> ArrowStyle:
        """Joint arrows a fifth of the robot's reach at q = 0 (less for many joints, at least three
        link radii), rotor arrows 1.6 times as long and about half as thick, labels 6 % of the
        reach."""
        import pinocchio as pin  # noqa: PLC0415

        data = robot.model.createData()
        pin.framesForwardKinematics(robot.model, data, np.zeros(robot.model.nq))
        points = np.array([f.translation for f in data.oMf])
        reach = float(np.max(np.linalg.norm(points - points[0], axis=1)))
        link_radius = max(max(m.geometry.radius for m in robot.modules), 0.01)
        length = max(0.2 * reach / max(1.0, math.sqrt(robot.n / 3)), 3.0 * link_radius)
        radius = length / 45
        return cls(length, 1.6 * length, radius, 0.55 * radius, 0.06 * reach)


# --------------------------------------------------------------------------------------- drawing
def _pose(origin: np.ndarray, z_axis: np.ndarray) -> np.ndarray:
    """4x4 transform whose z axis is ``z_axis`` and whose origin is ``origin``."""
    from .catalog import rotation_z_to  # noqa: PLC0415

    T = np.eye(4)
    T[:3, :3] = rotation_z_to(np.asarray(z_axis, float))
    T[:3, 3] = origin
    return T


def _placed_cylinder(length: float, radius_top: float, radius_bottom: float, z0: float):
    """A Meshcat cylinder along the local z axis from z0 to z0 + length (Meshcat's is along y)."""
    import meshcat.geometry as mg  # noqa: PLC0415

    M = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, z0 + length / 2], [0, 0, 0, 1]])
    # Meshcat flattens the intrinsic transform row by row, three.js reads it column by column.
    cls = type("PlacedCylinder", (mg.Cylinder,), {"intrinsic_transform": lambda self: M.T})
    cyl = cls(length, radiusTop=radius_top, radiusBottom=radius_bottom)
    cyl.radialSegments = 24
    return cyl


def _draw_arrow(node, length: float, radius: float, color: int) -> None:
    """An arrow along the local +z axis of ``node``: shaft and cone head, ``length`` in all.

    Drawn twice: solid where nothing is in front of it, and as a faint copy where the robot hides
    it (inside a housing, say). Both go in three.js's transparent pass, after the opaque robot: the
    faint copies first, with no depth test, then the solid arrows, depth-tested, over them.
    """
    import meshcat.geometry as mg  # noqa: PLC0415

    head = min(0.22 * length, 9 * radius)
    parts = {"shaft": (length - head, radius, radius, 0.0),
             "head": (head, 0.0, 2.6 * radius, length - head)}
    solid = mg.MeshLambertMaterial(color=color, transparent=True, opacity=1.0)
    hidden = mg.MeshBasicMaterial(color=color, opacity=HIDDEN_ARROW_OPACITY, depthTest=False,
                                  depthWrite=False)
    for part, (h, r_top, r_bottom, z0) in parts.items():
        for name, material, order in ((part, solid, 2), (f"{part} (hidden)", hidden, 1)):
            mesh = _ordered_mesh_class()(_placed_cylinder(h, r_top, r_bottom, z0), material, order)
            node[name].set_object(mesh)


@functools.cache
def _ordered_mesh_class():
    import meshcat.geometry as mg  # noqa: PLC0415

    class OrderedMesh(mg.Mesh):
        """A mesh with a three.js ``renderOrder`` (Meshcat's set_property lowercases its keys, so
        the order goes into the object itself)."""

        def __init__(self, geometry, material, render_order: int):
            super().__init__(geometry, material)
            self.render_order = render_order

        def lower(self):
            data = super().lower()
            data["object"]["renderOrder"] = self.render_order
            return data

    return OrderedMesh


@functools.cache
def _label_class():
    import meshcat.geometry as mg  # noqa: PLC0415

    class SpriteMaterial(mg.GenericMaterial):
        _type = "SpriteMaterial"

    class Scaled(mg.Box):
        """A placeholder geometry (sprites have none) carrying the sprite's size as a scale."""

        def __init__(self, size: float):
            super().__init__([1.0, 1.0, 1.0])
            self.size = size

        def intrinsic_transform(self):
            return np.diag([self.size, self.size, self.size, 1.0])

    class Label(mg.Object):
        """A text that always faces the camera and is drawn over everything (a three.js sprite
        with Meshcat's "_text" canvas texture: black text centred in a square)."""

        _type = "Sprite"

        def __init__(self, text: str, size: float):
            texture = mg.GenericTexture({"type": "_text", "text": text, "font_size": 110,
                                         "font_face": "sans-serif"})
            material = SpriteMaterial(map=texture, transparent=True, depthTest=False,
                                      depthWrite=False)
            super().__init__(Scaled(size), material)

        def lower(self):
            data = super().lower()
            data["object"]["renderOrder"] = 3
            return data

    return Label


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
    from pinocchio.visualize import MeshcatVisualizer  # noqa: PLC0415

    q = np.zeros(robot.n) if q is None else _check_q(robot, q)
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
        _draw_arrow(vis[JOINT_AXES_NODE][name], style.joint_length, style.joint_radius,
                    JOINT_AXIS_COLOR)
        label = vis[JOINT_AXES_NODE][name]["label"]
        label.set_object(_label_class()(name, style.label_size))
        label.set_transform(_pose([0.0, 0.0, style.label_height()], [0.0, 0.0, 1.0]))
        _draw_arrow(vis[ROTOR_AXES_NODE][name], style.rotor_length, style.rotor_radius,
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
        frame_camera(vis, _scene_points(robot, q[None, :], style))
    if _own(vis):
        vis.legend = legend_html(robot, scene)
        vis.title = f"{robot.name} - mrr-toolkit viewer"
    return scene


def _place_arrows(vis, robot, arrows: AxisArrows) -> None:
    for i, name in enumerate(robot.joint_names):
        vis[JOINT_AXES_NODE][name].set_transform(_pose(arrows.joint_origin[i],
                                                       arrows.joint_axis[i]))
        vis[ROTOR_AXES_NODE][name].set_transform(_pose(arrows.rotor_origin[i],
                                                       arrows.rotor_axis[i]))


def _scene_points(robot, qs: np.ndarray, style: ArrowStyle) -> np.ndarray:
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
    frame_camera(vis, _scene_points(robot, qs[:: max(1, frames // 60)], scene.style))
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
                    _pose(arrows.joint_origin[i], arrows.joint_axis[i]))
                frame[ROTOR_AXES_NODE][name].set_transform(
                    _pose(arrows.rotor_origin[i], arrows.rotor_axis[i]))
            if error_scale > 0:
                for i, names in enumerate(scene.link_geometries):
                    s = min(1.0, es[k, i] / error_scale)
                    for g in names:
                        rgb = (1 - s) * np.array(scene.base_colors[g]) + s * np.array(ERROR_COLOR)
                        frame[f"{ROBOT_NODE}/visuals/{g}/<object>"].set_property(
                            "material.color", "color", [float(c) for c in rgb])
    vis.set_animation(anim, play=play, repetitions=1)
    if _own(vis):
        vis.legend = legend_html(robot, scene, run, error_scale, rate, by_envelope)
        vis.title = f"{robot.name}: run of {run.duration:g} s - mrr-toolkit viewer"
    return scene


# ---------------------------------------------------------------------------------------- camera
def set_camera(vis, target, eye, fov_deg: float = CAMERA_FOV_DEG) -> None:
    """Look from ``eye`` (3,) at ``target`` (3,) [m, world frame], vertical field of view
    ``fov_deg`` [deg].

    Meshcat 0.3.2's orbit controls turn about the scene origin, so the scene (``/meshcat``, the grid
    and the world axes) is shifted by ``-target`` and the camera placed at ``eye - target``. The
    camera node's frame is y-up: a world point (x, y, z) is (x, z, -y) there.
    """
    target = np.asarray(target, float)
    eye = np.asarray(eye, float)
    shift = np.eye(4)
    shift[:3, 3] = -target
    vis["/meshcat"].set_transform(shift)
    vis["/Axes"].set_transform(shift)
    grid = shift.copy()  # Meshcat's grid lies in its x-z plane, turned into the floor
    grid[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    vis["/Grid"].set_transform(grid)
    d = eye - target
    camera = vis["/Cameras/default/rotated/<object>"]
    camera.set_property("position", [float(d[0]), float(d[2]), float(-d[1])])
    camera.set_property("fov", float(fov_deg))


def frame_camera(vis, points: np.ndarray, direction=CAMERA_DIRECTION,
                 fov_deg: float = CAMERA_FOV_DEG, aspect: float = 1.4):
    """Aim the camera along ``-direction`` so that ``points`` (M, 3) [m] fill the view.

    ``aspect`` is the smallest page width/height it must fit. The target is the centre of the
    points' extent across the view; the distance makes that extent fit the field of view, plus
    half the depth extent (perspective makes near points look larger). Returns (target, eye).
    """
    points = np.asarray(points, float)
    back = _unit(np.asarray(direction, float))  # from the target towards the camera
    right = np.cross(-back, [0.0, 0.0, 1.0])
    right = _unit(right if np.linalg.norm(right) > 1e-9 else np.array([1.0, 0.0, 0.0]))
    up = np.cross(right, -back)
    centre = points.mean(axis=0)
    x, y, z = ((points - centre) @ axis for axis in (right, up, back))
    target = centre + right * (x.max() + x.min()) / 2 + up * (y.max() + y.min()) / 2
    half_w = max((x.max() - x.min()) / 2, 0.02)
    half_h = max((y.max() - y.min()) / 2, 0.02)
    tan_v = math.tan(math.radians(fov_deg) / 2)
    distance = 1.1 * max(half_h / tan_v, half_w / (tan_v * aspect)) + (z.max() - z.min()) / 2
    target = target + back * (z.max() + z.min()) / 2
    eye = target + distance * back
    set_camera(vis, target, eye, fov_deg)
    return target, eye


def style_scene(vis) -> None:
    """A light background and no world-axes helper (its green would read as a joint axis)."""
    vis["/Background"].set_property("top_color", list(BACKGROUND_TOP))
    vis["/Background"].set_property("bottom_color", list(BACKGROUND_BOTTOM))
    vis["/Axes"].set_property("visible", False)


# ---------------------------------------------------------------------------------------- legend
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


# ---------------------------------------------------------------------------------------- server
_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title></head>
<body>
<div id="meshcat-pane"></div>
{script}
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
{start}
</script>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
</style>
{legend}
</body>
</html>
"""

_CONNECT = """try { viewer.connect(); } catch (e) { console.info("not connected to the server: ", e); }"""

# The scene of a static page, applied in order and synchronously (Meshcat's own static page fetches
# one data: URL per command, whose completion order is not guaranteed).
_REPLAY = """(function () {{
  var commands = [{commands}];
  for (var i = 0; i < commands.length; i++) {{
    var text = atob(commands[i]), bytes = new Uint8Array(text.length);
    for (var k = 0; k < text.length; k++) {{ bytes[k] = text.charCodeAt(k); }}
    viewer.handle_command_bytearray(bytes);
  }}
}})();"""


def _scene_commands(tree) -> list[bytes]:
    """The stored scene as Meshcat commands: every node's object, properties and transform, then
    the animations.

    Meshcat's bridge sends a node's animation where the tree walk meets it, and the animation is
    stored at the root, so a browser would bind the animation's tracks to placeholder groups that
    the objects sent after it replace (their material tracks then animate nothing).
    """
    from meshcat.servers.tree import walk  # noqa: PLC0415

    scene, animations = [], []
    for node in walk(tree):
        if node.object is not None:
            scene.append(node.object)
        scene.extend(node.properties)
        if node.transform is not None:
            scene.append(node.transform)
        if node.animation is not None:
            animations.append(node.animation)
    return scene + animations


def static_page(commands: list[bytes], legend: str, title: str = "mrr-toolkit viewer") -> str:
    """One self-contained HTML page: Meshcat's viewer script, the scene commands, the legend."""
    import base64  # noqa: PLC0415

    from meshcat.servers.zmqserver import VIEWER_ROOT  # noqa: PLC0415

    script = (Path(VIEWER_ROOT) / "main.min.js").read_text(encoding="utf-8")
    encoded = ",\n".join(f'"{base64.b64encode(c).decode("ascii")}"' for c in commands)
    # "</script" inside the inlined viewer script would end the element early
    script = script.replace("</script", "<\\/script")
    return _PAGE.format(script=f"<script>\n{script}\n</script>",
                        start=_REPLAY.format(commands=encoded), legend=legend,
                        title=html.escape(title))


def _make_bridge(sockets, page_state: dict):
    """Meshcat's ZMQ/websocket bridge, listening on ``sockets`` (bound to 127.0.0.1) and on a ZMQ
    port of 127.0.0.1 chosen by the system; its pages carry ``page_state['legend']``."""
    import tornado.httpserver  # noqa: PLC0415
    import tornado.ioloop  # noqa: PLC0415
    import tornado.web  # noqa: PLC0415
    import zmq  # noqa: PLC0415

    with warnings.catch_warnings():  # it imports zmq.eventloop.ioloop, deprecated since pyzmq 17
        warnings.simplefilter("ignore", DeprecationWarning)
        from meshcat.servers import zmqserver as zs  # noqa: PLC0415

    class QuietSocket(zs.WebSocketHandler):
        """Meshcat's websocket handler without its prints on every connection."""

        def open(self):
            self.bridge.websocket_pool.add(self)
            self.bridge.send_scene(self)

        def on_close(self):
            self.bridge.websocket_pool.discard(self)

    class Page(tornado.web.RequestHandler):
        def get(self):
            self.set_header("Cache-Control", "no-store")
            self.write(_PAGE.format(script='<script src="main.min.js"></script>', start=_CONNECT,
                                    legend=page_state["legend"],
                                    title=html.escape(page_state["title"])))

    class NoIcon(tornado.web.RequestHandler):
        def get(self):
            self.set_status(204)

    class Bridge(zs.ZMQWebSocketBridge):
        def __init__(self):  # noqa: D107 - replaces the parent's, which listens on every address
            self.host = HOST
            self.websocket_pool = set()
            self.tree = zs.SceneTree()
            self.ioloop = tornado.ioloop.IOLoop.current()
            self.app = tornado.web.Application([
                (r"/static/(?:index\.html)?", Page),
                (r"/static/(.*)", zs.StaticFileHandlerNoCache, {"path": zs.VIEWER_ROOT}),
                (r"/", QuietSocket, {"bridge": self}),
                (r"/favicon\.ico", NoIcon),
            ])
            self.http = tornado.httpserver.HTTPServer(self.app)
            self.http.add_sockets(sockets)
            self.zmq_socket, self.zmq_stream, _ = self.setup_zmq(f"tcp://{HOST}:*")
            self.zmq_url = self.zmq_socket.getsockopt_string(zmq.LAST_ENDPOINT)
            port = sockets[0].getsockname()[1]
            self.web_url = f"http://{HOST}:{port}/static/"

        def send_scene(self, websocket):
            for command in _scene_commands(self.tree):
                websocket.write_message(command, binary=True)

        def handle_zmq(self, frames):
            if frames[0] == b"get_scene":
                page = static_page(_scene_commands(self.tree), page_state["legend"],
                                   page_state["title"])
                self.zmq_socket.send(page.encode("utf-8"))
            else:
                super().handle_zmq(frames)

        async def shutdown(self):
            """Stop listening, close every connection, then stop the loop."""
            self.http.stop()
            for websocket in list(self.websocket_pool):
                websocket.close()
            try:
                await asyncio.wait_for(self.http.close_all_connections(), timeout=2.0)
            finally:
                self.ioloop.stop()

        def close(self):
            self.zmq_stream.close()
            self.zmq_socket.close(linger=0)

    return Bridge()


def _bind(port: int | None):
    """Listening sockets on 127.0.0.1: ``port``, or the first free one from DEFAULT_PORT if None."""
    import tornado.netutil  # noqa: PLC0415

    if port is None:
        for candidate in range(DEFAULT_PORT, DEFAULT_PORT + PORT_TRIES):
            try:
                return tornado.netutil.bind_sockets(candidate, address=HOST, family=socket.AF_INET)
            except OSError as exc:
                if exc.errno != errno.EADDRINUSE:
                    raise ViewerError(HOST, candidate, exc.strerror or str(exc)) from None
        raise ViewerError(HOST, DEFAULT_PORT, f"ports {DEFAULT_PORT}-{DEFAULT_PORT + PORT_TRIES - 1}"
                                              " are all in use; choose one with --port")
    if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
        raise ConfigError(None, "port", port, "a TCP port number 0-65535 (0 = any free port)")
    try:
        return tornado.netutil.bind_sockets(port, address=HOST, family=socket.AF_INET)
    except OSError as exc:
        if exc.errno == errno.EADDRINUSE:
            reason = "the port is already in use; choose another with --port, or omit --port"
        elif exc.errno == errno.EACCES:
            reason = "permission denied (ports below 1024 need privileges); choose another port"
        else:
            reason = exc.strerror or str(exc)
        raise ViewerError(HOST, port, reason) from None


class _Server:
    """The bridge's thread: it owns an asyncio loop, the bridge and its sockets."""

    def __init__(self, port: int | None):
        sockets = _bind(port)
        self.page_state = {"legend": "", "title": "mrr-toolkit viewer"}
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self.bridge = None
        self._thread = threading.Thread(target=self._run, args=(sockets,), name="meshcat-bridge",
                                        daemon=True)
        self._thread.start()
        self._ready.wait()
        if self._error is not None:
            for s in sockets:
                s.close()
            raise self._error

    def _run(self, sockets) -> None:
        loop = asyncio.new_event_loop()
        asyncio.set_event_loop(loop)
        try:
            self.bridge = _make_bridge(sockets, self.page_state)
        except Exception as exc:  # noqa: BLE001 - handed to the opening thread, which raises it
            self._error = exc
            self._ready.set()
            loop.close()
            return
        self._ready.set()
        try:
            self.bridge.ioloop.start()
        finally:
            self.bridge.close()
            for s in sockets:
                s.close()
            loop.close()

    def stop(self) -> None:
        if self._thread.is_alive():
            self.bridge.ioloop.add_callback(self.bridge.shutdown)
            self._thread.join(timeout=10)


@functools.cache
def _viewer_class():
    import meshcat  # noqa: PLC0415

    class _Viewer(meshcat.Visualizer):
        """A ``meshcat.Visualizer`` with its own server on 127.0.0.1 (see :func:`open_viewer`).

        Close it (or use it as a context manager) to stop the server.
        """

        __slots__ = ("_server",)

        def __init__(self, server: _Server):
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                window = meshcat.visualizer.ViewerWindow(server.bridge.zmq_url, False, None)
            super().__init__(window=window)
            self._server = server

        @property
        def legend(self) -> str:
            """HTML overlaid on the served page and on exported files."""
            return self._server.page_state["legend"]

        @legend.setter
        def legend(self, text: str) -> None:
            self._server.page_state["legend"] = text

        @property
        def title(self) -> str:
            """The page's title (the robot, and the run when one plays)."""
            return self._server.page_state["title"]

        @title.setter
        def title(self, text: str) -> None:
            self._server.page_state["title"] = text

        def url(self) -> str:
            return self._server.bridge.web_url

        @property
        def port(self) -> int:
            return int(self.url().rsplit(":", 1)[1].split("/")[0])

        def close(self) -> None:
            """Stop the server and close the connection to it (idempotent)."""
            with contextlib.suppress(Exception):
                self.window.zmq_socket.close(linger=0)
            self._server.stop()

        def __enter__(self):
            return self

        def __exit__(self, *exc) -> None:
            self.close()

    return _Viewer


def _own(vis) -> bool:
    """Whether ``vis`` came from :func:`open_viewer` (and so has a page legend)."""
    return _viewer_class.cache_info().currsize > 0 and isinstance(vis, _viewer_class())


def open_viewer(port: int | None = None):
    """Start a Meshcat server on 127.0.0.1 and connect to it.

    Args:
        port: web port; ``None``: the first free one from 7000; ``0``: any free port.

    Returns:
        a ``meshcat.Visualizer`` subclass with ``.url()``, ``.port``, ``.legend`` and
        ``.close()``; usable as a context manager.

    Raises:
        ViewerError: the port is in use or not allowed (one line, an :class:`MRRError`).
    """
    server = _Server(port)
    try:
        return _viewer_class()(server)
    except BaseException:
        server.stop()
        raise


def export_html(path: Path | str, vis) -> Path:
    """Write the scene of ``vis`` (with its animation, if any) as one self-contained HTML file.

    ``vis.static_html()`` of a viewer from :func:`open_viewer`: Meshcat's viewer script, the scene
    and the legend in one page that fetches nothing, so it plays from a file:// URL with no server
    and no network. Written by the rules of :class:`~mrr_toolkit.files.Outputs`.
    """
    path = Path(path)
    write_atomic_bytes(path, vis.static_html().encode("utf-8"))
    return path


def check_port(port: int | None) -> None:
    """Refuse a web port outside 0..65535 (0: any free port; ``None``: the first free one from
    the default)."""
    if port is not None and not PORT_MIN <= port <= PORT_MAX:
        raise ConfigError(None, "--port", port, f"a TCP port is from {PORT_MIN} to {PORT_MAX}")


# ------------------------------------------------------------------------------------------- CLI
def _has_display() -> bool:
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def view_command(config: str | None, catalog: str | None, run: str | None, export: str | None,
                 no_open: bool, port: int | None,
                 exaggeration: float = DEFAULT_EXAGGERATION) -> int:
    """``mrr-config view``: show the robot (or play ``run``) in Meshcat.

    With ``export``, writes the self-contained page and returns. Otherwise prints the URL, opens a
    browser (unless ``no_open`` or there is no display) and serves until Ctrl-C, which stops the
    server; returns 0. Bad input raises :class:`MRRError` (the CLI prints one line, exit code 2).
    """
    from .commands import load_robot  # noqa: PLC0415
    from .model import RobotModel  # noqa: PLC0415
    from .resources import resolve_config  # noqa: PLC0415

    check_port(port)
    with Outputs([resolve_config(config), catalog, run]) as outputs:
        slot = outputs.file("--export", export, "HTML page")
        config_obj = load_robot(config, catalog)
        recorded = load_run(run, config_obj) if run is not None else None
        robot = RobotModel.from_config(config_obj)
        with open_viewer(port) as vis:
            if recorded is not None:
                animate_run(vis, robot, recorded, exaggeration=exaggeration)
            else:
                show_robot(vis, robot, exaggeration=exaggeration)
            if slot is not None:
                outputs.put(slot, vis.static_html())
                outputs.commit()
                if export != "-":
                    print(f"wrote {export}")
                return 0
            url = vis.url()
            print(f"viewer of {robot.name} at {url} (Ctrl-C to stop)", flush=True)
            if not no_open and _has_display():
                webbrowser.open(url, new=2)
            try:
                while True:
                    time.sleep(0.2)
            except KeyboardInterrupt:
                print("viewer stopped")
    return 0
