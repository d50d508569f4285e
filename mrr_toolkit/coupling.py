"""The coupling terms of eq. (3): ``z_mi^T z_j`` (j < i) and ``z_mi^T (z_k x z_j)`` (k < j < i).

``z_j`` is the unit axis of joint j, ``z_mi`` the unit axis of rotor i, which sits on link i-1.
Both are unit vectors, so each term lies in [-1, 1] (Property 1); they vary with the configuration
of the joints between them, which is what makes a modular robot's reconfiguration matter.

Two independent computations:

* :func:`coupling_terms`: batched over many configurations, from the kinematic chain of housing
  frames (constant placements read once off the Pinocchio model at q = 0, then numpy);
* :func:`coupling_from_dynamics`: from the expanded model's dynamics at one configuration: the
  rotor rows of its mass matrix are ``I_mi z_mi^T z_j``, and its inverse dynamics at zero
  acceleration with the velocities of a pair of joints set gives ``I_mi z_mi^T (z_k x z_j)``.

Frames are named by both ends: ``R_world_housing`` is the rotation of a housing frame in the world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

from .model import RobotModel


def pair_indices(n: int) -> tuple[tuple[int, int], ...]:
    """(i, j) with j < i, ordered by i then j (0-based joint indices)."""
    return tuple((i, j) for i in range(n) for j in range(i))


def triple_indices(n: int) -> tuple[tuple[int, int, int], ...]:
    """(i, k, j) with k < j < i, ordered by i, j, k (0-based)."""
    return tuple((i, k, j) for i in range(n) for j in range(i) for k in range(j))


@dataclass(frozen=True)
class ChainConstants:
    """The constant part of the rotation chain from the base to every housing.

    With ``R_world_housing[i](q)`` the rotation of housing i (rigid with link i-1)::

        R_world_housing[0]   = R0
        R_world_housing[i+1] = R_world_housing[i] @ Rot(axis[i], q[i]) @ C[i]

    Attributes:
        R0: (3, 3) rotation of the first housing in the world.
        C: (n-1, 3, 3) rotation of housing i+1 in link i (at q = 0).
        axis: (n, 3) joint axes in their housing frames (unit).
        rotor_actual: (n, 3) actual rotor axes in their housing frames (with misalignment).
        rotor_nominal: (n, 3) designed rotor axes in their housing frames.
    """

    R0: np.ndarray
    C: np.ndarray
    axis: np.ndarray
    rotor_actual: np.ndarray
    rotor_nominal: np.ndarray

    @property
    def n(self) -> int:
        return self.axis.shape[0]


def chain_constants(robot: RobotModel) -> ChainConstants:
    """Read the constant rotations off the Pinocchio model at the neutral configuration."""
    import pinocchio as pin  # noqa: PLC0415

    model, data = robot.model, robot.model.createData()
    pin.framesForwardKinematics(model, data, np.zeros(model.nq))
    R_world_housing = [data.oMf[ix.housing_frame].rotation.copy() for ix in robot.index]
    R_world_rotor = [data.oMi[ix.rotor_joint_id].rotation.copy() for ix in robot.index]
    C = np.array([R_world_housing[i].T @ R_world_housing[i + 1] for i in range(robot.n - 1)])
    axis = np.array([m.joint.axis for m in robot.modules], dtype=float)
    rotor_actual = np.array([R_world_housing[i].T @ R_world_rotor[i][:, 2]
                             for i in range(robot.n)])
    rotor_nominal = np.array([m.rotor.axis for m in robot.modules], dtype=float)
    return ChainConstants(R_world_housing[0], C.reshape(-1, 3, 3), axis, rotor_actual,
                          rotor_nominal)


def rotation_about(axis: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rot(axis, q) for a batch of angles ``q`` (N,) [rad]: (N, 3, 3), Rodrigues' formula."""
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    kk = np.outer(k, k)
    c, s = np.cos(q)[:, None, None], np.sin(q)[:, None, None]
    return c * (np.eye(3) - kk) + s * K + kk


