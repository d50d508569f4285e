"""Certified enclosures of the coupling terms over the joint-limit box (Property 1).

Interval arithmetic on the rotation chain of :mod:`coupling`: every quantity is a pair of arrays
(lo, hi) that contains its true value for every configuration in the box. ``Rot(k, q)`` is written
as ``cos q (I - k k^T) + sin q [k]x + k k^T``, so that a rotation about an axis leaves the axis'
own component exact (a planar robot's terms come out exactly 1 and 0). Enclosures are tightened by
splitting the box into a grid of sub-boxes (only along the joints a term depends on) and taking
the hull: every sub-box enclosure is sound, so is the hull.

Two implementations of the same enclosures:

* :func:`certified_ranges` (and :func:`certified_ranges_many`), compiled: the sub-box grid of a
  term is a tensor product, and the chain of rotations is walked one joint at a time, so that an
  intermediate enclosure that depends on joints l..i-1 only is computed once per cell of those
  joints and shared by every sub-box that continues it (a tree over the grid, not one walk per
  sub-box). The cosine and sine ranges of each joint's cells are computed once per box and split
  count and shared by all terms. The pair (i, k) and the triples (i, k, j) have one grid (joints
  k+1..i-1): the walk down from rotor i serves every j between them and ends where the pair's
  walk ends, and the walk up from axis k serves every j and the three rotor vectors (actual,
  nominal, error); a rotor vector equal to an earlier one, or zero, is not walked again. Per
  sub-box the arithmetic is the reference's, in the same order (3-vector products as fused
  multiply-adds, as the BLAS behind numpy's matmul forms them).
* :func:`certified_ranges_loop`: the reference, one term at a time and one walk per sub-box in
  numpy (:func:`enclose_pair`, :func:`enclose_triple`). Tests check that both agree to rounding
  (bitwise on the catalog's robots; ``tests/test_intervals.py``); ``analysis/bench_bounds.py
  scaling`` times them.

As in the reference, the arithmetic rounds to nearest (no directed rounding): an enclosure is
sound up to a few units in the last place of its ends.
"""

from __future__ import annotations

import functools
import math

import numpy as np
from numba import njit

from .coupling import ChainConstants, dot3, pair_indices, triple_indices

TWO_PI = 2.0 * math.pi


