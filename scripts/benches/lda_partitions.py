"""The partitioned Gibbs sampler (AD-LDA, ``TopicConfig.partitions``) against the one-core sampler:
how close the model stays (held-out perplexity) and how much faster two threads sweep.

    python scripts/bench.py lda_partitions --out F.json                       # planted corpus, paper scale
    python scripts/bench.py lda_partitions --preset small --cache-dir D --out F.json   # a built repository

Corpus: a planted LDA corpus at the paper's scale (2,800 documents, 11,000 words, about 400 tokens
each, 50 topics), or with ``--preset`` the bags of the repository of that preset already built in
``--cache-dir`` (``selfhelp build``). Its documents are split once (seeded): ``--heldout`` of them
(default 10 %) are held out, the rest are fitted with ``partitions=1`` and with ``--partitions``
(default 2), ``--seeds`` chains each, ``--sweeps`` sweeps. Held-out perplexity by document
completion: each held-out document's tokens are split in half (seeded); its topic proportions are
folded in (Eq. 5, ``--fold-in`` sweeps) on the first half, and the second half is scored,
``log perplexity = -sum log sum_t theta_dt phi_tw / tokens``. Keys: ``log_perplexity``
``{"1": [per seed], "P": [...]}``, ``mean_log_perplexity``, ``difference`` (P minus 1, mean over
seeds, and its paired min/max), ``seed_spread_1`` (max minus min over the one-core chains: the
size of a difference that chance alone gives), ``sweep_s`` (median seconds per sweep: one-core,
P partitions on one thread, P partitions on P threads), ``speedup`` (one-core over P threads),
``tokens``, ``documents``.
"""

from __future__ import annotations

import argparse
import logging
import statistics
import time

import numpy as np
import scipy.sparse as sp

log = logging.getLogger("bench.lda_partitions")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default=None, help="use the bags of this preset's repository in --cache-dir "
                   "(default: a planted corpus)")
    p.add_argument("--n-urban", type=int, default=None, help="with --preset: the repository's images override "
                   "(a scaled-down repository built with it)")
    p.add_argument("--partitions", type=int, default=2)
    p.add_argument("--seeds", type=int, default=3, help="chains per sampler")
    p.add_argument("--sweeps", type=int, default=300)
    p.add_argument("--fold-in", type=int, default=50, help="fold-in sweeps of the held-out halves")
    p.add_argument("--topics", type=int, default=50)
    p.add_argument("--heldout", type=float, default=0.1, help="share of documents held out")
    p.add_argument("--docs", type=int, default=2800, help="planted corpus: documents")
    p.add_argument("--timing-sweeps", type=int, default=5, help="sweeps per timed run (3 runs each)")


def _corpus(args) -> sp.csr_matrix:
    if args.preset is None:
        from selfhelp_env.topics.synthetic import planted_corpus

        return planted_corpus(args.docs, 11_000, args.topics, 400.0, seed=0).counts
    from selfhelp_env.scenario import ScenarioConfig
    from selfhelp_env.scenario.repository import load_repository

    overrides = {} if args.n_urban is None else {"n_urban": args.n_urban}
    repo = load_repository(ScenarioConfig.from_preset(args.preset, **overrides), args.cache_dir)
    if repo is None:
        raise SystemExit(f"--preset {args.preset}: no built repository in --cache-dir {args.cache_dir}; "
                         f"run selfhelp build --preset {args.preset} --cache-dir ... first")
    return repo.bags.counts.tocsr()


def _sweep_seconds(m, args, partitions: int, threads: int) -> float:
    from selfhelp_env.topics import GibbsChain

    chain = GibbsChain(m, args.topics, 50.0 / args.topics, 0.1, np.random.default_rng(0), partitions, threads)
    chain.sweep(2)  # compiled, and past the first sweeps' long word lists
    times = []
    for _ in range(3):
        t = time.perf_counter()
        chain.sweep(args.timing_sweeps)
        times.append((time.perf_counter() - t) / args.timing_sweeps)
    return statistics.median(times)


def run(args: argparse.Namespace) -> dict:
    from selfhelp_env.topics import LDA, completion_log_perplexity, split_tokens

    m = _corpus(args)
    rng = np.random.default_rng(1)
    docs = rng.permutation(m.shape[0])
    n_out = max(1, int(round(args.heldout * m.shape[0])))
    train, held = m[np.sort(docs[n_out:])], m[np.sort(docs[:n_out])]
    observed, scored = split_tokens(held, rng)
    P = args.partitions
    lp: dict[str, list[float]] = {"1": [], str(P): []}
    fit_s: dict[str, list[float]] = {"1": [], str(P): []}
    for seed in range(args.seeds):
        for parts in (1, P):
            t = time.perf_counter()
            lda = LDA(args.topics, n_iter=args.sweeps, seed=seed, partitions=parts).fit(train)
            fit_s[str(parts)].append(round(time.perf_counter() - t, 2))
            lp[str(parts)].append(completion_log_perplexity(lda, observed, scored, args.fold_in, seed))
            log.info("seed %d, %d partitions: held-out log perplexity %.5f (%.1f s)", seed, parts,
                     lp[str(parts)][-1], fit_s[str(parts)][-1])
    diff = np.array(lp[str(P)]) - np.array(lp["1"])
    sweep_s = {"one_core": _sweep_seconds(train, args, 1, 1),
               f"partitions_{P}_threads_1": _sweep_seconds(train, args, P, 1),
               f"partitions_{P}_threads_{P}": _sweep_seconds(train, args, P, P)}
    return {
        "corpus": "planted" if args.preset is None else f"repository:{args.preset}", "documents": int(m.shape[0]),
        "tokens": int(m.sum()), "heldout_documents": int(n_out), "topics": args.topics, "sweeps": args.sweeps,
        "partitions": P, "log_perplexity": lp, "fit_s": fit_s,
        "mean_log_perplexity": {k: float(np.mean(v)) for k, v in lp.items()},
        "difference": {"mean": float(diff.mean()), "min": float(diff.min()), "max": float(diff.max())},
        "seed_spread_1": float(np.ptp(lp["1"])),
        "sweep_s": {k: round(v, 4) for k, v in sweep_s.items()},
        "speedup": round(sweep_s["one_core"] / sweep_s[f"partitions_{P}_threads_{P}"], 3),
    }
