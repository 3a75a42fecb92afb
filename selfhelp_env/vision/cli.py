"""``selfhelp words``: build (or load) a world's vocabulary and bags of words and report them.

    selfhelp words --world citycentre --preset small [--seed 0] [--cache-dir D]

The vocabulary is learnt on the urban repository (``--vocab-world``) rendered with the same
world preset and seed, as in the paper; the bags are those of ``--world``.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from selfhelp_env import _config
from selfhelp_env.cache import Cache
from selfhelp_env.vision.build import build_world_words
from selfhelp_env.vision.config import VisionConfig
from selfhelp_env.world import WorldConfig, check_world


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--world", required=True, help="world name (urban, college, citycentre)")
    parser.add_argument("--preset", default="small", help="paper | small | tiny (default: small)")
    parser.add_argument("--seed", type=int, default=0, help="world seed (default: 0)")
    parser.add_argument("--cache-dir", default=None, help="artefact cache (default: the user cache)")
    parser.add_argument("--vocab-world", default="urban", help="world the vocabulary is learnt on (default: urban)")
    parser.add_argument("--detector", default=None, help="override the detector: sift | orb")
    parser.add_argument("--vocab-size", type=int, default=None, help="override the vocabulary size")


def run(args: argparse.Namespace) -> int:
    # every argument and the cache location are checked before any work
    check_world(args.world, "--world")
    check_world(args.vocab_world, "--vocab-world")
    _config.check_preset(args.preset, "--preset")
    _config.check_int("--seed", args.seed, 0, 2**32 - 1)
    overrides = {}
    if args.detector is not None:
        overrides["detector"] = args.detector
    if args.vocab_size is not None:
        overrides["vocab_size"] = args.vocab_size
    vcfg = VisionConfig.from_preset(args.preset, **overrides)
    wcfg = WorldConfig.from_preset(args.preset)
    cache = Cache(_config.check_cache_dir("--cache-dir", args.cache_dir))
    t0 = time.perf_counter()
    vocab, bags, images = build_world_words(args.world, wcfg, vcfg, seed=args.seed, vocab_world=args.vocab_world,
                                            cache=cache, progress=True)
    wall = time.perf_counter() - t0
    wpi = bags.words_per_image()
    distinct = np.diff(bags.counts.indptr)
    used = int(np.count_nonzero(np.asarray(bags.counts.sum(axis=0)).ravel()))
    print(f"world {args.world} ({args.preset}, seed {args.seed}): {bags.n_images} images")
    print(f"vocabulary: {vocab.size} words ({vcfg.detector}{', RootSIFT' if vocab.rootsift else ''}), "
          f"learnt on {args.vocab_world}: {vocab.meta.get('n_train', '?')} of {vocab.meta.get('n_descriptors', '?')} descriptors")
    print(f"words per image: mean {wpi.mean():.1f}  median {np.median(wpi):.0f}  min {wpi.min()}  max {wpi.max()}")
    print(f"distinct words per image: mean {distinct.mean():.1f}  median {np.median(distinct):.0f}  "
          f"min {distinct.min()}  max {distinct.max()}")
    print(f"words used by this world: {used} of {vocab.size}; empty images: {int((wpi == 0).sum())}")
    print(f"done in {wall:.1f} s")
    return 0