def cos_interval(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Exact range of cos over [lo, hi] (elementwise)."""
    clo, chi = np.cos(lo), np.cos(hi)
    out_lo, out_hi = np.minimum(clo, chi), np.maximum(clo, chi)
    has_max = np.ceil(lo / TWO_PI) <= np.floor(hi / TWO_PI)  # 2 pi k inside
    has_min = np.ceil((lo - math.pi) / TWO_PI) <= np.floor((hi - math.pi) / TWO_PI)
    return np.where(has_min, -1.0, out_lo), np.where(has_max, 1.0, out_hi)


def sin_interval(lo, hi):
    """Exact range of sin over [lo, hi]: sin x = cos(x - pi/2)."""
    return cos_interval(lo - math.pi / 2, hi - math.pi / 2)


def _mul(alo, ahi, blo, bhi):
    p = np.stack([alo * blo, alo * bhi, ahi * blo, ahi * bhi])
    return p.min(axis=0), p.max(axis=0)


def _lin(A: np.ndarray, vlo: np.ndarray, vhi: np.ndarray):
    """Enclosure of A v for a constant (3, 3) A and interval vectors v (..., 3): exact."""
    Ap, An = np.clip(A, 0, None), np.clip(A, None, 0)
    return vlo @ Ap.T + vhi @ An.T, vhi @ Ap.T + vlo @ An.T


def _rot(axis, clo, chi, slo, shi, vlo, vhi):
    """Enclosure of Rot(axis, q) v with cos q in [clo, chi], sin q in [slo, shi] (per box)."""
    k = np.asarray(axis, float)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    kk = np.outer(k, k)
    alo, ahi = _lin(np.eye(3) - kk, vlo, vhi)
    blo, bhi = _lin(K, vlo, vhi)
    clo3, chi3 = _lin(kk, vlo, vhi)
    t1 = _mul(clo[:, None], chi[:, None], alo, ahi)
    t2 = _mul(slo[:, None], shi[:, None], blo, bhi)
    return t1[0] + t2[0] + clo3, t1[1] + t2[1] + chi3


def splits_per_joint(d: int, budget: int) -> int:
    """Cells along each of the ``d`` joints a term depends on: the largest ``per`` with
    ``per ** d <= budget`` (as computed in floating point), at least 1."""
    return max(1, int(math.floor(budget ** (1.0 / max(d, 1))))) if d else 1


def _grid(lo: np.ndarray, hi: np.ndarray, dims: list[int], budget: int):
    """Sub-boxes (B, n) lo/hi splitting ``dims`` evenly, at most ``budget`` boxes (built once
    per box, dims and budget: the three enclosures of a term share them; read-only)."""
    return _grid_cached(tuple(map(float, lo)), tuple(map(float, hi)), tuple(dims), int(budget))


@functools.lru_cache(maxsize=512)
def _grid_cached(lo: tuple, hi: tuple, dims: tuple, budget: int):
    lo, hi = np.array(lo), np.array(hi)
    per = splits_per_joint(len(dims), budget)
    cells = np.indices((per,) * len(dims)).reshape(len(dims), -1).T if dims else \
        np.zeros((1, 0), dtype=int)
    blo = np.tile(lo, (len(cells), 1))
    bhi = np.tile(hi, (len(cells), 1))
    for c, d in enumerate(dims):
        edges = np.linspace(lo[d], hi[d], per + 1)
        blo[:, d], bhi[:, d] = edges[cells[:, c]], edges[cells[:, c] + 1]
    blo.flags.writeable = bhi.flags.writeable = False
    return blo, bhi


def _to_housing(chain: ChainConstants, j: int, i: int, vec, blo, bhi, skip_first: bool):
    """Enclose R_housing_j^T R_housing_i vec, for vec fixed in housing i, over boxes."""
    B = blo.shape[0]
    vlo = np.tile(np.asarray(vec, float), (B, 1))
    vhi = vlo.copy()
    for l in range(i - 1, j - 1, -1):
        vlo, vhi = _lin(chain.C[l], vlo, vhi)
        if l == j and skip_first:
            continue  # z_j^T Rot(z_j, q_j) = z_j^T: q_j does not enter
        clo, chi = cos_interval(blo[:, l], bhi[:, l])
        slo, shi = sin_interval(blo[:, l], bhi[:, l])
        vlo, vhi = _rot(chain.axis[l], clo, chi, slo, shi, vlo, vhi)
    return vlo, vhi


def _from_housing(chain: ChainConstants, k: int, j: int, vec, blo, bhi):
    """Enclose R_housing_j^T R_housing_k vec for vec = z_k fixed in housing k (k < j)."""
    B = blo.shape[0]
    vlo = np.tile(np.asarray(vec, float), (B, 1))
    vhi = vlo.copy()
    for l in range(k, j):
        if l != k:  # Rot(z_k, q_k)^T z_k = z_k
            clo, chi = cos_interval(blo[:, l], bhi[:, l])
            slo, shi = sin_interval(-bhi[:, l], -blo[:, l])
            vlo, vhi = _rot(chain.axis[l], clo, chi, slo, shi, vlo, vhi)
        vlo, vhi = _lin(chain.C[l].T, vlo, vhi)
    return vlo, vhi


def _dot_interval(alo, ahi, blo, bhi):
    lo, hi = _mul(alo, ahi, blo, bhi)
    return lo.sum(axis=-1), hi.sum(axis=-1)


def enclose_pair(chain: ChainConstants, i: int, j: int, lo, hi, rotor_vec, budget: int = 4096):
    """Certified [lo, hi] of z_j^T R(q) v over the box, v fixed in housing i (j < i)."""
    dims = list(range(j + 1, i))
    blo, bhi = _grid(np.asarray(lo, float), np.asarray(hi, float), dims, budget)
    vlo, vhi = _to_housing(chain, j, i, rotor_vec, blo, bhi, skip_first=True)
    tlo, thi = _lin(chain.axis[j][None, :], vlo, vhi)
    return _hull(tlo, thi, rotor_vec)


def _hull(tlo, thi, rotor_vec) -> tuple[float, float]:
    """Hull of the sub-box enclosures; a product of unit vectors is also within [-1, 1]."""
    lo, hi = float(tlo.min()), float(thi.max())
    if abs(np.linalg.norm(rotor_vec) - 1.0) < 1e-12:
        lo, hi = max(lo, -1.0), min(hi, 1.0)
    return lo, hi


def enclose_triple(chain: ChainConstants, i: int, k: int, j: int, lo, hi, rotor_vec,
                   budget: int = 4096):
    """Certified [lo, hi] of v_i^T (z_k x z_j) over the box (k < j < i), v fixed in housing i."""
    dims = list(range(k + 1, i))
    blo, bhi = _grid(np.asarray(lo, float), np.asarray(hi, float), dims, budget)
    zk_lo, zk_hi = _from_housing(chain, k, j, chain.axis[k], blo, bhi)
    a = chain.axis[j]
    A = np.array([[0, a[2], -a[1]], [-a[2], 0, a[0]], [a[1], -a[0], 0]])  # x -> x cross a
    clo, chi = _lin(A, zk_lo, zk_hi)
    vlo, vhi = _to_housing(chain, j, i, rotor_vec, blo, bhi, skip_first=False)
    tlo, thi = _dot_interval(vlo, vhi, clo, chi)
    return _hull(tlo, thi, rotor_vec)


def _rotor_vectors(chain: ChainConstants, rotor: str) -> np.ndarray:
    """(n, 3) rotor vectors in their housings: ``actual``, ``nominal`` or ``error``."""
    if rotor == "actual":
        return chain.rotor_actual
    if rotor == "nominal":
        return chain.rotor_nominal
    if rotor == "error":
        return chain.rotor_actual - chain.rotor_nominal
    raise ValueError(f"rotor {rotor!r}: expected 'actual', 'nominal' or 'error'")


def certified_ranges_loop(chain: ChainConstants, lo, hi, rotor: str = "actual",
                          budget: int = 4096):
    """The reference implementation of :func:`certified_ranges`: one term at a time, one walk
    of the chain per sub-box, in numpy (what the compiled path is checked and timed against)."""
    n = chain.n
    vec = _rotor_vectors(chain, rotor)
    dots = np.array([enclose_pair(chain, i, j, lo, hi, vec[i], budget)
                     for (i, j) in pair_indices(n)]).reshape(-1, 2)
    triples = np.array([enclose_triple(chain, i, k, j, lo, hi, vec[i], budget)
                        for (i, k, j) in triple_indices(n)]).reshape(-1, 2)
    return dots, triples


# --------------------------------------------------------------------------- compiled path
# Interval 3-vectors are passed as six scalars (lo0, lo1, lo2, hi0, hi1, hi2). The constant
# matrices of joint l are MATS[l, kind, sign] with sign 0 the positive part, 1 the negative part
# (an exact enclosure of A v needs both, as in _lin).
_M_C, _M_CT, _M_PERP, _M_CROSS, _M_AXIAL, _M_XA = range(6)


def _matrices(chain: ChainConstants) -> np.ndarray:
    """(n, 6, 2, 3, 3): C[l], C[l]^T, I - k k^T, [k]x, k k^T and (x -> x cross k) of each joint,
    split into positive and negative parts (C of the last joint: zeros, never used)."""
    n = chain.n
    out = np.zeros((n, 6, 2, 3, 3))
    for l in range(n):
        k = np.asarray(chain.axis[l], float)
        K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
        kk = np.outer(k, k)
        X = np.array([[0, k[2], -k[1]], [-k[2], 0, k[0]], [k[1], -k[0], 0]])
        C = chain.C[l] if l < n - 1 else np.zeros((3, 3))
        for kind, A in enumerate((C, C.T, np.eye(3) - kk, K, kk, X)):
            out[l, kind, 0] = np.clip(A, 0, None)
            out[l, kind, 1] = np.clip(A, None, 0)
    return out


def _cell_tables(lo, hi, n: int, budget: int):
    """Cosine and sine ranges of every joint's cells, once per split count.

    Returns (per_of_d (n+1,), offset (n+1, n), table (6, cells)): the cells of joint l in a
    term over d joints are ``table[:, offset[d, l] : offset[d, l] + per_of_d[d]]``, rows cos lo,
    cos hi, sin lo, sin hi, and sin lo, sin hi of -q (for the walk up a chain of transposes).
    The cell edges are those of :func:`_grid` (``linspace`` of each joint's range).
    """
    per_of_d = np.array([splits_per_joint(d, budget) for d in range(n + 1)], dtype=np.int64)
    offset = np.zeros((n + 1, n), dtype=np.int64)
    blo, bhi, start, seen = [], [], 0, {}
    for d in range(n + 1):
        per = int(per_of_d[d])
        if per not in seen:
            seen[per] = start
            for l in range(n):
                edges = np.linspace(lo[l], hi[l], per + 1)
                blo.append(edges[:-1])
                bhi.append(edges[1:])
            start += n * per
        offset[d] = seen[per] + np.arange(n) * per
    blo, bhi = np.concatenate(blo), np.concatenate(bhi)
    return per_of_d, offset, np.vstack([*cos_interval(blo, bhi), *sin_interval(blo, bhi),
                                        *sin_interval(-bhi, -blo)])


@njit(cache=True)
def _lin3(m, l, kind, a0, a1, a2, b0, b1, b2):
    """A v for v in [a, b], A = MATS[l, kind]: ``a @ A+^T + b @ A-^T`` (lo) and
    ``b @ A+^T + a @ A-^T`` (hi), each product formed as numpy's matmul forms it (:func:`dot3`)."""
    P = m[l, kind, 0]
    N = m[l, kind, 1]
    lo0 = dot3(a0, a1, a2, P[0, 0], P[0, 1], P[0, 2]) + dot3(b0, b1, b2, N[0, 0], N[0, 1], N[0, 2])
    lo1 = dot3(a0, a1, a2, P[1, 0], P[1, 1], P[1, 2]) + dot3(b0, b1, b2, N[1, 0], N[1, 1], N[1, 2])
    lo2 = dot3(a0, a1, a2, P[2, 0], P[2, 1], P[2, 2]) + dot3(b0, b1, b2, N[2, 0], N[2, 1], N[2, 2])
    hi0 = dot3(b0, b1, b2, P[0, 0], P[0, 1], P[0, 2]) + dot3(a0, a1, a2, N[0, 0], N[0, 1], N[0, 2])
    hi1 = dot3(b0, b1, b2, P[1, 0], P[1, 1], P[1, 2]) + dot3(a0, a1, a2, N[1, 0], N[1, 1], N[1, 2])
    hi2 = dot3(b0, b1, b2, P[2, 0], P[2, 1], P[2, 2]) + dot3(a0, a1, a2, N[2, 0], N[2, 1], N[2, 2])
    return lo0, lo1, lo2, hi0, hi1, hi2


@njit(cache=True)
def _mul1(alo, ahi, blo, bhi):
    p1, p2, p3, p4 = alo * blo, alo * bhi, ahi * blo, ahi * bhi
    return min(min(p1, p2), min(p3, p4)), max(max(p1, p2), max(p3, p4))


@njit(cache=True)
def _rot3(m, l, clo, chi, slo, shi, a0, a1, a2, b0, b1, b2):
    """Rot(k_l, q) v with cos q in [clo, chi], sin q in [slo, shi], as :func:`_rot`."""
    p = _lin3(m, l, _M_PERP, a0, a1, a2, b0, b1, b2)
    s = _lin3(m, l, _M_CROSS, a0, a1, a2, b0, b1, b2)
    z = _lin3(m, l, _M_AXIAL, a0, a1, a2, b0, b1, b2)
    t0 = _mul1(clo, chi, p[0], p[3])
    t1 = _mul1(clo, chi, p[1], p[4])
    t2 = _mul1(clo, chi, p[2], p[5])
    u0 = _mul1(slo, shi, s[0], s[3])
    u1 = _mul1(slo, shi, s[1], s[4])
    u2 = _mul1(slo, shi, s[2], s[5])
    return (t0[0] + u0[0] + z[0], t1[0] + u1[0] + z[1], t2[0] + u2[0] + z[2],
            t0[1] + u0[1] + z[3], t1[1] + u1[1] + z[4], t2[1] + u2[1] + z[5])


@njit(cache=True)
def _walk_down(m, tab, off, per, l, count, cos_row, lo, hi, tlo, thi):
    """One joint of a walk towards the base: every state v becomes Rot(k_l, q_l) C[l] v, once
    per cell of joint l (new state c * count + s). Returns the new count."""
    for s in range(count):
        v = _lin3(m, l, _M_C, lo[s, 0], lo[s, 1], lo[s, 2], hi[s, 0], hi[s, 1], hi[s, 2])
        tlo[s, 0], tlo[s, 1], tlo[s, 2] = v[0], v[1], v[2]
        thi[s, 0], thi[s, 1], thi[s, 2] = v[3], v[4], v[5]
    for c in range(per):
        o = off[l] + c
        clo, chi = tab[cos_row, o], tab[cos_row + 1, o]
        slo, shi = tab[cos_row + 2, o], tab[cos_row + 3, o]
        for s in range(count):
            r = _rot3(m, l, clo, chi, slo, shi, tlo[s, 0], tlo[s, 1], tlo[s, 2],
                      thi[s, 0], thi[s, 1], thi[s, 2])
            t = c * count + s
            lo[t, 0], lo[t, 1], lo[t, 2] = r[0], r[1], r[2]
            hi[t, 0], hi[t, 1], hi[t, 2] = r[3], r[4], r[5]
    return count * per


@njit(cache=True)
def _pair_hull(m, axp, axn, j, count, lo, hi):
    """Hull over the states of z_j^T C[j] v: the last step of :func:`enclose_pair`, once the
    states hold R v over the cells of joints j+1..i-1."""
    out_lo, out_hi = np.inf, -np.inf
    for s in range(count):
        v = _lin3(m, j, _M_C, lo[s, 0], lo[s, 1], lo[s, 2], hi[s, 0], hi[s, 1], hi[s, 2])
        t_lo = dot3(v[0], v[1], v[2], axp[j, 0], axp[j, 1], axp[j, 2]) + \
            dot3(v[3], v[4], v[5], axn[j, 0], axn[j, 1], axn[j, 2])
        t_hi = dot3(v[3], v[4], v[5], axp[j, 0], axp[j, 1], axp[j, 2]) + \
            dot3(v[0], v[1], v[2], axn[j, 0], axn[j, 1], axn[j, 2])
        out_lo = min(out_lo, t_lo)
        out_hi = max(out_hi, t_hi)
    return out_lo, out_hi


@njit(cache=True)
def _cross_states(m, axis, tab, off, per, i, k, up_lo, up_hi, start, zlo, zhi, nlo, nhi):
    """z_k x z_j in housing j for every j in k+1..i-1 and every cell of joints k+1..j-1 (as in
    :func:`enclose_triple`): the states of j are ``start[j] : start[j] + per ** (j - k - 1)``.
    z_k walks up the chain in zlo/zhi (scratch nlo/nhi)."""
    a = axis[k]
    z = _lin3(m, k, _M_CT, a[0], a[1], a[2], a[0], a[1], a[2])
    zlo[0, 0], zlo[0, 1], zlo[0, 2] = z[0], z[1], z[2]
    zhi[0, 0], zhi[0, 1], zhi[0, 2] = z[3], z[4], z[5]
    count, pos = 1, 0
    for j in range(k + 1, i):
        start[j] = pos
        for s in range(count):
            x = _lin3(m, j, _M_XA, zlo[s, 0], zlo[s, 1], zlo[s, 2], zhi[s, 0], zhi[s, 1],
                      zhi[s, 2])
            up_lo[pos + s, 0], up_lo[pos + s, 1], up_lo[pos + s, 2] = x[0], x[1], x[2]
            up_hi[pos + s, 0], up_hi[pos + s, 1], up_hi[pos + s, 2] = x[3], x[4], x[5]
        pos += count
        if j == i - 1:
            break
        # z_k in housing j+1: C[j]^T Rot(k_j, -q_j) z_k, once per cell of joint j.
        for c in range(per):
            o = off[j] + c
            clo, chi, slo, shi = tab[0, o], tab[1, o], tab[4, o], tab[5, o]
            for s in range(count):
                r = _rot3(m, j, clo, chi, slo, shi, zlo[s, 0], zlo[s, 1], zlo[s, 2],
                          zhi[s, 0], zhi[s, 1], zhi[s, 2])
                w = _lin3(m, j, _M_CT, r[0], r[1], r[2], r[3], r[4], r[5])
                t = c * count + s
                nlo[t, 0], nlo[t, 1], nlo[t, 2] = w[0], w[1], w[2]
                nhi[t, 0], nhi[t, 1], nhi[t, 2] = w[3], w[4], w[5]
        count *= per
        zlo[:count] = nlo[:count]
        zhi[:count] = nhi[:count]


@njit(cache=True)
def _ranges(m, axis, axp, axn, tab, off, per_of_d, vecs, walk, unit, budget_cells,
            dots, triples):
    """Every pair and triple range for every rotor vector r with ``walk[r, i]`` (the others
    are filled in by the caller). dots (R, P, 2), triples (R, T, 2) in the order of
    :func:`pair_indices` and :func:`triple_indices`."""
    n = axis.shape[0]
    R = vecs.shape[0]
    lo = np.empty((budget_cells, 3))
    hi = np.empty((budget_cells, 3))
    tlo = np.empty((budget_cells, 3))
    thi = np.empty((budget_cells, 3))
    up_lo = np.empty((2 * budget_cells + n, 3))  # sum of per ** m, m < d
    up_hi = np.empty((2 * budget_cells + n, 3))
    start = np.zeros(n, dtype=np.int64)
    for i in range(1, n):  # the pairs of neighbours (i, i-1): no joint between them
        p = i * (i - 1) // 2 + i - 1
        for r in range(R):
            if walk[r, i]:
                lo[0, :] = vecs[r, i]
                hi[0, :] = vecs[r, i]
                a, b = _pair_hull(m, axp, axn, i - 1, 1, lo, hi)
                if unit[r, i]:
                    a, b = max(a, -1.0), min(b, 1.0)
                dots[r, p, 0], dots[r, p, 1] = a, b
    for i in range(n):
        for k in range(i - 1):
            d = i - k - 1
            per = per_of_d[d]
            o = off[d]
            _cross_states(m, axis, tab, o, per, i, k, up_lo, up_hi, start, tlo, thi, lo, hi)
            for r in range(R):
                if not walk[r, i]:
                    continue
                lo[0, :] = vecs[r, i]
                hi[0, :] = vecs[r, i]
                count = 1
                for j in range(i - 1, k, -1):
                    count = _walk_down(m, tab, o, per, j, count, 0, lo, hi, tlo, thi)
                    n_up = per ** (j - k - 1)
                    out_lo, out_hi = np.inf, -np.inf
                    for u in range(start[j], start[j] + n_up):
                        c0l, c1l, c2l = up_lo[u, 0], up_lo[u, 1], up_lo[u, 2]
                        c0h, c1h, c2h = up_hi[u, 0], up_hi[u, 1], up_hi[u, 2]
                        for s in range(count):
                            x0 = _mul1(lo[s, 0], hi[s, 0], c0l, c0h)
                            x1 = _mul1(lo[s, 1], hi[s, 1], c1l, c1h)
                            x2 = _mul1(lo[s, 2], hi[s, 2], c2l, c2h)
                            out_lo = min(out_lo, x0[0] + x1[0] + x2[0])
                            out_hi = max(out_hi, x0[1] + x1[1] + x2[1])
                    if unit[r, i]:
                        out_lo, out_hi = max(out_lo, -1.0), min(out_hi, 1.0)
                    t = i * (i - 1) * (i - 2) // 6 + j * (j - 1) // 2 + k
                    triples[r, t, 0], triples[r, t, 1] = out_lo, out_hi
                # The walk now holds R v over the cells of joints k+1..i-1 on the grid of span
                # i-k-1: what the pair (i, k) walks too. Its enclosure is one step away.
                a, b = _pair_hull(m, axp, axn, k, count, lo, hi)
                if unit[r, i]:
                    a, b = max(a, -1.0), min(b, 1.0)
                p = i * (i - 1) // 2 + k
                dots[r, p, 0], dots[r, p, 1] = a, b


def certified_ranges_many(chain: ChainConstants, lo, hi, rotors=("actual", "nominal", "error"),
                          budget: int = 4096) -> tuple:
    """:func:`certified_ranges` for several rotor vectors at once, sharing the sub-boxes and
    the walks up the chain (the same results as one call per rotor).

    Returns:
        per rotor, (dot_ranges (P, 2), triple_ranges (T, 2)).
    """
    n = chain.n
    budget = int(budget)
    if budget < 1:
        raise ValueError(f"budget {budget}: expected at least 1 sub-box per term")
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    vecs = np.array([_rotor_vectors(chain, r) for r in rotors], dtype=float).reshape(-1, n, 3)
    R = vecs.shape[0]
    # A rotor vector identical to an earlier one gives identical ranges; a zero one gives 0.
    same = np.full((R, n), -1, dtype=np.int64)
    for r in range(R):
        for q in range(r):
            match = (same[r] < 0) & np.all(vecs[r] == vecs[q], axis=1)
            same[r][match] = q
    zero = ~np.any(vecs != 0.0, axis=2)
    walk = (same < 0) & ~zero
    unit = np.abs(np.linalg.norm(vecs, axis=2) - 1.0) < 1e-12
    P, T = len(pair_indices(n)), len(triple_indices(n))
    dots = np.zeros((R, P, 2))
    triples = np.zeros((R, T, 2))
    if n > 1:
        per_of_d, offset, table = _cell_tables(lo, hi, n, budget)
        cells = max(int(per_of_d[d]) ** d for d in range(n + 1))
        _ranges(_matrices(chain), np.ascontiguousarray(chain.axis, dtype=float),
                np.clip(chain.axis, 0, None), np.clip(chain.axis, None, 0), table, offset,
                per_of_d, vecs, walk, unit, cells, dots, triples)
    pair_i = np.array([i for (i, _) in pair_indices(n)], dtype=np.int64)
    triple_i = np.array([i for (i, _, _) in triple_indices(n)], dtype=np.int64)
    for r in range(R):
        for i in np.flatnonzero(same[r] >= 0):
            dots[r, pair_i == i] = dots[same[r, i], pair_i == i]
            triples[r, triple_i == i] = triples[same[r, i], triple_i == i]
    return tuple((dots[r], triples[r]) for r in range(R))


def certified_ranges(chain: ChainConstants, lo, hi, rotor: str = "actual", budget: int = 4096):
    """Certified ranges of every pair and triple term over the box [lo, hi] (n,) [rad].

    ``rotor`` is ``"actual"``, ``"nominal"`` or ``"error"`` (actual - nominal: the alignment
    errors of eq. 19 and 23, linear in the rotor axis). ``budget``: at most this many sub-boxes
    per term, split evenly over the joints it depends on.

    Returns:
        (dot_ranges (P, 2), triple_ranges (T, 2)) in the order of :func:`pair_indices` and
        :func:`triple_indices`.
    """
    return certified_ranges_many(chain, lo, hi, (rotor,), budget)[0]
