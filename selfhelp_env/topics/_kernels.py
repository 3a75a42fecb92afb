"""Numba kernels of the topic stage: collapsed Gibbs sampling, fold-in and log-likelihood.

Random numbers come from a xoshiro256+ generator whose four-word ``uint64`` state is an explicit
array argument: the caller seeds it from the user's ``numpy.random.Generator`` (see
:func:`seed_state`), the kernel loads it into registers, advances it and writes it back. Nothing
uses numba's global ``np.random`` state, so results do not depend on what else ran in the
process or on which thread runs the kernel, and the same seed gives a bit-identical chain.

Collapsed Gibbs sampler (Eq. 2) with the exact SparseLDA decomposition (Yao, Mimno & McCallum
2009). For token i of word w in document d, with n counts excluding token i,

    p(z_i = t) ∝ (alpha + n_dt)(beta + n_wt) / (W beta + n_t)
              =  alpha beta / (W beta + n_t)                       "s": smoothing, all topics
              +  beta n_dt / (W beta + n_t)                        "r": the document's topics
              +  n_wt (alpha + n_dt) / (W beta + n_t)              "q": the word's topics

s is kept for the whole corpus and r per document, each updated in O(1) per token; q needs one
pass over the word's non-zero topics using the cached coefficient c_t = (alpha + n_dt)/(W beta + n_t).
The word-topic counts are stored as a sparse list per word (topic, count) of capacity
min(T, occurrences of the word); no allocation happens inside the token loop.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_U17 = np.uint64(17)
_U45 = np.uint64(45)
_U19 = np.uint64(19)
_U11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53


def seed_state(rng: np.random.Generator) -> np.ndarray:
    """A fresh xoshiro256+ state (4 x uint64, never all zero) drawn from ``rng``."""
    state = rng.integers(1, np.iinfo(np.uint64).max, size=4, dtype=np.uint64, endpoint=True)
    return state


@njit(cache=True, inline="always")
def _next(s0, s1, s2, s3):
    """One xoshiro256+ step: returns (uniform in [0, 1), new state)."""
    r = s0 + s3
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << _U45) | (s3 >> _U19)
    return (r >> _U11) * _INV53, s0, s1, s2, s3


@njit(cache=True)
def uniform_draws(state, n):
    """``n`` uniforms from the kernel generator (for tests of the generator itself)."""
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    out = np.empty(n, np.float64)
    for i in range(n):
        u, s0, s1, s2, s3 = _next(s0, s1, s2, s3)
        out[i] = u
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3
    return out


# ----------------------------------------------------------------------------------------------
# state construction
#
# Word-topic lists are packed: one integer per non-zero (word, topic) pair, ``count << tb | topic``
# with ``tb`` bits for the topic, so a list sorted in decreasing packed value is sorted by count and
# one load gives both. ``wmeta[2 w]`` is the list offset of word w, ``wmeta[2 w + 1]`` its length.


@njit(cache=True)
def init_state(words, z, n_words, n_topics, wcap, tb, wl_dtype_probe):
    """Packed word-topic lists and topic totals from assignments ``z``.

    ``wcap`` (W,) is each list's capacity (min(T, occurrences of w)). The list array has the
    dtype of ``wl_dtype_probe`` (int32 or int64). Returns (wl, wmeta, nt)."""
    wmeta = np.zeros(2 * n_words, np.int64)
    tot = 0
    for w in range(n_words):
        wmeta[2 * w] = tot
        tot += wcap[w]
    wl = np.zeros(max(tot, 1), wl_dtype_probe.dtype)
    one = wl_dtype_probe.dtype.type(1) << tb
    mask = (1 << tb) - 1
    nt = np.zeros(n_topics, np.int64)
    for i in range(words.shape[0]):
        w = words[i]
        t = z[i]
        nt[t] += 1
        off = wmeta[2 * w]
        end = off + wmeta[2 * w + 1]
        k = off
        while k < end and (wl[k] & mask) != t:
            k += 1
        if k == end:
            wl[k] = one | t
            wmeta[2 * w + 1] += 1
        else:
            wl[k] += one
    sort_word_lists(wl, wmeta)
    return wl, wmeta, nt


@njit(cache=True)
def sort_word_lists(wl, wmeta):
    """Sort each word's packed list by decreasing count (insertion sort; lists are short)."""
    W = wmeta.shape[0] // 2
    for w in range(W):
        off = wmeta[2 * w]
        n = wmeta[2 * w + 1]
        for a in range(off + 1, off + n):
            e = wl[a]
            b = a - 1
            while b >= off and wl[b] < e:
                wl[b + 1] = wl[b]
                b -= 1
            wl[b + 1] = e


