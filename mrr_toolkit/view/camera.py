"""The camera and the background of the Meshcat scene.

Meshcat 0.3.2's orbit controls always turn about the scene's origin, so :func:`set_camera` shifts
the whole scene (robot, grid, world axes) by ``-target`` and places the camera relative to that;
the camera node is ``/Cameras/default/rotated/<object>`` (Pinocchio 4.1's ``setCameraPosition``
does not work against Meshcat 0.3.2).
"""

from __future__ import annotations

import math

import numpy as np

BACKGROUND_TOP = (0.93, 0.95, 0.97)  # RGB 0-1, the background gradient of the page
BACKGROUND_BOTTOM = (0.60, 0.64, 0.70)
CAMERA_DIRECTION = (0.45, -1.0, 1.05)  # from the target towards the camera, world frame
CAMERA_FOV_DEG = 35.0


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


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)
