"""Topic-stage benchmark: collapsed Gibbs throughput (token samples per second, one thread) of our
sampler, the `lda` package and tomotopy (workers=1) on the same synthetic corpus in the same run.

Corpus: planted LDA at the paper's scale (2,800 documents, 11,000 words, about 400 tokens each;
50 planted topics). Every sampler gets the same number of burn-in sweeps (not timed) and is then
timed over a few runs of ``--sweeps`` sweeps each, ours and tomotopy's runs interleaved; medians are
reported (wall clock; CPU-time medians and the median of paired run ratios are reported too,
since the machine is shared). numba compilation is excluded (one warm-up sweep before the burn-in). The `lda` package
cannot continue a chain, so it is timed on whole fits of ``--lda-sweeps`` sweeps from scratch (its
dense sampler costs the same per token from the first sweep). ``ours_fit_tok_s`` is the public
``LDA.fit`` from scratch including initialisation and log P(w|z) after every sweep.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time

import numpy as np

from benches._common import peak_rss_mb

log = logging.getLogger("bench.topics")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--quick", action="store_true", help="a quarter-size corpus and fewer sweeps")
    p.add_argument("--topics", default="50,200", help="comma-separated T values")
    p.add_argument("--repeats", type=int, default=9, help="timed runs per sampler (interleaved)")
    p.add_argument("--sweeps", type=int, default=3, help="sweeps per timed run")
    p.add_argument("--burn", type=int, default=100, help="untimed burn-in sweeps before timing")
    p.add_argument("--lda-sweeps", type=int, default=3, help="sweeps per timed `lda` fit (at most 3 fits)")
    p.add_argument("--seed", type=int, default=0)


def _tomotopy_model(tp, X, T, alpha, beta, seed):
    mdl = tp.LDAModel(k=T, alpha=alpha, eta=beta, seed=seed + 1)
    mdl.optim_interval = 0  # fixed symmetric priors, as in Eq. 2
    for d in range(X.shape[0]):
        row = X.getrow(d)
        words = np.repeat(row.indices, row.data)
        if words.size:
            mdl.add_doc([str(w) for w in words])
    return mdl


def _bench_T(X, T: int, args) -> dict:
    from selfhelp_env.topics import LDA, GibbsChain

    alpha, beta = 50.0 / T, 0.1
    n_tok = int(X.sum())
    out: dict = {"T": T, "alpha": alpha, "beta": beta, "tokens": n_tok, "sweeps_per_run": args.sweeps,
                 "burn_in_sweeps": args.burn}

    chain = GibbsChain(X, T, alpha, beta, np.random.default_rng(args.seed))
    chain.sweep(1)  # compile (or load the numba cache) outside the timing
    t = time.perf_counter()
    chain.sweep(args.burn)
    out["ours_burn_tok_s"] = args.burn * n_tok / (time.perf_counter() - t)

    try:
        import tomotopy as tp
    except ImportError:  # optional `bench` extra
        tp = None
    mdl = None
    if tp is not None:
        mdl = _tomotopy_model(tp, X, T, alpha, beta, args.seed)
        t = time.perf_counter()
        mdl.train(args.burn, workers=1)
        out["tomotopy_burn_tok_s"] = args.burn * n_tok / (time.perf_counter() - t)

    ours, theirs, ours_cpu, theirs_cpu, paired = [], [], [], [], []
    for _ in range(args.repeats):  # interleaved so both see the same machine load
        t, c = time.perf_counter(), time.process_time()
        chain.sweep(args.sweeps)
        ours.append(args.sweeps * n_tok / (time.perf_counter() - t))
        ours_cpu.append(args.sweeps * n_tok / (time.process_time() - c))
        if mdl is not None:
            t, c = time.perf_counter(), time.process_time()
            mdl.train(args.sweeps, workers=1)
            theirs.append(args.sweeps * n_tok / (time.perf_counter() - t))
            theirs_cpu.append(args.sweeps * n_tok / (time.process_time() - c))
            paired.append(ours[-1] / theirs[-1])
    out["ours_tok_s"] = statistics.median(ours)
    out["ours_runs_tok_s"] = ours
    out["ours_cpu_tok_s"] = statistics.median(ours_cpu)
    out["ours_final_loglik_per_token"] = chain.log_p_w_given_z() / n_tok
    if mdl is not None:
        out["tomotopy_tok_s"] = statistics.median(theirs)
        out["tomotopy_runs_tok_s"] = theirs
        out["ratio_vs_tomotopy"] = out["ours_tok_s"] / out["tomotopy_tok_s"]
        out["tomotopy_cpu_tok_s"] = statistics.median(theirs_cpu)
        out["ratio_vs_tomotopy_cpu"] = out["ours_cpu_tok_s"] / out["tomotopy_cpu_tok_s"]
        out["ratio_vs_tomotopy_paired_median"] = statistics.median(paired)
    else:
        out["tomotopy_tok_s"] = None
        out["ratio_vs_tomotopy"] = None

    try:
        import lda as lda_pkg
    except ImportError:
        lda_pkg = None
    if lda_pkg is not None:
        logging.getLogger("lda").setLevel(logging.WARNING)
        Xd = X.toarray().astype(np.int64)
        runs = []
        for r in range(min(args.repeats, 3)):
            model = lda_pkg.LDA(n_topics=T, n_iter=args.lda_sweeps, alpha=alpha, eta=beta, random_state=r + 1,
                                refresh=10 ** 9)
            t = time.perf_counter()
            model.fit(Xd)
            runs.append(args.lda_sweeps * n_tok / (time.perf_counter() - t))
        out["lda_tok_s"] = statistics.median(runs)
        out["lda_runs_tok_s"] = runs
        out["ratio_vs_lda"] = out["ours_tok_s"] / out["lda_tok_s"]
    else:
        out["lda_tok_s"] = None
        out["ratio_vs_lda"] = None

    n_fit = max(args.sweeps, 10)
    t = time.perf_counter()
    LDA(T, alpha, beta, n_iter=n_fit, seed=args.seed).fit(X)
    out["ours_fit_tok_s"] = n_fit * n_tok / (time.perf_counter() - t)
    out["ours_fit_sweeps"] = n_fit
    log.info("T=%d: ours %.3g tok/s, tomotopy %s, lda %s", T, out["ours_tok_s"], out["tomotopy_tok_s"], out["lda_tok_s"])
    return out


def _bench_retrieval(X, args) -> dict:
    from selfhelp_env.topics import LDA, RetrievalModel

    model = LDA(50, n_iter=5, seed=args.seed).fit(X)
    t = time.perf_counter()
    retr = RetrievalModel.from_lda(model, X)
    build = time.perf_counter() - t
    t = time.perf_counter()
    lp = retr.log_perplexity(X)
    query = time.perf_counter() - t
    t = time.perf_counter()
    theta = model.transform(X[:200], n_iter=50, seed=1)
    fold = time.perf_counter() - t
    return {
        "retrieval_build_s": build,
        "retrieval_log_perplexity_s": query,
        "retrieval_queries": int(X.shape[0]),
        "retrieval_docs": int(X.shape[0]),
        "fold_in_tok_s": 50 * float(X[:200].sum()) / fold,
        "finite": bool(np.all(np.isfinite(lp)) and np.all(np.isfinite(theta))),
    }


def run(args) -> dict:
    from selfhelp_env.topics import planted_corpus

    if args.quick:
        shape = (700, 3000, 50, 400.0)
        args.burn = min(args.burn, 30)
    else:
        shape = (2800, 11000, 50, 400.0)
    corpus = planted_corpus(*shape, seed=args.seed)
    X = corpus.counts
    result: dict = {
        "corpus": {"docs": shape[0], "words": shape[1], "planted_topics": shape[2], "mean_length": shape[3],
                   "tokens": corpus.n_tokens, "generator": "planted LDA, topic_beta=0.05, doc_alpha=0.2"},
        "tokens": corpus.n_tokens,
        "threads": 1,
    }
    for T in [int(t) for t in args.topics.split(",") if t]:
        r = _bench_T(X, T, args)
        result[f"T{T}"] = r
        result[f"ratio_vs_tomotopy_T{T}"] = r["ratio_vs_tomotopy"]
    first = result[f"T{int(args.topics.split(',')[0])}"]
    for k in ("ours_tok_s", "lda_tok_s", "tomotopy_tok_s", "ratio_vs_tomotopy"):
        result[k] = first[k]
    result["flat_keys_refer_to_T"] = first["T"]
    result.update(_bench_retrieval(X, args))
    result["peak_rss_mb"] = peak_rss_mb()
    return result
