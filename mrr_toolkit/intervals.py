"""Certified enclosures of the coupling terms over the joint-limit box (Property 1).

Interval arithmetic on the rotation chain of :mod:`coupling`: every quantity is a pair of arrays
(lo, hi) that contains its true value for every configuration in the box. ``Rot(k, q)`` is written
as ``cos q (I - k k^T) + sin q [k]x + k k^T``, so that a rotation about an axis leaves the axis'
own component exact (a planar robot's terms come out exactly 1 and 0). Enclosures are tightened by
splitting the box into a grid of sub-boxes (only along the joints a term depends on) and taking
the hull: every sub-box enclosure is sound, so is the hull.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from .coupling import ChainConstants, pair_indices, triple_indices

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


def _grid(lo: np.ndarray, hi: np.ndarray, dims: list[int], budget: int):
    """Sub-boxes (B, n) lo/hi splitting ``dims`` evenly, at most ``budget`` boxes (built once
    per box, dims and budget: the three enclosures of a term share them; read-only)."""
    return _grid_cached(tuple(map(float, lo)), tuple(map(float, hi)), tuple(dims), int(budget))


@functools.lru_cache(maxsize=512)
def _grid_cached(lo: tuple, hi: tuple, dims: tuple, budget: int):
    lo, hi = np.array(lo), np.array(hi)
    per = max(1, int(math.floor(budget ** (1.0 / max(len(dims), 1))))) if dims else 1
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


def certified_ranges(chain: ChainConstants, lo, hi, rotor: str = "actual", budget: int = 4096):
    """Certified ranges of every pair and triple term over the box [lo, hi] (n,) [rad].

    ``rotor`` is ``"actual"``, ``"nominal"`` or ``"error"`` (actual - nominal: the alignment
    errors of eq. 19 and 23, linear in the rotor axis).

    Returns:
        (dot_ranges (P, 2), triple_ranges (T, 2)) in the order of :func:`pair_indices` and
        :func:`triple_indices`.
    """
    n = chain.n
    vec = {"actual": chain.rotor_actual, "nominal": chain.rotor_nominal,
           "error": chain.rotor_actual - chain.rotor_nominal}[rotor]
    dots = np.array([enclose_pair(chain, i, j, lo, hi, vec[i], budget)
                     for (i, j) in pair_indices(n)]).reshape(-1, 2)
    triples = np.array([enclose_triple(chain, i, k, j, lo, hi, vec[i], budget)
                        for (i, k, j) in triple_indices(n)]).reshape(-1, 2)
    return dots, triples
