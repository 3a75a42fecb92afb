"""``selfhelp reproduce``: arguments and entry point. Every argument, the output folder and the
cache are checked before any work (a bad one exits with status 2 and one line; nothing is
created)."""

from __future__ import annotations

import argparse
import shlex
import time
from pathlib import Path

from selfhelp_env import _config
from selfhelp_env.evolution import MAX_TEMPERATURE, EvolutionConfig
from selfhelp_env.experiment import reproduce, size_sweep
from selfhelp_env.experiment.report import summary_lines
from selfhelp_env.scenario import ScenarioConfig, resolve_seeds
from selfhelp_env.scenario.seeds import MAX_SEEDS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="sizes of everything (default: small)")
    parser.add_argument("--seed", type=int, default=0, help="first scenario seed when --seeds is a count (default 0)")
    parser.add_argument("--seeds", default="1",
                        help="scenario seeds: a count N (seeds --seed .. --seed+N-1), a split name (train, heldout), "
                             "a range A-B or a list 0,3,5 (default 1)")
    parser.add_argument("--out", default=None, help="output directory (default: results/<preset>)")
    parser.add_argument("--cache-dir", default=None, help="cache directory (default: $SELFHELP_CACHE or ~/.cache/selfhelp-env)")
    parser.add_argument("--random-repeats", type=int, default=reproduce.RANDOM_REPEATS,
                        help=f"random sets / random-query runs per seed to start with (default {reproduce.RANDOM_REPEATS}); "
                             "doubled until their Monte Carlo error is under a third of the interval's half-width")
    parser.add_argument("--max-random-repeats", type=int, default=reproduce.MAX_RANDOM_REPEATS,
                        help=f"cap of the adaptive repeats (default {reproduce.MAX_RANDOM_REPEATS})")
    parser.add_argument("--temperature", type=float, default=None,
                        help="retrieval exponent tau of the main policy, weights P(d_q|d_j)^(tau/N_q) (default: the preset's)")
    parser.add_argument("--per-word", action="store_true",
                        help="weights Perplexity^-tau (length_scaled=False) even where the preset scales tau by N_q")
    parser.add_argument("--repository", default=None, metavar="DIR",
                        help="an image folder as the repository instead of the simulated urban world (needs --route)")
    parser.add_argument("--route", default=None, metavar="DIR",
                        help="an image folder with its ground truth as the route instead of the simulated City Centre")
    parser.add_argument("--topics-set", default=None, metavar="DIR",
                        help="optional image folder for Fig. 7's topic-training (college) role")
    parser.add_argument("--budget", default="v2",
                        help="on-board budget of the second version of Algorithm 1: an integer, 'v2' (SamplingSet-v2's "
                             "budget of the preset, the default) or 'none' (only the published, unbounded version)")
    parser.add_argument("--repository-sizes", default=None, metavar="N,N,...",
                        help="also run the repository-size sweep: Algorithm 1 under each size's budget (by its rule) "
                             "against an oracle set, on seeded nested subsets of the repository of these sizes, e.g. "
                             "2000,5000,20000 (default: no sweep)")
    parser.add_argument("--no-secondary", action="store_true", help="skip the tau / lam / mu sweeps")
    parser.add_argument("--no-figures", action="store_true", help="skip the figures (tables only)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")


def seed_spec(seed: int, seeds: str):
    """``--seeds``: a plain count starts at ``--seed``; anything else goes to ``resolve_seeds``."""
    text = str(seeds).strip()
    if text.isascii() and text.isdigit():
        n = _config.check_int("--seeds", int(text), 1, MAX_SEEDS)
        start = _config.check_int("--seed", seed, 0)
        return tuple(range(start, start + n))
    return resolve_seeds(text, "--seeds")


def command_line(args: argparse.Namespace, seeds, out: Path) -> str:
    """The exact command that regenerates this run (written into results.json)."""
    parts = ["selfhelp", "reproduce", "--preset", args.preset, "--seeds", _seeds_text(seeds), "--out", str(out),
             "--random-repeats", str(args.random_repeats), "--max-random-repeats", str(args.max_random_repeats)]
    if args.cache_dir:
        parts += ["--cache-dir", str(args.cache_dir)]
    if str(args.budget) != "v2":
        parts += ["--budget", str(args.budget)]
    if args.repository_sizes:
        parts += ["--repository-sizes", ",".join(map(str, size_sweep.check_sizes("--repository-sizes",
                                                                                  args.repository_sizes)))]
    if args.temperature is not None:
        parts += ["--temperature", repr(args.temperature)]
    for flag in ("repository", "route", "topics_set"):
        if getattr(args, flag):
            parts += [f"--{flag.replace('_', '-')}", str(getattr(args, flag))]
    for flag in ("per_word", "no_secondary", "no_figures"):
        if getattr(args, flag):
            parts.append(f"--{flag.replace('_', '-')}")
    return shlex.join(parts)


def _seeds_text(seeds) -> str:
    s = list(seeds)
    if len(s) > 1 and s == list(range(s[0], s[-1] + 1)):
        return f"{s[0]}-{s[-1]}"
    return ",".join(map(str, s))


def run(args: argparse.Namespace) -> int:
    # every check before any work, with the flags' names (run_experiment repeats them); nothing is created
    seeds = seed_spec(args.seed, args.seeds)
    folders = reproduce.check_folders({"repository": args.repository, "route": args.route, "topics_set": args.topics_set})
    out = _config.check_output_dir("--out", Path("results") / args.preset if args.out is None else args.out)
    _config.check_free_space("--out", out, reproduce.MIN_FREE_BYTES)
    _config.check_cache_dir("--cache-dir", args.cache_dir)
    if args.temperature is not None:
        _config.check_float("--temperature", args.temperature, 0.0, MAX_TEMPERATURE, lo_open=True)
    reproduce.check_repeats(args.random_repeats, args.max_random_repeats, len(seeds), EvolutionConfig.from_preset(args.preset).n_cycles,
                     names=("--random-repeats", "--max-random-repeats"))
    budget = reproduce.resolve_budget(args.preset, args.budget, "--budget")
    sizes = size_sweep.check_sweep("--repository-sizes", args.repository_sizes,
                                   ScenarioConfig.from_preset(args.preset, seed=seeds[0]).world, folders)
    overrides = {
        **({} if args.temperature is None else {"evolution__temperature": args.temperature}),
        **({"evolution__length_scaled": False} if args.per_word else {}),
    }
    t = time.perf_counter()
    res = reproduce.run_experiment(
        preset=args.preset,
        seeds=seeds,
        out=out,
        cache=args.cache_dir,
        progress=not args.no_progress,
        random_repeats=args.random_repeats,
        max_random_repeats=args.max_random_repeats,
        figures=not args.no_figures,
        secondary=not args.no_secondary,
        overrides=overrides or None,
        folders=folders,
        command=command_line(args, seeds, out),
        budget=budget,
        repository_sizes=sizes or None,
    )
    print(f"selfhelp reproduce: preset {args.preset}, seeds {_seeds_text(res['seeds'])}, {time.perf_counter() - t:.1f} s")
    for line in summary_lines(res):
        print("  " + line)
    print(f"  wrote {out / 'report.md'}, {out / 'results.json'} and {len(res.get('figures', []))} figures")
    return 0
