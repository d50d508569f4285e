"""Collision layout: where each module's collision cylinder sits so that adjacent modules never
touch, at any joint angle.

Every body of the robot (the base with the rigid modules on it, then each joint module's output
link with the rigid modules after it) gets one cylinder per module. Across joint i (axis ``a``
through the joint origin ``O``, both in the world at q = 0) the layout keeps a plane normal to
the axis between the two bodies::

    max over the parent body of a . (x - O)  +  CLEARANCE  <=  min over the child body of a . (x - O)

Turning joint i rotates the child about ``a``, which leaves ``a . (x - O)`` unchanged: the plane
separates the two bodies at every configuration, so an adjacent pair can never collide. The
child body's cylinders are moved along ``a`` (by the smallest shift that makes room) and the
move is carried by the cylinder's origin only: the kinematics (joint frames, flanges, inertias)
never change. Rotors carry no collision geometry (they sit inside their housing).

This is the usual offset build of a real modular arm (each output link stacked beside the
housing it leaves). Non-adjacent bodies can still meet at some configurations, as real ones do;
the tests check that none meet at q = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .catalog import Kind, rpy_to_matrix

#: Gap kept between adjacent bodies along the joint axis [m].
CLEARANCE = 0.005


@dataclass(frozen=True)
class Cylinder:
    """A cylinder from ``start`` to ``end`` (3,) [m] of ``radius`` [m], in some frame."""

    start: np.ndarray
    end: np.ndarray
    radius: float

    def extent(self, a: np.ndarray) -> tuple[float, float]:
        """(min, max) of ``a . x`` over the solid cylinder, for a unit vector ``a``."""
        u = self.end - self.start
        length = float(np.linalg.norm(u))
        cos = float(a @ u) / length if length > 0 else 1.0
        r = self.radius * math.sqrt(max(0.0, 1.0 - cos * cos))
        lo = min(float(a @ self.start), float(a @ self.end))
        hi = max(float(a @ self.start), float(a @ self.end))
        return lo - r, hi + r

    def moved(self, s: np.ndarray) -> Cylinder:
        return Cylinder(self.start + s, self.end + s, self.radius)

    def transformed(self, R: np.ndarray, p: np.ndarray) -> Cylinder:
        return Cylinder(R @ self.start + p, R @ self.end + p, self.radius)


@dataclass(frozen=True)
class ModuleShape:
    """The collision cylinder of one module in its own frame, after the layout.

    Attributes:
        module: module id (``"payload"`` for the payload).
        local: the cylinder in the module's frame (the housing frame of a joint module) [m].
        body: index of the rigid body it belongs to (0 = base, k = after the k-th joint).
        shift: (3,) the move applied along the joint axis, in the module's frame [m].
    """

    module: str
    local: Cylinder
    body: int
    shift: np.ndarray


def _transform(xyz, rpy) -> tuple[np.ndarray, np.ndarray]:
    return rpy_to_matrix(rpy), np.array(xyz, dtype=float)


def _compose(A, B):
    return A[0] @ B[0], A[0] @ B[1] + A[1]


def segment(xyz, fallback_length: float, radius: float) -> Cylinder:
    """A tube of ``radius`` from the frame origin to ``xyz``; along z, centred, if xyz is 0."""
    v = np.array(xyz, dtype=float)
    if float(np.linalg.norm(v)) < 1e-9:
        half = np.array([0.0, 0.0, fallback_length / 2])
        return Cylinder(-half, half, radius)
    return Cylinder(np.zeros(3), v, radius)


def base_cylinder(datasheet) -> Cylinder:
    """The base's pedestal: below its flange, along the base z axis."""
    g = datasheet.geometry
    fz = datasheet.flange.xyz[2] if datasheet.flange.xyz[2] > 0 else g.length
    return Cylinder(np.array([0.0, 0.0, fz - g.length]), np.array([0.0, 0.0, fz]), g.radius)


def payload_radius(mass: float) -> float:
    """Radius [m] of the sphere-sized cylinder drawn for a payload of ``mass`` [kg]."""
    return max(0.02, (mass / 8000.0 * 3 / (4 * math.pi)) ** (1 / 3))


def layout(config) -> tuple[ModuleShape, ...]:
    """The collision cylinder of every module (and the payload) of ``config``, laid out so that
    each joint's plane separates its two bodies (see the module docstring)."""
    frames, locals_, bodies, axes = [], [], [], []
    flange = (np.eye(3), np.zeros(3))
    body = 0
    for m in config.modules:
        d = m.datasheet
        if m.kind is Kind.BASE:
            frame = (np.eye(3), np.zeros(3))
            cyl = base_cylinder(d)
        else:
            frame = _compose(flange, _transform(m.mount.xyz, m.mount.rpy))
            radius = d.geometry.radius
            cyl = segment(d.flange.xyz, d.geometry.length, radius)
        if m.kind is Kind.JOINT:
            body += 1
            axes.append((frame[0] @ np.array(d.joint.axis, dtype=float), frame[1].copy()))
        frames.append(frame)
        locals_.append((m.id, cyl))
        bodies.append(body)
        flange = _compose(frame, _transform(d.flange.xyz, d.flange.rpy))
    if config.payload is not None:
        p = config.payload
        r = payload_radius(p.mass)
        c = np.array(p.com, dtype=float)
        frames.append(flange)
        locals_.append(("payload", Cylinder(c - [0, 0, r], c + [0, 0, r], r)))
        bodies.append(body)

    world = [c.transformed(*f) for (_, c), f in zip(locals_, frames)]
    shifts = [np.zeros(3) for _ in world]
    for k in range(1, body + 1):
        a, O = axes[k - 1]
        a = a / np.linalg.norm(a)
        parent = [world[i].moved(shifts[i]) for i in range(len(world)) if bodies[i] == k - 1]
        child = [i for i in range(len(world)) if bodies[i] == k]
        top = max((c.extent(a)[1] for c in parent), default=float(a @ O))
        bottom = min(world[i].extent(a)[0] for i in child)
        move = max(0.0, top + CLEARANCE - bottom)
        for i in child:
            shifts[i] = move * a
    return tuple(ModuleShape(name, cyl, b, frames[i][0].T @ shifts[i])
                 for i, ((name, cyl), b) in enumerate(zip(locals_, bodies)))