@njit(cache=True)
def dense_word_topic(wl, wmeta, n_topics, tb):
    """(W, T) int64 word-topic counts from the packed lists."""
    W = wmeta.shape[0] // 2
    mask = (1 << tb) - 1
    out = np.zeros((W, n_topics), np.int64)
    for w in range(W):
        off = wmeta[2 * w]
        for k in range(off, off + wmeta[2 * w + 1]):
            out[w, wl[k] & mask] = wl[k] >> tb
    return out


@njit(cache=True)
def doc_topic_counts(doc_ptr, z, n_topics):
    """(D, T) int64 document-topic counts from assignments."""
    D = doc_ptr.shape[0] - 1
    out = np.zeros((D, n_topics), np.int64)
    for d in range(D):
        for i in range(doc_ptr[d], doc_ptr[d + 1]):
            out[d, z[i]] += 1
    return out


# ----------------------------------------------------------------------------------------------
# the sampler


@njit(cache=True)
def gibbs_sweeps(doc_ptr, words, z, wl, wmeta, nt, tb, alpha, beta, n_words, state, n_sweeps):
    """``n_sweeps`` full collapsed Gibbs sweeps (Eq. 2), documents in order, tokens in order.

    Updates ``z``, the packed word lists ``wl``/``wmeta``, ``nt`` and ``state`` in place."""
    T = nt.shape[0]
    D = doc_ptr.shape[0] - 1
    wbeta = n_words * beta
    ab = alpha * beta
    mask = (1 << tb) - 1
    one = wl.dtype.type(1) << tb
    inv = np.empty(T, np.float64)  # 1 / (W beta + n_t)
    c = np.empty(T, np.float64)  # (alpha + n_dt) / (W beta + n_t)
    nd = np.zeros(T, np.int64)
    dlist = np.zeros(T, np.int64)
    dpos = np.zeros(T, np.int64)
    qv = np.empty(T, np.float64)
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    touch = 0
    for t in range(T):
        inv[t] = 1.0 / (wbeta + nt[t])
        c[t] = alpha * inv[t]
    N = words.shape[0]
    for _sweep in range(n_sweeps):
        for d in range(D):
            lo = doc_ptr[d]
            hi = doc_ptr[d + 1]
            if lo == hi:
                continue
            dn = 0
            for i in range(lo, hi):
                t = z[i]
                if nd[t] == 0:
                    dpos[t] = dn
                    dlist[dn] = t
                    dn += 1
                nd[t] += 1
            s = 0.0
            for t in range(T):
                s += inv[t]
            s *= ab
            r = 0.0
            for k in range(dn):
                t = dlist[k]
                r += nd[t] * inv[t]
                c[t] = (alpha + nd[t]) * inv[t]
            r *= beta
            for i in range(lo, hi):
                w = words[i]
                old = z[i]
                off = wmeta[2 * w]
                K = wmeta[2 * w + 1]
                if i + 1 < N:  # start the next token's list load early (software prefetch)
                    touch += wl[wmeta[2 * words[i + 1]]]
                # ---- remove token i from the counts
                io = inv[old]
                s -= ab * io
                r -= beta * nd[old] * io
                nd[old] -= 1
                nt[old] -= 1
                io = 1.0 / (wbeta + nt[old])
                inv[old] = io
                s += ab * io
                r += beta * nd[old] * io
                c[old] = (alpha + nd[old]) * io
                if nd[old] == 0:  # drop from the document's topic list
                    p = dpos[old]
                    dn -= 1
                    last = dlist[dn]
                    dlist[p] = last
                    dpos[last] = p
                k = off
                while (wl[k] & mask) != old:
                    k += 1
                e = wl[k] - one
                end = off + K
                if e < one:  # count reached zero: remove (the list stays sorted)
                    K -= 1
                    end -= 1
                    for j in range(k, end):
                        wl[j] = wl[j + 1]
                    wmeta[2 * w + 1] = K
                else:
                    while k + 1 < end and wl[k + 1] > e:
                        wl[k] = wl[k + 1]
                        k += 1
                    wl[k] = e
                # ---- q bucket over the word's topics (cumulative)
                q = 0.0
                for j in range(K):
                    e = wl[off + j]
                    q += c[e & mask] * (e >> tb)
                    qv[j] = q
                u, s0, s1, s2, s3 = _next(s0, s1, s2, s3)
                u *= s + r + q
                if u < q:
                    j = 0
                    while j < K - 1 and qv[j] <= u:
                        j += 1
                    kn = off + j
                    new = wl[kn] & mask
                else:
                    u -= q
                    new = -1
                    if u < r:
                        for j in range(dn):
                            t = dlist[j]
                            u -= beta * nd[t] * inv[t]
                            if u <= 0.0:
                                new = t
                                break
                        if new < 0:
                            u = 0.0  # rounding: fall through to the smoothing bucket
                    else:
                        u -= r
                    if new < 0:
                        new = T - 1
                        for t in range(T):
                            u -= ab * inv[t]
                            if u <= 0.0:
                                new = t
                                break
                    j = 0
                    while j < K and (wl[off + j] & mask) != new:
                        j += 1
                    kn = off + j
                    if j == K:
                        wl[kn] = new  # count 0, bubbled up below
                        K += 1
                        wmeta[2 * w + 1] = K
                # ---- add token i with topic `new`
                e = wl[kn] + one
                while kn > off and wl[kn - 1] < e:
                    wl[kn] = wl[kn - 1]
                    kn -= 1
                wl[kn] = e
                io = inv[new]
                s -= ab * io
                r -= beta * nd[new] * io
                if nd[new] == 0:
                    dpos[new] = dn
                    dlist[dn] = new
                    dn += 1
                nd[new] += 1
                nt[new] += 1
                io = 1.0 / (wbeta + nt[new])
                inv[new] = io
                s += ab * io
                r += beta * nd[new] * io
                c[new] = (alpha + nd[new]) * io
                z[i] = new
            for k in range(dn):
                t = dlist[k]
                nd[t] = 0
                c[t] = alpha * inv[t]
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3
    return touch