def axes_world(chain: ChainConstants, q: np.ndarray, rotor: str = "actual"):
    """Joint axes z_j and rotor axes z_mi in the world for a batch of configurations.

    Args:
        q: (N, n) joint angles [rad].
        rotor: ``"actual"`` (with misalignment) or ``"nominal"`` (designed) rotor axes.

    Returns:
        (z, z_m), each (N, n, 3).
    """
    q = np.atleast_2d(np.asarray(q, float))
    N, n = q.shape
    rotor_local = chain.rotor_actual if rotor == "actual" else chain.rotor_nominal
    z = np.empty((N, n, 3))
    z_m = np.empty((N, n, 3))
    R = np.broadcast_to(chain.R0, (N, 3, 3))
    for i in range(n):
        z[:, i] = R @ chain.axis[i]
        z_m[:, i] = R @ rotor_local[i]
        if i < n - 1:
            R = R @ rotation_about(chain.axis[i], q[:, i]) @ chain.C[i]
    return z, z_m


@dataclass(frozen=True)
class CouplingTerms:
    """Coupling terms at N configurations.

    Attributes:
        pairs: (i, j) of each column of ``dot`` (j < i, 0-based).
        triples: (i, k, j) of each column of ``triple`` (k < j < i, 0-based).
        dot: (N, len(pairs)) z_mi^T z_j [-].
        triple: (N, len(triples)) z_mi^T (z_k x z_j) [-].
    """

    pairs: tuple
    triples: tuple
    dot: np.ndarray
    triple: np.ndarray

    def dot_matrix(self, row: int = 0) -> np.ndarray:
        """(n, n) with [i, j] = z_mi^T z_j for j < i and zeros elsewhere, at configuration ``row``."""
        n = len(self.pairs) and max(i for i, _ in self.pairs) + 1
        out = np.zeros((max(n, 1), max(n, 1)))
        for c, (i, j) in enumerate(self.pairs):
            out[i, j] = self.dot[row, c]
        return out

    def triple_tensor(self, n: int, row: int = 0) -> np.ndarray:
        """(n, n, n) with [i, k, j] = z_mi^T (z_k x z_j) for k < j < i, zeros elsewhere."""
        out = np.zeros((n, n, n))
        for c, (i, k, j) in enumerate(self.triples):
            out[i, k, j] = self.triple[row, c]
        return out


def coupling_terms(robot_or_chain, q: np.ndarray, rotor: str = "actual",
                   chunk: int = 8192) -> CouplingTerms:
    """Coupling terms at each configuration of ``q`` ((N, n) or (n,)) [rad], batched in numpy.

    All pairs at once as the batched product ``z_m @ z^T``; the triple products as
    ``z_m @ (z_k x z_j)^T`` over the pairs (k, j); configurations in chunks that stay in cache.
    """
    chain = robot_or_chain if isinstance(robot_or_chain, ChainConstants) else \
        chain_constants(robot_or_chain)
    q = np.atleast_2d(np.asarray(q, float))
    n = chain.n
    pairs, triples = pair_indices(n), triple_indices(n)
    N = q.shape[0]
    dot = np.empty((N, len(pairs)))
    triple = np.empty((N, len(triples)))
    if not pairs:
        return CouplingTerms(pairs, triples, dot, triple)
    pi, pj = np.array(pairs).T
    kj = pair_indices(n)  # (j, k) with k < j: the lower pairs that a triple is built on
    kj_index = {(k, j): c for c, (j, k) in enumerate(kj)}
    t_i = np.array([i for (i, _, _) in triples], dtype=int)
    t_c = np.array([kj_index[(k, j)] for (_, k, j) in triples], dtype=int)
    cj, ck = np.array(kj).T
    for s in range(0, N, chunk):
        z, z_m = axes_world(chain, q[s:s + chunk], rotor)
        dot[s:s + chunk] = np.matmul(z_m, z.transpose(0, 2, 1))[:, pi, pj]
        if triples:
            a, b = z[:, ck], z[:, cj]  # z_k, z_j for every lower pair
            cross = np.stack([a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
                              a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
                              a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]], axis=-1)
            triple[s:s + chunk] = np.matmul(z_m, cross.transpose(0, 2, 1))[:, t_i, t_c]
    return CouplingTerms(pairs, triples, dot, triple)


