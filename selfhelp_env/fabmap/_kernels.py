"""numba kernels of the FAB-MAP stage: Chow-Liu learning (Prim's maximum spanning tree with
mutual-information rows computed on the fly from sparse co-occurrence counts), inverted-index
observation likelihoods (FAB-MAP 2.0 style, cost grows with the words present) and the
sequential posterior ("All" mode, optional openFABMAP motion model).

All sparse binary matrices are passed as CSR/CSC ``indptr`` / ``indices`` pairs with sorted
indices."""

from __future__ import annotations

import numpy as np
from numba import njit


# --------------------------------------------------------------------------- Chow-Liu tree
@njit(cache=True)
def _mi_cells(n11: int, ca: int, cb: int, n: int, logn: np.ndarray, lpa1: float, lpa0: float, lpb1: float,
              lpb0: float) -> float:
    """openFABMAP mutual information of one word pair: unsmoothed joints n_xy / N, smoothed
    marginals (log ``lp``), summed over the four cells (cells with a zero joint skipped)."""
    n10 = ca - n11
    n01 = cb - n11
    n00 = n - ca - cb + n11
    acc = 0.0
    inv = 1.0 / n
    if n00 > 0:
        acc += n00 * inv * (logn[n00] - lpa0 - lpb0)
    if n01 > 0:
        acc += n01 * inv * (logn[n01] - lpa0 - lpb1)
    if n10 > 0:
        acc += n10 * inv * (logn[n10] - lpa1 - lpb0)
    if n11 > 0:
        acc += n11 * inv * (logn[n11] - lpa1 - lpb1)
    return acc


