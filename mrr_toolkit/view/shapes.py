"""The Meshcat objects of the scene: axis arrows (shaft and head, with a faint copy seen through
the robot), and joint labels that face the camera."""

from __future__ import annotations

import functools

import numpy as np

JOINT_AXIS_COLOR = 0x1FAA3C  # green
ROTOR_AXIS_COLOR = 0xE0148C  # magenta, the family of the rotors' own URDF colour
HIDDEN_ARROW_OPACITY = 0.35  # the faint copy of each arrow, seen through the links


def pose(origin: np.ndarray, z_axis: np.ndarray) -> np.ndarray:
    """4x4 transform whose z axis is ``z_axis`` and whose origin is ``origin``."""
    from ..catalog import rotation_z_to  # noqa: PLC0415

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


def draw_arrow(node, length: float, radius: float, color: int) -> None:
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
def label_class():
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