@intrinsic
def fused_multiply_add(typingctx, a, b, c):
    """a * b + c rounded once (LLVM's fma), in compiled code: the BLAS kernels behind numpy's
    matmul form 3-vector products so."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [d], ir.FunctionType(d, [d, d, d]))
        return builder.call(fn, args)

    return sig, codegen


@njit(cache=True)
def dot3(a0, a1, a2, b0, b1, b2):
    """a . b as BLAS forms it: fused multiply-adds from the first component.

    The kernels of :mod:`mrr_toolkit.intervals` compile it in too; numba's cache of those does
    not notice an edit here (remove ``mrr_toolkit/__pycache__/*.nbi`` after one)."""
    return fused_multiply_add(a2, b2, fused_multiply_add(a1, b1, a0 * b0))


@njit(cache=True)
def _sampled_kernel(R0, C, axis, rotor_local, perp, cross, axial, q, dots, triples):
    """min/max of every term over the rows of q, the arithmetic of :func:`axes_world` and
    :func:`coupling_terms` one configuration at a time (no (N, T) array): products of 3-vectors
    as fused multiply-adds in the order of the BLAS kernels numpy's matmul calls, elementwise
    products as numpy's (so the values agree bitwise where numpy's BLAS fuses)."""
    N, n = q.shape
    z = np.empty((n, 3))
    z_m = np.empty((n, 3))
    x = np.empty((n, n, 3))
    R = np.empty((3, 3))
    Rq = np.empty((3, 3))
    RR = np.empty((3, 3))
    dots[:, 0], dots[:, 1] = np.inf, -np.inf
    triples[:, 0], triples[:, 1] = np.inf, -np.inf
    for row in range(N):
        R[:, :] = R0
        for i in range(n):
            for a in range(3):
                z[i, a] = dot3(R[a, 0], R[a, 1], R[a, 2], axis[i, 0], axis[i, 1], axis[i, 2])
                z_m[i, a] = dot3(R[a, 0], R[a, 1], R[a, 2], rotor_local[i, 0],
                                  rotor_local[i, 1], rotor_local[i, 2])
            if i < n - 1:
                c, s = np.cos(q[row, i]), np.sin(q[row, i])
                for a in range(3):
                    for b in range(3):
                        Rq[a, b] = c * perp[i, a, b] + s * cross[i, a, b] + axial[i, a, b]
                for a in range(3):
                    for b in range(3):
                        RR[a, b] = dot3(R[a, 0], R[a, 1], R[a, 2], Rq[0, b], Rq[1, b], Rq[2, b])
                for a in range(3):
                    for b in range(3):
                        R[a, b] = dot3(RR[a, 0], RR[a, 1], RR[a, 2], C[i, 0, b], C[i, 1, b],
                                        C[i, 2, b])
        p = 0
        for i in range(n):
            for j in range(i):
                v = dot3(z_m[i, 0], z_m[i, 1], z_m[i, 2], z[j, 0], z[j, 1], z[j, 2])
                dots[p, 0] = min(dots[p, 0], v)
                dots[p, 1] = max(dots[p, 1], v)
                p += 1
        for j in range(n):
            for k in range(j):
                x[j, k, 0] = z[k, 1] * z[j, 2] - z[k, 2] * z[j, 1]
                x[j, k, 1] = z[k, 2] * z[j, 0] - z[k, 0] * z[j, 2]
                x[j, k, 2] = z[k, 0] * z[j, 1] - z[k, 1] * z[j, 0]
        t = 0
        for i in range(n):
            for j in range(i):
                for k in range(j):
                    v = dot3(z_m[i, 0], z_m[i, 1], z_m[i, 2], x[j, k, 0], x[j, k, 1], x[j, k, 2])
                    triples[t, 0] = min(triples[t, 0], v)
                    triples[t, 1] = max(triples[t, 1], v)
                    t += 1


def sampled_ranges(chain: ChainConstants, q: np.ndarray, rotor: str = "actual"):
    """[min, max] of every term over the configurations ``q`` (N, n) [rad], N >= 1.

    The same values as :func:`coupling_terms` reduced over its rows (compiled, one
    configuration at a time, without the (N, terms) arrays; equal to rounding, bitwise where
    numpy's matmul runs on a BLAS with fused multiply-adds).

    Returns:
        (dot_ranges (P, 2), triple_ranges (T, 2)) in the order of :func:`pair_indices` and
        :func:`triple_indices`.
    """
    q = np.ascontiguousarray(np.atleast_2d(np.asarray(q, float)))
    n = chain.n
    if q.shape[1] != n or q.shape[0] < 1:
        raise ValueError(f"q has shape {q.shape}: expected (N >= 1, {n})")
    rotor_local = chain.rotor_actual if rotor == "actual" else chain.rotor_nominal
    k = np.asarray(chain.axis, float)
    kk = np.einsum("la,lb->lab", k, k)
    cross = np.zeros((n, 3, 3))
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    cross[:, 1, 0], cross[:, 2, 0], cross[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    C = np.zeros((max(n - 1, 1), 3, 3))
    C[:n - 1] = chain.C
    dots = np.zeros((len(pair_indices(n)), 2))
    triples = np.zeros((len(triple_indices(n)), 2))
    _sampled_kernel(np.asarray(chain.R0, float), C, np.ascontiguousarray(k),
                    np.ascontiguousarray(rotor_local, dtype=float), np.eye(3) - kk, cross, kk, q,
                    dots, triples)
    return dots, triples


def coupling_loop(robot: RobotModel, q: np.ndarray, rotor: str = "actual") -> CouplingTerms:
    """The same terms, one configuration at a time through Pinocchio's forward kinematics.

    The reference the batched path is checked and timed against (``analysis/bench_bounds.py``).
    """
    import pinocchio as pin  # noqa: PLC0415

    q = np.atleast_2d(np.asarray(q, float))
    model, data = robot.model, robot.model.createData()
    n = robot.n
    pairs, triples = pair_indices(n), triple_indices(n)
    axis = [np.array(m.joint.axis, float) for m in robot.modules]
    if rotor == "actual":
        rotor_local = [None] * n
    else:
        rotor_local = [np.array(m.rotor.axis, float) for m in robot.modules]
    dot = np.empty((q.shape[0], len(pairs)))
    triple = np.empty((q.shape[0], len(triples)))
    pi, pj = (np.array(pairs).T if pairs else (np.zeros(0, int), np.zeros(0, int)))
    ti, tk, tj = (np.array(triples).T if triples else (np.zeros(0, int),) * 3)
    z = np.empty((n, 3))
    z_m = np.empty((n, 3))
    for row, qr in enumerate(q):
        pin.framesForwardKinematics(model, data, qr)
        for i, ix in enumerate(robot.index):
            R_world_housing = data.oMf[ix.housing_frame].rotation
            z[i] = R_world_housing @ axis[i]
            z_m[i] = (data.oMi[ix.rotor_joint_id].rotation[:, 2] if rotor == "actual"
                      else R_world_housing @ rotor_local[i])
        dot[row] = np.einsum("pd,pd->p", z_m[pi], z[pj])
        triple[row] = np.einsum("pd,pd->p", z_m[ti], np.cross(z[tk], z[tj]))
    return CouplingTerms(pairs, triples, dot, triple)


def coupling_from_dynamics(robot: RobotModel, q: np.ndarray) -> CouplingTerms:
    """The actual coupling terms at one configuration, read off the expanded model's dynamics.

    Rotor rows of the expanded mass matrix: ``M_full[rotor_i, link_j] = I_mi z_mi^T z_j``.
    Velocity products: the rotor component of inverse dynamics at zero acceleration is
    ``I_mi sum_{k<j} z_mi^T (z_k x z_j) qd_k qd_j`` (an axisymmetric rotor has no other velocity
    term), so polarisation over the pair (k, j) isolates each triple product.
    """
    import pinocchio as pin  # noqa: PLC0415

    n = robot.n
    qf, _, _ = robot.expand(q, np.zeros(n), np.zeros(n))
    mf, df = robot.model_full, robot.model_full.createData()
    M = pin.crba(mf, df, qf)
    M = np.triu(M) + np.triu(M, 1).T
    lv, rv = robot._link_v, robot._rotor_v
    pairs, triples = pair_indices(n), triple_indices(n)
    dot = np.array([[M[rv[i], lv[j]] / robot.I_m[i] for (i, j) in pairs]])
    zero = np.zeros(mf.nv)
    base = pin.rnea(mf, df, qf, zero, zero)[rv].copy()

    def rotor_rnea(k, j):
        v = np.zeros(mf.nv)
        v[lv[k]] += 1.0
        v[lv[j]] += 1.0
        return pin.rnea(mf, df, qf, v, zero)[rv] - base

    single = {k: rotor_rnea(k, k) / 4.0 for k in range(n)}  # v = 2 e_k: 4x the single term
    triple = np.array([[(rotor_rnea(k, j)[i] - single[k][i] - single[j][i]) / robot.I_m[i]
                        for (i, k, j) in triples]])
    return CouplingTerms(pairs, triples, dot, triple)