@njit(cache=True)
def token_conditional(doc_ptr, words, z, wl, wmeta, nt, tb, alpha, beta, n_words, i):
    """The normalised conditional of token ``i`` as the sampler decomposes it (s + r + q buckets),
    with token i excluded from the counts. State is not modified. For tests against Eq. 2."""
    T = nt.shape[0]
    wbeta = n_words * beta
    mask = (1 << tb) - 1
    d = 0
    while doc_ptr[d + 1] <= i:
        d += 1
    nd = np.zeros(T, np.int64)
    for j in range(doc_ptr[d], doc_ptr[d + 1]):
        nd[z[j]] += 1
    old = z[i]
    w = words[i]
    nd[old] -= 1
    ntx = nt.copy()
    ntx[old] -= 1
    nw = np.zeros(T, np.int64)
    off = wmeta[2 * w]
    for k in range(off, off + wmeta[2 * w + 1]):
        nw[wl[k] & mask] = wl[k] >> tb
    nw[old] -= 1
    p = np.zeros(T, np.float64)
    for t in range(T):
        inv = 1.0 / (wbeta + ntx[t])
        p[t] += alpha * beta * inv  # s
        if nd[t] > 0:
            p[t] += beta * nd[t] * inv  # r
        if nw[t] > 0:
            p[t] += nw[t] * (alpha + nd[t]) * inv  # q
    return p / p.sum()


