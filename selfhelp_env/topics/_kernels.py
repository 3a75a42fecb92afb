"""Numba kernels of the topic stage: collapsed Gibbs sampling, fold-in and log-likelihood.

Random numbers come from a splitmix64 generator (one ``uint64`` word of state, top 53 bits per
uniform) whose state is an explicit array argument: the caller seeds it from the user's
``numpy.random.Generator`` (see :func:`seed_state`), the kernel keeps it in a register, advances
it and writes it back. Nothing uses numba's global ``np.random`` state (which is per thread and
only seedable by calling ``np.random.seed`` inside jitted code), so results do not depend on what
else ran in the process or on which thread runs the kernel: the same seed gives a bit-identical
chain.

Collapsed Gibbs sampler (Eq. 2) with an exact sparse decomposition in the spirit of SparseLDA
(Yao, Mimno & McCallum 2009). For token i of word w in document d, with n counts excluding token i
and the cached coefficient c_t = (alpha + n_dt) / (W beta + n_t),

    p(z_i = t) ∝ (alpha + n_dt)(beta + n_wt) / (W beta + n_t) = n_wt c_t + beta c_t

The first bucket needs one pass over the word's non-zero topics; the second (SparseLDA's s + r
buckets together) has its total kept in O(1) per token and is scanned only when drawn. The
word-topic counts are stored as a packed sparse list per word of capacity min(T, occurrences of
the word); no allocation happens inside the token loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

_U11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0  # 2**-53
_U = np.uint64


@intrinsic
def prefetch(typingctx: Any, arr: Any, idx: Any) -> tuple[Any, Callable[..., Any]]:
    """``llvm.prefetch`` of ``arr[idx]`` (read, keep in all cache levels); a hint, never a fault."""
    sig = types.void(arr, idx)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1]])
        i32 = ir.IntType(32)
        i8p = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(ptr, i8p), ir.Constant(i32, 0), ir.Constant(i32, 3), ir.Constant(i32, 1)])
        return context.get_dummy_value()

    return sig, codegen


def seed_state(rng: np.random.Generator) -> np.ndarray:
    """A fresh one-word splitmix64 state (uint64 array of length 1) drawn from ``rng``."""
    return rng.integers(0, np.iinfo(np.uint64).max, size=1, dtype=np.uint64, endpoint=True)


_SM_G = np.uint64(0x9E3779B97F4A7C15)
_SM_M1 = np.uint64(0xBF58476D1CE4E5B9)
_SM_M2 = np.uint64(0x94D049BB133111EB)
_U30 = np.uint64(30)
_U27 = np.uint64(27)
_U31 = np.uint64(31)


@njit(cache=True, inline="always")
def _next1(x: np.uint64) -> tuple[float, np.uint64]:
    """One splitmix64 step (Steele, Lea & Flood 2014; one register of state): (uniform, new x)."""
    x = x + _SM_G
    z = x
    z = (z ^ (z >> _U30)) * _SM_M1
    z = (z ^ (z >> _U27)) * _SM_M2
    z = z ^ (z >> _U31)
    return (z >> _U11) * _INV53, x


@njit(cache=True)
def uniform_draws(state: np.ndarray, n: int) -> np.ndarray:
    """``n`` uniforms from the kernel generator (for tests of the generator itself)."""
    x = state[0]
    out = np.empty(n, np.float64)
    for i in range(n):
        u, x = _next1(x)
        out[i] = u
    state[0] = x
    return out


# ----------------------------------------------------------------------------------------------
# state construction
#
# Word-topic lists are packed: one integer per non-zero (word, topic) pair, ``count << tb | topic``
# with ``tb`` bits for the topic, so a list sorted in decreasing packed value is sorted by count and
# one load gives both. Word w owns the block ``wl[wptr[w] : wptr[w + 1]]``: ``wl[wptr[w]]`` is the
# list length K, entries follow. Blocks have room for min(T, occurrences of w) entries and are
# rounded up to whole 64-byte cache lines (the caller aligns ``wl``). Each token carries its word's
# block offset (``toff``), so the sampler touches one cache line per token, prefetched ahead.

PREFETCH_DISTANCE = 8  # tokens ahead


def block_offsets(word_counts: np.ndarray, n_topics: int, itemsize: int) -> np.ndarray:
    """(W + 1,) block offsets for the packed lists: header + room for min(T, count) entries rounded
    up to a multiple of 4 (entries past the length are kept zero and read in fours), in whole
    cache lines."""
    line = 64 // itemsize
    cap = (np.minimum(word_counts, n_topics) + 3) // 4 * 4  # the sampler reads lists in fours
    size = (cap + 1 + line - 1) // line * line
    wptr = np.zeros(word_counts.shape[0] + 1, np.int64)
    np.cumsum(size, out=wptr[1:])
    return wptr


@njit(cache=True)
def init_lists(words: np.ndarray, z: np.ndarray, wptr: np.ndarray, wl: np.ndarray, n_topics: int,
               tb: int) -> np.ndarray:
    """Fill the packed lists ``wl`` (zeroed, laid out by ``wptr``) from assignments; returns nt."""
    one = wl.dtype.type(1) << tb
    mask = (1 << tb) - 1
    nt = np.zeros(n_topics, np.int64)
    for i in range(words.shape[0]):
        w = words[i]
        t = z[i]
        nt[t] += 1
        h = wptr[w]
        end = h + 1 + wl[h]
        k = h + 1
        while k < end and (wl[k] & mask) != t:
            k += 1
        if k == end:
            wl[k] = one | t
            wl[h] += 1
        else:
            wl[k] += one
    sort_word_lists(wl, wptr)
    return nt


@njit(cache=True, nogil=True)
def sort_word_lists(wl: np.ndarray, wptr: np.ndarray) -> None:
    """Sort each word's packed list by decreasing count (insertion sort; lists are short and
    nearly sorted after the first sweep)."""
    sort_word_range(wl, wptr, 0, wptr.shape[0] - 1)


@njit(cache=True, nogil=True)
def sort_word_range(wl: np.ndarray, wptr: np.ndarray, lo: int, hi: int) -> None:
    """:func:`sort_word_lists` for the words ``lo <= w < hi``."""
    for w in range(lo, hi):
        h = wptr[w]
        n = wl[h]
        for a in range(h + 2, h + 1 + n):
            e = wl[a]
            b = a - 1
            while b > h and wl[b] < e:
                wl[b + 1] = wl[b]
                b -= 1
            wl[b + 1] = e


@njit(cache=True, nogil=True)
def merge_lists(wl: np.ndarray, local: np.ndarray, wptr: np.ndarray, tb: int, lo: int, hi: int) -> None:
    """The merge of a partitioned sweep (AD-LDA) for the words ``lo <= w < hi``: each word's
    counts become ``sum_p local_p - (P - 1) wl``, the counts of all partitions' assignments,
    written in place of ``wl`` and sorted. ``local`` (P, len(wl)) holds each partition's lists
    after its sweep from a copy of ``wl``. The result is the lists :func:`init_lists` builds from
    the merged assignments, whatever order the partitions ran in; word ranges are independent, so
    threads merge disjoint ranges."""
    P = local.shape[0]
    mask = (1 << tb) - 1
    T = 1 << tb
    acc = np.zeros(T, np.int64)
    seen = np.zeros(T, np.bool_)
    order = np.empty(T, np.int64)
    for w in range(lo, hi):
        h = wptr[w]
        n = 0
        K = wl[h]
        for k in range(h + 1, h + 1 + K):
            t = wl[k] & mask
            acc[t] -= (P - 1) * (wl[k] >> tb)
            seen[t] = True
            order[n] = t
            n += 1
        for p in range(P):
            for k in range(h + 1, h + 1 + local[p, h]):
                t = local[p, k] & mask
                acc[t] += local[p, k] >> tb
                if not seen[t]:
                    seen[t] = True
                    order[n] = t
                    n += 1
        m = 0
        for j in range(n):
            t = order[j]
            if acc[t] > 0:
                wl[h + 1 + m] = (acc[t] << tb) | t
                m += 1
            acc[t] = 0
            seen[t] = False
        for k in range(h + 1 + m, h + 1 + max(K, m)):
            wl[k] = 0  # entries past the length stay zero (the sampler reads lists in fours)
        wl[h] = m
    sort_word_range(wl, wptr, lo, hi)


@njit(cache=True)
def dense_word_topic(wl: np.ndarray, wptr: np.ndarray, n_topics: int, tb: int) -> np.ndarray:
    """(W, T) int64 word-topic counts from the packed lists."""
    W = wptr.shape[0] - 1
    mask = (1 << tb) - 1
    out = np.zeros((W, n_topics), np.int64)
    for w in range(W):
        h = wptr[w]
        for k in range(h + 1, h + 1 + wl[h]):
            out[w, wl[k] & mask] = wl[k] >> tb
    return out


@njit(cache=True)
def doc_topic_counts(doc_ptr: np.ndarray, z: np.ndarray, n_topics: int) -> np.ndarray:
    """(D, T) int64 document-topic counts from assignments."""
    D = doc_ptr.shape[0] - 1
    out = np.zeros((D, n_topics), np.int64)
    for d in range(D):
        for i in range(doc_ptr[d], doc_ptr[d + 1]):
            out[d, z[i]] += 1
    return out


# ----------------------------------------------------------------------------------------------
# the sampler


@njit(cache=True, error_model="numpy", nogil=True)
def gibbs_sweeps(doc_ptr: np.ndarray, toff: np.ndarray, z: np.ndarray, wl: np.ndarray, wptr: np.ndarray, nt: np.ndarray,
                 tb: int, alpha: float, beta: float, n_words: int, state: np.ndarray, n_sweeps: int) -> None:
    """``n_sweeps`` full collapsed Gibbs sweeps (Eq. 2), documents in order, tokens in order.

    Per token, with counts excluding the token and c_t = (alpha + n_dt) / (W beta + n_t):

        p(t) ∝ n_wt c_t  (bucket q, over the word's non-zero topics)  +  beta c_t  (all topics)

    which is Eq. 2 exactly ((alpha + n_dt)(beta + n_wt)/(W beta + n_t) = n_wt c_t + beta c_t).
    The second bucket is SparseLDA's s + r; its total beta sum_t c_t is kept in O(1) per token and
    it is scanned only when drawn (a few percent of tokens). The word's list is scanned once, with
    the token's own count still in it: that one unit of mass (c_old on the token's current topic)
    is excluded by rejection, i.e. a draw landing in it is redrawn, which samples the excluded
    conditional exactly. A token that keeps its topic changes no list. Lists are re-sorted by
    count at the start of every sweep.

    Indices in the token loop are unsigned (``_U``): numba then emits no negative-index
    wraparound code; ``error_model="numpy"`` drops the zero-division checks (denominators are
    >= W beta > 0).

    ``toff[i]`` is the list block offset of token i's word. Updates ``z``, ``wl``, ``nt`` and
    ``state`` in place. ``doc_ptr`` may be a contiguous block of the documents (a slice of the
    corpus' pointers: token indices stay global), which is how a partitioned sweep runs one
    partition; the kernel releases the GIL, so partitions run in threads."""
    T = nt.shape[0]
    D = doc_ptr.shape[0] - 1
    N = _U(toff.shape[0])
    wbeta = n_words * beta
    mask = wl.dtype.type((1 << tb) - 1)
    utb = wl.dtype.type(tb)
    one = wl.dtype.type(1) << utb
    c = np.empty(T, np.float64)
    nd = np.zeros(T, np.int64)
    qv = np.empty(T + 4, np.float64)
    x = state[0]
    u0 = _U(0)
    u1 = _U(1)
    upf = _U(PREFETCH_DISTANCE)
    two_lines = T > 15
    for _sweep in range(n_sweeps):
        sort_word_lists(wl, wptr)
        for d in range(D):
            lo = _U(doc_ptr[d])
            hi = _U(doc_ptr[d + 1])
            if lo == hi:
                continue
            for i in range(lo, hi):
                nd[_U(z[i])] += 1
            csum = 0.0
            for t in range(T):
                ct = (alpha + nd[t]) / (wbeta + nt[t])
                c[t] = ct
                csum += ct
            for i in range(lo, hi):
                if i + upf < N:
                    pf = _U(toff[i + upf])
                    # an @intrinsic is called without its typingctx (numba passes it); its stub does not know
                    prefetch(wl, pf)  # type: ignore[call-arg]
                    if two_lines:
                        prefetch(wl, pf + _U(16))
                h = _U(toff[i])
                old = z[i]
                uold = _U(old)
                K = _U(wl[h])
                off = h + u1
                # ---- remove token i from the document and topic counts
                c_keep = c[uold]
                csum_keep = csum
                nd[uold] -= 1
                nt[uold] -= 1
                c_old = (alpha + nd[uold]) / (wbeta + nt[uold])
                c[uold] = c_old
                csum += c_old - c_keep
                # ---- q bucket over the word's topics, own count excluded on the fly
                q = 0.0
                K4 = (K + _U(3)) & ~_U(3)  # entries past K are zero: pad to a multiple of 4
                j: int | np.uint64  # a range index here, an unsigned position below
                for j in range(u0, K4, _U(4)):
                    e0 = wl[off + j]
                    e1 = wl[off + j + u1]
                    e2 = wl[off + j + _U(2)]
                    e3 = wl[off + j + _U(3)]
                    q += c[_U(e0 & mask)] * (e0 >> utb)
                    qv[j] = q
                    q += c[_U(e1 & mask)] * (e1 >> utb)
                    qv[j + u1] = q
                    q += c[_U(e2 & mask)] * (e2 >> utb)
                    qv[j + _U(2)] = q
                    q += c[_U(e3 & mask)] * (e3 >> utb)
                    qv[j + _U(3)] = q
                tot = q + beta * csum
                while True:
                    u, x = _next1(x)
                    u *= tot
                    found = False
                    kn = u0
                    if u < q:
                        j = u0  # branch-free search: entries of the cumulative sum <= u
                        for jj in range(u0, K4, _U(4)):
                            j += _U(qv[jj] <= u) + _U(qv[jj + u1] <= u) + _U(qv[jj + _U(2)] <= u) + _U(qv[jj + _U(3)] <= u)
                        kn = off + j
                        new = _U(wl[kn] & mask)
                        found = True
                        if new == uold and u >= qv[j] - c_old:
                            continue  # the token's own count (excluded mass): draw again
                    else:
                        u = (u - q) / beta
                        new = _U(T - 1)
                        for t in range(T):
                            u -= c[t]
                            if u < 0.0:
                                new = _U(t)
                                break
                    break
                if new == uold:  # the token keeps its topic: restore the cached values
                    nd[uold] += 1
                    nt[uold] += 1
                    c[uold] = c_keep
                    csum = csum_keep
                    continue
                # ---- move the token from `old` to `new` in the word's list
                kold = off
                while _U(wl[kold] & mask) != uold:
                    kold += u1
                e = wl[kold] - one
                if e < one:  # count reached zero: move the last entry into its place
                    K -= u1
                    last = off + K
                    wl[kold] = wl[last]
                    wl[last] = 0
                    if kn == last:
                        kn = kold
                    wl[h] = K
                else:
                    wl[kold] = e
                if not found:
                    j = u0
                    while j < K and _U(wl[off + j] & mask) != new:
                        j += u1
                    kn = off + j
                    if j == K:
                        wl[kn] = new  # count 0, incremented below
                        K += u1
                        wl[h] = K
                wl[kn] += one
                # ---- add token i with topic `new`
                nd[new] += 1
                nt[new] += 1
                c_new = (alpha + nd[new]) / (wbeta + nt[new])
                csum += c_new - c[new]
                c[new] = c_new
                z[i] = new
            for i in range(lo, hi):
                nd[_U(z[i])] = 0
    state[0] = x


@njit(cache=True)
def token_conditional(doc_ptr: np.ndarray, toff: np.ndarray, z: np.ndarray, wl: np.ndarray, nt: np.ndarray, tb: int,
                      alpha: float, beta: float, n_words: int, i: int) -> np.ndarray:
    """The normalised conditional of token ``i`` as the sampler decomposes it (n_wt c_t + beta c_t,
    c_t = (alpha + n_dt)/(W beta + n_t)), token i excluded. State is not modified. For tests
    against Eq. 2."""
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
    nd[old] -= 1
    ntx = nt.copy()
    ntx[old] -= 1
    c = (alpha + nd) / (wbeta + ntx)
    p = beta * c  # smoothing bucket (SparseLDA's s + r)
    h = toff[i]
    for k in range(h + 1, h + 1 + wl[h]):
        t = wl[k] & mask
        p[t] += ((wl[k] >> tb) - (t == old)) * c[t]  # q bucket
    result: np.ndarray = p / p.sum()
    return result


# ----------------------------------------------------------------------------------------------
# log-likelihood (Griffiths & Steyvers 2004)


@njit(cache=True)
def log_p_w_given_z(wl: np.ndarray, wptr: np.ndarray, nt: np.ndarray, tb: int, beta: float, n_words: int,
                    lg_table: np.ndarray) -> float:
    """log P(w | z) = T [lgamma(W b) - W lgamma(b)] + sum_t [sum_w lgamma(n_wt + b) - lgamma(n_t + W b)].

    ``lg_table[n] = lgamma(n + beta)`` for n up to the largest word-topic count."""
    T = nt.shape[0]
    W = n_words
    wbeta = W * beta
    lgb = lg_table[0]
    total = 0.0
    nnz = 0
    for w in range(wptr.shape[0] - 1):
        h = wptr[w]
        n = wl[h]
        for k in range(h + 1, h + 1 + n):
            total += lg_table[wl[k] >> tb]
        nnz += n
    total += (W * T - nnz) * lgb
    for t in range(T):
        total -= math.lgamma(nt[t] + wbeta)
    total += T * (math.lgamma(wbeta) - W * lgb)
    result: float = total
    return result


# ----------------------------------------------------------------------------------------------
# fold-in (Eq. 5)


@njit(cache=True)
def fold_in(doc_ptr: np.ndarray, words: np.ndarray, phi_wt: np.ndarray, alpha: float, n_iter: int, n_burn: int,
            state: np.ndarray) -> np.ndarray:
    """Mean topic counts (D, T) of new documents by Gibbs sampling with the topics fixed (Eq. 5).

    ``phi_wt`` is (W, T) float64 (phi transposed: one row per word). Each document runs its own
    chain: initialised from each word's topic posterior alone, then ``n_iter`` sweeps of Eq. 5; the
    document-topic counts are averaged over the sweeps after the first ``n_burn`` (at least the
    last one is used)."""
    T = phi_wt.shape[1]
    D = doc_ptr.shape[0] - 1
    out = np.zeros((D, T), np.float64)
    x = state[0]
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
            u, x = _next1(x)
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
                u, x = _next1(x)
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
    state[0] = x
    return out
