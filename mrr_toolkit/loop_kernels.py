"""The sampled joint loop's kernels, and the convolutions the envelope makes with them.

Within a segment of nearly constant own load, each joint's error obeys the linear sampled loop of
:mod:`mrr_toolkit.envelope` (``e_ddot = beta (-2 lambda e_dot_k - lambda^2 e_k) + alpha
e_ddot(t_r) - kappa r_k + w``). :func:`respond` steps it exactly, per plant substep, from a state
or a unit disturbance; from those responses come the l1 kernels of the disturbance and of the
initial state, the step-response kernels of the smooth share (:func:`segment_kernels`), and the
signed parts the reversal windows use (:func:`signed_parts`). The rest are the convolutions: a
causal one with a truncated kernel whose cut tail still counts (:func:`causal`), the worst
placement of a few pulses (:func:`worst_pulses`) and a window's own response
(:func:`pulse_response`).
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.ndimage import maximum_filter1d
from scipy.signal import oaconvolve

#: Values [-] the worst placement of pulses forms at a time (about 32 MB).
PULSE_CHUNK = 2 ** 22


@njit(cache=True)
def respond(lam, beta, alpha, S, a, frac, L, T, e0, ed0, hist, m_in, e_out, ed_out, acc_out,
            r_out, dacc_out, kappa=0.0):
    """Signed response over L samples of the sampled loop (module docstring) from the state
    (e0 [rad], ed0 [rad/s], hist: the error accelerations [rad/s^2] of the last substeps of the
    a + 2 samples before, oldest first), to a unit acceleration disturbance [rad/s^2] during
    substep ``m_in`` of the first sample (none if m_in < 0). ``dacc_out`` (L, S): each
    substep's acceleration less that of the last substep of the sample before (what a sensor
    reading taken just before the sample misses). ``kappa`` [1/s]: the slope of the robust
    term ``-rho_f sat(r / eps)`` per unit M + mu0, a linear feedback on r_k in its boundary
    layer."""
    h = T / S
    off = a + 2
    accl = np.zeros(L + off + 1)  # accl[off + j]: acceleration in the last substep of sample j-1
    for j in range(off):
        accl[j + 1] = hist[j]
    e, ed = e0, ed0
    for k in range(L):
        r_out[k] = ed + lam * e
        ed_out[k, 0] = ed
        va = accl[off + k - a]
        vb = accl[off + k - a - 1]
        base = (beta * (-2.0 * lam * ed - lam * lam * e) - kappa * (ed + lam * e)
                + alpha * ((1.0 - frac) * va + frac * vb))
        prev = accl[off + k]
        acc = 0.0
        for m in range(S):
            acc = base + (1.0 if (k == 0 and m == m_in) else 0.0)
            acc_out[k, m] = acc
            dacc_out[k, m] = acc - prev
            e += h * ed + 0.5 * h * h * acc
            ed += h * acc
            e_out[k, m] = e
            ed_out[k, m + 1] = ed
        accl[off + k + 1] = acc


def buffers(L, S):
    return [np.empty((L, S)), np.empty((L, S + 1)), np.empty((L, S)), np.empty(L),
            np.empty((L, S))]


def segment_kernels(lam, beta, alpha, S, a, frac, L, T, with_init=True, kappa=0.0):
    """Kernels of one segment: (disturbance, initial, smooth), each over the outputs (e (L, S),
    e_dot (L, S+1), e_ddot (L, S), r (L,), the e_ddot change since the sample before (L, S)).

    The disturbance kernels sum over the sample's substeps |response| to a unit acceleration
    disturbance held for one substep; the initial ones (a stack over e, e_dot and the a + 2
    history accelerations) are |responses| to a unit initial value. ``smooth`` = (rate0, rate1,
    dc) bounds the response to a disturbance given by its increments (:meth:`EnvelopeProblem.
    joint_pass`): with s the signed response to a unit step that starts at substep m of a
    sample and dc its final value (per output substep), y = dc w(t) + sum s~ dw exactly, s~ = s
    - dc where the step has started and 0 before; rate0 is |s~| of steps at a sample's first
    substep, rate1 the sum over the others, dc |dc| per output substep."""
    zero = np.zeros(a + 2)
    dist = [np.zeros((L, S)), np.zeros((L, S + 1)), np.zeros((L, S)), np.zeros(L),
            np.zeros((L, S))]
    H = [np.zeros_like(d) for d in dist]       # signed response to a whole sample of input
    buf = buffers(L, S)
    for m_in in range(S):
        respond(lam, beta, alpha, S, a, frac, L, T, 0.0, 0.0, zero, m_in, *buf, kappa)
        for o, hh, bb in zip(dist, H, buf):
            o += np.abs(bb)
            hh += bb
    dc = [hh.sum(axis=0) for hh in H]
    before = [np.concatenate([np.zeros((1,) + hh.shape[1:]), np.cumsum(hh, axis=0)[:-1]])
              for hh in H]
    rate0 = [np.zeros_like(d) for d in dist]
    rate1 = [np.zeros_like(d) for d in dist]
    partial = [np.zeros_like(d) for d in dist]
    for m_in in range(S - 1, -1, -1):
        respond(lam, beta, alpha, S, a, frac, L, T, 0.0, 0.0, zero, m_in, *buf, kappa)
        for q in range(5):
            partial[q] += buf[q]
            st = partial[q] + before[q] - dc[q]
            # Outputs of the first sample that precede the step's start are not its response.
            if q == 3:
                st[0] = 0.0
            elif q == 1:
                st[0, :m_in + 1] = 0.0
            else:
                st[0, :m_in] = 0.0
            (rate0 if m_in == 0 else rate1)[q] += np.abs(st)
    init = []
    for c in range(a + 4 if with_init else 0):
        hist = np.zeros(a + 2)
        if c >= 2:
            hist[c - 2] = 1.0
        respond(lam, beta, alpha, S, a, frac, L, T, 1.0 if c == 0 else 0.0,
                1.0 if c == 1 else 0.0, hist, -1, *buf, kappa)
        init.append([np.abs(bb) for bb in buf])
    init = [np.stack([x[q] for x in init]) for q in range(5)] if with_init else None

    def cut(d):
        return ([truncate(d[:, m]) for m in range(d.shape[1])] if d.ndim == 2
                else truncate(d))

    smooth = ([cut(x) for x in rate0], [cut(x) for x in rate1], [np.abs(x) for x in dc])
    return [cut(d) for d in dist], init, smooth


def signed_parts(lam, beta, alpha, S, a, frac, L, T, kappa=0.0) -> tuple:
    """(pos_edd, neg_e), each (L, S) per lag and output substep, summed over the input
    substeps of the signed responses to a unit acceleration disturbance held for one substep:
    the positive part of e_ddot's, lag 0 left out, and the negative part of e's. A disturbance
    y with -s y in [0, P] in every substep moves -s e_ddot at a later sample by at most
    pos_edd's convolution with P, and s e by at most neg_e's (the sign-aware bounds of
    :meth:`EnvelopeProblem.pulse_counts`); within its own sample y moves e_ddot only directly
    (the command is held), so lag 0 is that direct share alone."""
    zero = np.zeros(a + 2)
    pos, neg = np.zeros((L, S)), np.zeros((L, S))
    buf = buffers(L, S)
    for m_in in range(S):
        respond(lam, beta, alpha, S, a, frac, L, T, 0.0, 0.0, zero, m_in, *buf, kappa)
        pos += np.maximum(buf[2], 0.0)
        neg += np.maximum(-buf[0], 0.0)
    pos[0] = 0.0
    return pos, neg



def truncate(g: np.ndarray, rel: float = 1e-12) -> tuple[np.ndarray, float]:
    """(head, tail): the kernel g >= 0 cut where what follows sums to at most ``rel`` of it,
    and that sum (added to the convolution times max W, so the cut stays an upper bound)."""
    tail = np.cumsum(g[::-1])[::-1]
    total = tail[0] if g.size else 0.0
    cut = int(np.searchsorted(-tail, -rel * total)) if total > 0 else 1
    cut = max(1, min(cut, g.size))
    return g[:cut].copy(), float(tail[cut]) if cut < g.size else 0.0


def stack_heads(kernels) -> np.ndarray:
    """(L, m) the truncated kernels side by side, each padded with its own tail sum (which
    bounds every value it dropped)."""
    L = max(h.size for h, _ in kernels)
    return np.column_stack([np.r_[h, np.full(L - h.size, t)] for h, t in kernels])


#: Where :func:`worst_pulses` cuts its kernels: what follows sums to at most this share of them
#: (bounded, lag by lag, by that sum; a pulse's far response is that small).
PULSE_TAIL = 1e-7


def _shorter(heads: np.ndarray, tails: np.ndarray) -> tuple:
    """(heads, tails) cut where every column's remainder (its tail included) is at most
    ``PULSE_TAIL`` of its sum; the new tails are those remainders, each >= any value dropped."""
    rest = np.cumsum(heads[::-1], axis=0)[::-1] + tails[None, :]   # sum from each lag on
    total = rest[0]
    small = np.all(rest <= PULSE_TAIL * np.maximum(total, 1e-300), axis=1)
    cut = int(np.argmax(small)) if small.any() else heads.shape[0]
    if cut < 1 or cut >= heads.shape[0]:
        return heads, tails
    return heads[:cut], rest[cut]


#: :func:`worst_pulses` bounds a row from the one before where the kernel's non-increasing
#: upper envelope is within this share of it (and the window has passed), selecting anew
#: every ``DECAY_BLOCK`` rows.
DECAY_TOLERANCE = 1e-3
DECAY_BLOCK = 32


def _select(vals: np.ndarray, n_p: int) -> np.ndarray:
    """The sum of the n_p largest along the last axis (a partition, not a sort)."""
    Lw = vals.shape[-1]
    if n_p >= Lw:
        return vals.sum(axis=-1)
    if n_p == 1:
        return vals.max(axis=-1)
    return np.partition(vals, Lw - n_p, axis=-1)[..., Lw - n_p:].sum(axis=-1)


def _window_view(G: np.ndarray, Lw: int) -> np.ndarray:
    """(near, C, Lw): row t holds G at lags t - Lw + 1 .. t (0 before lag 0), no copies."""
    ext = np.concatenate([np.zeros((Lw - 1, G.shape[1])), G])
    return np.lib.stride_tricks.sliding_window_view(ext, Lw, axis=0)


def _top_rows(G: np.ndarray, P: np.ndarray, n_p: int, t0: int, t1: int, out: np.ndarray):
    """Rows t0 .. t1 - 1 (into ``out[:t1 - t0]``) of the sum of the n_p largest P_j G(t - j)
    over the window's samples j (G (near, C) by lag, 0 before lag 0)."""
    Lw, C = P.size, G.shape[1]
    view = _window_view(G, Lw)
    weights = P[::-1][None, None, :]
    rows = max(1, PULSE_CHUNK // max(1, Lw * C))
    for r0 in range(t0, t1, rows):
        top = _select(view[r0:min(r0 + rows, t1)] * weights, n_p)
        out[r0 - t0:r0 - t0 + top.shape[0]] = top


def _decay_start(G: np.ndarray, Lw: int) -> tuple[np.ndarray, int]:
    """(G_up, row): G's non-increasing upper envelope (max over the lags from each on), and
    the first output row from which every lag the window spans lies where G_up is within
    ``DECAY_TOLERANCE`` of G, one window later (where the chain of :func:`_decay_rows`
    starts)."""
    G_up = np.maximum.accumulate(G[::-1], axis=0)[::-1]
    # where the last row (the cut kernel's tail sum, or its last lag) sets G_up, a row is at
    # most that: the chain keeps it there, loose or not
    floor = G[-1][None, :]
    loose = np.any((G_up > (1.0 + DECAY_TOLERANCE) * G) & (G_up > floor), axis=1)
    tight_from = int(np.flatnonzero(loose)[-1]) + 1 if loose.any() else 0
    return G_up, tight_from + 2 * Lw - 1


def _decay_rows(G_up: np.ndarray, P: np.ndarray, n_p: int, t0: int, t1: int) -> np.ndarray:
    """(t1 - t0, C) bound on rows t0 .. t1 - 1 from the kernel's decay.

    Every choice of pulses at row t + 1 is the same choice at row t with each lag l one
    longer, which multiplies its term by q(l) = G_up(l + 1) / G_up(l) <= 1; so row t + 1 is at
    most row t times the largest q over the lags row t spans (t - Lw + 1 .. t). Each block of
    ``DECAY_BLOCK`` rows starts from the selection, with G_up, at the row before it. A kernel
    that decays geometrically gives the exact value."""
    Lw, C = P.size, G_up.shape[1]
    with np.errstate(divide="ignore", invalid="ignore"):
        q = np.where(G_up[1:] > 0, G_up[1:] / G_up[:-1], 0.0)     # (near - 1, C), lag l
    q = np.nan_to_num(q, nan=1.0, posinf=1.0)
    qs = np.concatenate([np.ones((Lw - 1, C)), q])[t0 - 1:t1 + Lw - 2]
    # rho[k]: max q over the lags of row t0 - 1 + k (a centred running max, shifted)
    rho = maximum_filter1d(qs, size=Lw, axis=0, mode="nearest")[Lw // 2:Lw // 2 + t1 - t0]
    rho = np.minimum(rho, 1.0)
    n_rows, R = t1 - t0, DECAY_BLOCK
    blocks = -(-n_rows // R)
    anchors = t0 - 1 + R * np.arange(blocks)
    base = _select(_window_view(G_up, Lw)[anchors] * P[::-1][None, None, :], n_p)  # (b, C)
    rho = np.concatenate([rho, np.ones((blocks * R - n_rows, C))]).reshape(blocks, R, C)
    out = base[:, None, :] * np.cumprod(rho, axis=1)
    return out.reshape(blocks * R, C)[:n_rows] * (1.0 + 1e-9)


def worst_pulses(P: np.ndarray, heads: np.ndarray, tails: np.ndarray, n_p: int, span: int,
                 min_lag: int = 0, rest: np.ndarray | None = None) -> np.ndarray:
    """(span, C) bound on the response to at most ``n_p`` pulses, one sample each, at any of
    the window's samples j (magnitudes ``P`` (Lw,) [rad/s^2]): at every output sample t (from
    the window's first), the sum of the n_p largest P_j G(t - j) over j with t - j >=
    ``min_lag``, G the kernel ``heads`` (H, C) [lags], ``tails`` (C,) beyond it.

    ``rest`` (Lw,) <= P: only one of the pulses can be as large as P, the others at most
    ``rest``; then also the n_p largest rest_j G(t - j) plus the largest (P_j - rest_j)
    G(t - j) (any such placement is n_p rest-sized pulses and one excess), and the smaller of
    the two bounds holds."""
    if rest is not None:
        full = worst_pulses(P, heads, tails, n_p, span, min_lag)
        if min(n_p, P.size) <= 1:
            return full
        return np.minimum(full, worst_pulses(rest, heads, tails, n_p, span, min_lag)
                          + worst_pulses(P - rest, heads, tails, 1, span, min_lag))
    heads, tails = _shorter(heads, tails)
    Lw, (H, C) = P.size, heads.shape
    n_p = min(n_p, Lw)
    out = np.empty((span, C))
    near = min(span, H + Lw)
    # G(lag) for lags 0 .. near - 1 (the tail sum past the head), 0 below min_lag, after
    # Lw - 1 zeros: output t sees the window's sample j at row t + Lw - 1 - j of it, so its
    # lags are one sliding window of Lw rows, read backwards (a Toeplitz view, no copies).
    lags = np.arange(near)
    G = np.concatenate([heads, tails[None, :]])[np.minimum(lags, H)]
    G[lags < min_lag] = 0.0
    # Far from the window the kernel decays: there a row is bounded from the one before
    # (_decay_rows), not selected anew. Exact up to where that starts.
    G_up, start = _decay_start(G, Lw)
    exact = min(near, start)
    _top_rows(G, P, n_p, 0, exact, out)
    if exact < near:
        out[exact:near] = _decay_rows(G_up, P, n_p, exact, near)
    out[near:] = n_p * float(P.max()) * tails[None, :]
    return out


#: Largest K * kernel length [-] convolved directly rather than by FFT (measured break-even).
DIRECT_MAX = 400_000


def kernel_heads(kernels, n: int, first: int) -> np.ndarray:
    """(n, C): the truncated kernels' heads side by side, zero past their cut and before lag
    ``first`` (only what a convolution with them certainly met)."""
    G = np.zeros((n, len(kernels)))
    for m, (head, _) in enumerate(kernels):
        n_h = min(head.size, n)
        G[first:n_h, m] = head[first:n_h]
    return G


def pulse_response(P: np.ndarray, G: np.ndarray) -> np.ndarray:
    """(Lw, C): y[t, c] = sum_{j <= t} G[t - j, c] P[j] over a window's own samples, G (>= Lw,
    C) [lags] a kernel (its lag-0 row included as it is)."""
    Lw = P.size
    out = np.empty((Lw, G.shape[1]))
    for c in range(G.shape[1]):
        out[:, c] = np.convolve(P, G[:Lw, c])[:Lw]
    return out


def causal(W, g):
    """y[k] >= sum_j g[k - j] W[j] for k < K: a causal convolution with the truncated kernel
    ``g = (head, tail)`` (overlap-add FFT), its cut tail counted at max W."""
    head, tail = g
    K = W.size
    if head.size > 1 and K * min(K, head.size) > DIRECT_MAX:
        y = oaconvolve(W, head)[:K]
    else:  # short: a direct sum is faster than the transforms' set-up
        y = np.convolve(W, head[:K])[:K]
    return np.maximum(y, 0.0) * (1.0 + 1e-9) + tail * float(W.max(initial=0.0)) + 1e-300