@njit(cache=True)
def chowliu_prim(row_ptr: np.ndarray, row_idx: np.ndarray, col_ptr: np.ndarray, col_idx: np.ndarray, counts: np.ndarray,
                 n_rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Maximum spanning tree of the complete mutual-information graph by Prim's algorithm.

    MI rows are computed when a vertex joins the tree from its co-occurrence counts (images that
    contain the vertex, then the words of those images), so memory is O(V) and time
    O(V^2 + sum_images words^2). Returns ``(prim_parent, edge_mi)``: the tree as parent
    pointers from vertex 0 (``prim_parent[0] = -1``) and the MI of each vertex's edge.
    Ties keep the earliest-found, lowest-index candidate (deterministic).
    """
    v = counts.shape[0]
    n = n_rows
    logn = np.empty(n + 1)
    logn[0] = 0.0
    for k in range(1, n + 1):
        logn[k] = np.log(k / n)
    lp1 = np.empty(v)
    lp0 = np.empty(v)
    for a in range(v):
        p = 0.98 * counts[a] / n + 0.01
        lp1[a] = np.log(p)
        lp0[a] = np.log(1.0 - p)
    in_tree = np.zeros(v, dtype=np.bool_)
    best = np.full(v, -np.inf)
    parent = np.full(v, -1, dtype=np.int64)
    cnt = np.zeros(v, dtype=np.int64)
    edge_mi = np.zeros(v)
    u = 0
    in_tree[0] = True
    for _step in range(v - 1):
        # co-occurrence counts of u with every word
        for p in range(col_ptr[u], col_ptr[u + 1]):
            r = col_idx[p]
            for k in range(row_ptr[r], row_ptr[r + 1]):
                cnt[row_idx[k]] += 1
        cu = counts[u]
        a1 = lp1[u]
        a0 = lp0[u]
        nxt = -1
        nbest = -np.inf
        for w in range(v):
            if in_tree[w]:
                continue
            mi = _mi_cells(cnt[w], cu, counts[w], n, logn, a1, a0, lp1[w], lp0[w])
            if mi > best[w]:
                best[w] = mi
                parent[w] = u
            if best[w] > nbest or nxt < 0:
                nbest = best[w]
                nxt = w
        for p in range(col_ptr[u], col_ptr[u + 1]):
            r = col_idx[p]
            for k in range(row_ptr[r], row_ptr[r + 1]):
                cnt[row_idx[k]] = 0
        in_tree[nxt] = True
        edge_mi[nxt] = nbest
        u = nxt
    return parent, edge_mi


@njit(cache=True)
def pair_counts(row_ptr: np.ndarray, row_idx: np.ndarray, col_ptr: np.ndarray, col_idx: np.ndarray, a: np.ndarray,
                b: np.ndarray) -> np.ndarray:
    """Number of rows where both word a[k] and word b[k] are present, for each k."""
    out = np.zeros(a.shape[0], dtype=np.int64)
    mark = np.zeros(row_ptr.shape[0] - 1, dtype=np.bool_)
    for k in range(a.shape[0]):
        for p in range(col_ptr[a[k]], col_ptr[a[k] + 1]):
            mark[col_idx[p]] = True
        c = 0
        for p in range(col_ptr[b[k]], col_ptr[b[k] + 1]):
            if mark[col_idx[p]]:
                c += 1
        out[k] = c
        for p in range(col_ptr[a[k]], col_ptr[a[k] + 1]):
            mark[col_idx[p]] = False
    return out


@njit(cache=True)
def mutual_information_pairs(counts: np.ndarray, n11: np.ndarray, a: np.ndarray, b: np.ndarray, n: int) -> np.ndarray:
    """openFABMAP mutual information of word pairs (a[k], b[k]) with joint counts n11[k]."""
    logn = np.empty(n + 1)
    logn[0] = 0.0
    for k in range(1, n + 1):
        logn[k] = np.log(k / n)
    out = np.empty(a.shape[0])
    for k in range(a.shape[0]):
        pa = 0.98 * counts[a[k]] / n + 0.01
        pb = 0.98 * counts[b[k]] / n + 0.01
        out[k] = _mi_cells(n11[k], counts[a[k]], counts[b[k]], n, logn,
                           np.log(pa), np.log(1.0 - pa), np.log(pb), np.log(1.0 - pb))
    return out


# --------------------------------------------------------------------------- likelihoods
@njit(cache=True)
def query_table_sums(q_ptr: np.ndarray, q_idx: np.ndarray, parent: np.ndarray, ch_ptr: np.ndarray, ch_idx: np.ndarray,
                     tab: np.ndarray, v: int) -> np.ndarray:
    """sum_q tab[q, z_q, z_parent(q)] for every query, visiting only the words present and the
    children of present words: ``sum_q tab[q,0,0]`` plus corrections. ``tab``: (V, 2, 2)."""
    nq = q_ptr.shape[0] - 1
    base0 = 0.0
    for q in range(v):
        base0 += tab[q, 0, 0]
    out = np.empty(nq)
    z = np.zeros(v, dtype=np.bool_)
    for i in range(nq):
        for k in range(q_ptr[i], q_ptr[i + 1]):
            z[q_idx[k]] = True
        s = 0.0
        for k in range(q_ptr[i], q_ptr[i + 1]):
            q = q_idx[k]
            zp = 1 if z[parent[q]] else 0
            s += tab[q, 1, zp] - tab[q, 0, 0]
            for m in range(ch_ptr[q], ch_ptr[q + 1]):
                c = ch_idx[m]
                if not z[c]:
                    s += tab[c, 0, 1] - tab[c, 0, 0]
        out[i] = base0 + s
        for k in range(q_ptr[i], q_ptr[i + 1]):
            z[q_idx[k]] = False
    return out


@njit(cache=True)
def location_defaults(l_ptr: np.ndarray, l_idx: np.ndarray, d1: np.ndarray) -> np.ndarray:
    """openFABMAP FAB-MAP 2.0 ``defaults``: sum of d1 over the words of each location."""
    nl = l_ptr.shape[0] - 1
    out = np.zeros(nl)
    for j in range(nl):
        s = 0.0
        for k in range(l_ptr[j], l_ptr[j + 1]):
            s += d1[l_idx[k]]
        out[j] = s
    return out


@njit(cache=True)
def _index_row(i: int, q_ptr: np.ndarray, q_idx: np.ndarray, z: np.ndarray, post_ptr: np.ndarray, post_idx: np.ndarray,
               defaults: np.ndarray, parent: np.ndarray, ch_ptr: np.ndarray, ch_idx: np.ndarray, d2: np.ndarray,
               d3: np.ndarray, d4: np.ndarray, row: np.ndarray) -> None:
    """One query's relative log-likelihoods into ``row`` (``z`` must mark query i's words)."""
    for j in range(defaults.shape[0]):
        row[j] = defaults[j]
    for k in range(q_ptr[i], q_ptr[i + 1]):
        q = q_idx[k]
        e = d4[q] if z[parent[q]] else d3[q]
        for p in range(post_ptr[q], post_ptr[q + 1]):
            row[post_idx[p]] += e
        for m in range(ch_ptr[q], ch_ptr[q + 1]):
            c = ch_idx[m]
            if not z[c]:
                e2 = d2[c]
                for p in range(post_ptr[c], post_ptr[c + 1]):
                    row[post_idx[p]] += e2


@njit(cache=True)
def index_loglik(q_ptr: np.ndarray, q_idx: np.ndarray, post_ptr: np.ndarray, post_idx: np.ndarray, defaults: np.ndarray,
                 base: np.ndarray, parent: np.ndarray, ch_ptr: np.ndarray, ch_idx: np.ndarray, d2: np.ndarray,
                 d3: np.ndarray, d4: np.ndarray, v: int) -> np.ndarray:
    """Inverted-index likelihoods (openFABMAP ``FabMap2::getIndexLikelihoods``):
    ``out[i, l] = base[i] + defaults[l] + sum over words q present in query i and location l of
    (d4[q] if the query has q's parent else d3[q]) + sum over children c of present words, absent
    from the query and present in l, of d2[c]``. Cost grows with the words present and their
    posting lists, not with the vocabulary."""
    nq = q_ptr.shape[0] - 1
    nl = defaults.shape[0]
    out = np.empty((nq, nl))
    z = np.zeros(v, dtype=np.bool_)
    for i in range(nq):
        row = out[i]
        for k in range(q_ptr[i], q_ptr[i + 1]):
            z[q_idx[k]] = True
        _index_row(i, q_ptr, q_idx, z, post_ptr, post_idx, defaults, parent, ch_ptr, ch_idx, d2, d3, d4, row)
        b = base[i]
        if b != 0.0:
            for j in range(nl):
                row[j] += b
        for k in range(q_ptr[i], q_ptr[i + 1]):
            z[q_idx[k]] = False
    return out


@njit(cache=True)
def index_localize(q_ptr: np.ndarray, q_idx: np.ndarray, post_ptr: np.ndarray, post_idx: np.ndarray,
                   defaults: np.ndarray, s_ptr: np.ndarray, s_idx: np.ndarray, s_defaults: np.ndarray,
                   use_samples: bool, new_rel: np.ndarray, parent: np.ndarray, ch_ptr: np.ndarray,
                   ch_idx: np.ndarray, d2: np.ndarray, d3: np.ndarray, d4: np.ndarray, v: int,
                   smoothing: float) -> np.ndarray:
    """Fused FAB-MAP 2.0 localisation: per query, the relative log-likelihoods of the map, the
    sampled new place (log mean over the sampling-set index) or ``new_rel[i]`` (mean field,
    relative), and the smoothed posterior, without storing a (Q, L) likelihood matrix.
    Returns (Q, L + 1), column 0 the new place."""
    nq = q_ptr.shape[0] - 1
    nl = defaults.shape[0]
    ns = s_defaults.shape[0]
    out = np.empty((nq, nl + 1))
    vals = np.empty(nl + 1)
    srow = np.empty(ns)
    z = np.zeros(v, dtype=np.bool_)
    for i in range(nq):
        for k in range(q_ptr[i], q_ptr[i + 1]):
            z[q_idx[k]] = True
        _index_row(i, q_ptr, q_idx, z, post_ptr, post_idx, defaults, parent, ch_ptr, ch_idx, d2, d3, d4,
                   vals[1:])
        if use_samples:
            _index_row(i, q_ptr, q_idx, z, s_ptr, s_idx, s_defaults, parent, ch_ptr, ch_idx, d2, d3, d4, srow)
            mx = -np.inf
            for j in range(ns):
                if srow[j] > mx:
                    mx = srow[j]
            acc = 0.0
            for j in range(ns):
                acc += np.exp(srow[j] - mx)
            vals[0] = mx + np.log(acc) - np.log(ns)
        else:
            vals[0] = new_rel[i]
        _normalise(vals, nl + 1, smoothing, out[i])
        for k in range(q_ptr[i], q_ptr[i + 1]):
            z[q_idx[k]] = False
    return out


@njit(cache=True)
def logmeanexp_rows(x: np.ndarray) -> np.ndarray:
    """log mean_j exp(x[i, j]) per row (max-shifted); -inf for rows of -inf; requires >= 1 column."""
    nq, ns = x.shape
    out = np.empty(nq)
    for i in range(nq):
        m = -np.inf
        for j in range(ns):
            if x[i, j] > m:
                m = x[i, j]
        if m == -np.inf:
            out[i] = -np.inf
            continue
        s = 0.0
        for j in range(ns):
            s += np.exp(x[i, j] - m)
        out[i] = m + np.log(s) - np.log(ns)
    return out


# --------------------------------------------------------------------------- posterior
@njit(cache=True)
def _normalise(vals: np.ndarray, m1: int, smoothing: float, out: np.ndarray) -> None:
    """out[:m1] = s * softmax(vals[:m1]) + (1 - s) / m1."""
    mx = -np.inf
    for k in range(m1):
        if vals[k] > mx:
            mx = vals[k]
    if mx == -np.inf:  # every hypothesis impossible: fall back to uniform (documented)
        for k in range(m1):
            out[k] = 1.0 / m1
        return
    tot = 0.0
    for k in range(m1):
        out[k] = np.exp(vals[k] - mx)
        tot += out[k]
    for k in range(m1):
        out[k] = smoothing * (out[k] / tot) + (1.0 - smoothing) / m1


@njit(cache=True)
def sequential_posterior_kernel(loc_ll: np.ndarray, new_ll: np.ndarray, window: int, smoothing: float, motion: bool,
                                p_new: float, bias: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sequential ("All" mode) posterior. Query i is scored against locations j < i - window and
    the new place. Returns ``(prob (N, N), new_prob (N,), n_candidates (N,))`` where
    ``prob[i, j]`` is the smoothed posterior of location j (0 for non-candidates).

    With ``motion`` the prior follows openFABMAP's ``normaliseDistribution`` with
    ``MOTION_MODEL`` exactly (the previous query's smoothed posterior, index 0 = new place)."""
    n = new_ll.shape[0]
    prob = np.zeros((n, n))
    new_prob = np.empty(n)
    ncand = np.empty(n, dtype=np.int64)
    vals = np.empty(n + 1)
    cur = np.empty(n + 1)
    prev = np.empty(n + 1)
    n_prev = 0  # size of prev (0 = no previous query)
    log_pnew = np.log(p_new)
    for i in range(n):
        m = i - window
        if m < 0:
            m = 0
        ncand[i] = m
        if motion:
            vals[0] = new_ll[i] + log_pnew
            if n_prev > 2:
                last = n_prev - 1
                if last > m:
                    last = m
                vals[1] = loc_ll[i, 0] + np.log(
                    (2 * (1 - bias) * prev[1] + prev[1] + 2 * bias * prev[2]) / 3)
                for k in range(2, last):
                    vals[k] = loc_ll[i, k - 1] + np.log(
                        (2 * (1 - bias) * prev[k - 1] + prev[k] + 2 * bias * prev[k + 1]) / 3)
                if last >= 2:
                    vals[last] = loc_ll[i, last - 1] + np.log(
                        (2 * (1 - bias) * prev[last - 1] + prev[last] + 2 * bias * prev[last]) / 3)
                for k in range(last + 1, m + 1):
                    vals[k] = loc_ll[i, k - 1]
            else:
                for k in range(1, m + 1):
                    vals[k] = loc_ll[i, k - 1]
        else:
            vals[0] = new_ll[i]
            for k in range(1, m + 1):
                vals[k] = loc_ll[i, k - 1]
        _normalise(vals, m + 1, smoothing, cur)
        new_prob[i] = cur[0]
        for k in range(1, m + 1):
            prob[i, k - 1] = cur[k]
        if motion:
            for k in range(m + 1):
                prev[k] = cur[k]
            n_prev = m + 1
    return prob, new_prob, ncand


@njit(cache=True)
def localize_kernel(loc_ll: np.ndarray, new_ll: np.ndarray, smoothing: float) -> np.ndarray:
    """Posterior of each query over a fixed map and the new place (uniform prior, smoothing):
    returns (Q, L + 1) with column 0 the new place."""
    nq, nl = loc_ll.shape
    out = np.empty((nq, nl + 1))
    vals = np.empty(nl + 1)
    for i in range(nq):
        vals[0] = new_ll[i]
        for j in range(nl):
            vals[j + 1] = loc_ll[i, j]
        _normalise(vals, nl + 1, smoothing, out[i])
    return out


@njit(cache=True)
def dense_loglik_reference(zq: np.ndarray, zl: np.ndarray, parent: np.ndarray, log_t: np.ndarray) -> np.ndarray:
    """FAB-MAP 1.0 as openFABMAP's ``FabMap1::getLikelihoods`` loops: for every query, location
    and word, ``log_t[q, z_q, z_parent(q), L_q]``. O(Q L V): a same-run timing reference and a
    cross-check of the inverted index, not for production use."""
    nq, v = zq.shape
    nl = zl.shape[0]
    out = np.empty((nq, nl))
    for i in range(nq):
        for j in range(nl):
            s = 0.0
            for q in range(v):
                s += log_t[q, zq[i, q], zq[i, parent[q]], zl[j, q]]
            out[i, j] = s
    return out