# ----------------------------------------------------------------------------------------------
# log-likelihood (Griffiths & Steyvers 2004)


@njit(cache=True)
def log_p_w_given_z(wl, wmeta, nt, tb, beta, n_words, lg_table):
    """log P(w | z) = T [lgamma(W b) - W lgamma(b)] + sum_t [sum_w lgamma(n_wt + b) - lgamma(n_t + W b)].

    ``lg_table[n] = lgamma(n + beta)`` for n up to the largest word-topic count."""
    T = nt.shape[0]
    W = n_words
    wbeta = W * beta
    lgb = lg_table[0]
    total = 0.0
    nnz = 0
    for w in range(W):
        off = wmeta[2 * w]
        n = wmeta[2 * w + 1]
        for k in range(off, off + n):
            total += lg_table[wl[k] >> tb]
        nnz += n
    total += (W * T - nnz) * lgb
    for t in range(T):
        total -= math.lgamma(nt[t] + wbeta)
    total += T * (math.lgamma(wbeta) - W * lgb)
    return total


# ----------------------------------------------------------------------------------------------
# fold-in (Eq. 5)


@njit(cache=True)
def fold_in(doc_ptr, words, phi_wt, alpha, n_iter, n_burn, state):
    """Mean topic counts (D, T) of new documents by Gibbs sampling with the topics fixed (Eq. 5).

    ``phi_wt`` is (W, T) float64 (phi transposed: one row per word). Each document runs its own
    chain: initialised from each word's topic posterior alone, then ``n_iter`` sweeps of Eq. 5; the
    document-topic counts are averaged over the sweeps after the first ``n_burn`` (at least the
    last one is used)."""
    T = phi_wt.shape[1]
    D = doc_ptr.shape[0] - 1
    out = np.zeros((D, T), np.float64)
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    nd = np.zeros(T, np.float64)
    acc = np.zeros(T, np.float64)
    p = np.empty(T, np.float64)
    maxlen = 0
    for d in range(D):
        maxlen = max(maxlen, doc_ptr[d + 1] - doc_ptr[d])
    z = np.zeros(maxlen, np.int64)
    n_burn = min(n_burn, n_iter - 1) if n_iter > 0 else 0
    for d in range(D):
        lo = doc_ptr[d]
        n = doc_ptr[d + 1] - lo
        if n == 0:
            continue
        nd[:] = 0.0
        acc[:] = 0.0
        for j in range(n):  # initialise from the topic posterior of each word alone
            w = words[lo + j]
            tot = 0.0
            for t in range(T):
                tot += phi_wt[w, t]
                p[t] = tot
            u, s0, s1, s2, s3 = _next(s0, s1, s2, s3)
            u *= tot
            k = 0
            while k < T - 1 and p[k] <= u:
                k += 1
            z[j] = k
            nd[k] += 1.0
        n_kept = 0
        for it in range(n_iter):
            for j in range(n):
                w = words[lo + j]
                old = z[j]
                nd[old] -= 1.0
                tot = 0.0
                for t in range(T):
                    tot += phi_wt[w, t] * (nd[t] + alpha)
                    p[t] = tot
                u, s0, s1, s2, s3 = _next(s0, s1, s2, s3)
                u *= tot
                k = 0
                while k < T - 1 and p[k] <= u:
                    k += 1
                z[j] = k
                nd[k] += 1.0
            if it >= n_burn:
                for t in range(T):
                    acc[t] += nd[t]
                n_kept += 1
        if n_kept == 0:
            for t in range(T):
                out[d, t] = nd[t]
        else:
            for t in range(T):
                out[d, t] = acc[t] / n_kept
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3
    return out
