"""Scenario seeds: the named splits and the parser of seed specs (``"train"``, ``"0-3"``, ``"0,3,5"``)."""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

import numpy as np

from selfhelp_env import _config

__all__ = ["MAX_SEEDS", "SEED_MAX", "SPLITS", "resolve_seeds", "seed_text", "training_seeds"]

#: The most seeds one spec may give (a pool of 10,000 ``small`` scenarios already takes days to
#: build); a longer spec is refused before any list of seeds is made.
MAX_SEEDS = 10_000

#: The largest scenario seed: a seed is a world seed of :func:`~selfhelp_env.world.render_world`
#: (numpy's legacy seeding bounds it to 32 bits), refused here before any work.
SEED_MAX = 2**32 - 1

_DIGITS = re.compile(r"[0-9]+")

#: Named scenario seed ranges: agents and settings are tuned on ``train`` only; ``heldout`` and
#: ``unseen`` are for the final comparisons and are never used for tuning. In the journeys world
#: ``heldout`` journeys are new towns and schedules over the familiar district kinds and ``unseen``
#: journeys visit the kinds no training journey visits (every seed in 2000-2999 does,
#: :data:`selfhelp_env.world.journeys.UNSEEN_SEEDS`).
SPLITS: dict[str, tuple[int, ...]] = {"train": tuple(range(0, 16)), "heldout": tuple(range(1000, 1016)),
                                      "unseen": tuple(range(2000, 2016))}

#: The scenario's image sets (roles) and the simulated world that provides each.
WORLD_ROLES: dict[str, str] = {"repository": "urban", "route": "citycentre", "college": "college"}


def resolve_seeds(spec: Any, arg: str = "seeds") -> tuple[int, ...]:
    """Scenario seeds from a split name (``"train"``, ``"heldout"``, ``"unseen"``), a range ``"A-B"``
    (both ends included), a comma list ``"0,3,5"`` (of numbers or ranges), an int or a sequence of
    ints in ``[0, SEED_MAX]``; order kept, no duplicates allowed, at most :data:`MAX_SEEDS` seeds
    (refused before any list is made). Errors name ``arg`` (e.g. ``"--seeds"``)."""
    shown = _shown(spec)
    allowed = (f"allowed: a split name ({', '.join(SPLITS)}), 'A-B' with A <= B, a comma list '0,3,5', "
               f"an int or a sequence of ints in [0, {SEED_MAX}]; at most {MAX_SEEDS:,} seeds")
    if isinstance(spec, str):
        text = spec.strip()
        if text in SPLITS:
            return SPLITS[text]
        pieces = text.split(",", MAX_SEEDS)
        _check_count(spec, arg, len(pieces))
        ranges: list[range] = []
        count = 0
        for piece in pieces:
            a, sep, b = (t.strip() for t in piece.partition("-"))
            try:
                if not _DIGITS.fullmatch(a) or (sep and not _DIGITS.fullmatch(b)):
                    raise ValueError
                r = range(int(a), int(b if sep else a) + 1)
            except ValueError:  # not digits, or more digits than int() reads
                raise ValueError(f"{arg}={shown} is not a seed spec; {allowed}") from None
            if not r:
                raise ValueError(f"{arg}={shown} has a range {piece.strip()!r} that ends before it starts; {allowed}")
            count += len(r)
            _check_count(spec, arg, count)
            if r[-1] > SEED_MAX:
                raise ValueError(f"{arg}={shown} has seed {r[-1]} above the largest scenario seed {SEED_MAX} (2**32 - 1); "
                                 f"{allowed}")
            ranges.append(r)
        seeds: Sequence[Any] | np.ndarray = [s for r in ranges for s in r]
    elif isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        seeds = [int(spec)]
    elif isinstance(spec, (Sequence, np.ndarray)):
        _check_count(spec, arg, len(spec))
        seeds = spec
    else:
        raise ValueError(f"{arg}={shown} is a {type(spec).__name__}, not a seed spec; {allowed}")
    out = tuple(_config.check_int(f"{arg} entry", s, 0) for s in seeds)
    if not out:
        raise ValueError(f"{arg}={shown} gives no seeds; {allowed}")
    if max(out) > SEED_MAX:
        raise ValueError(f"{arg}={shown} has seed {max(out)} above the largest scenario seed {SEED_MAX} (2**32 - 1); "
                         f"{allowed}")
    if len(set(out)) != len(out):
        raise ValueError(f"{arg}={shown} repeats a seed; each scenario seed may appear once")
    return out


def training_seeds(spec: Any, arg: str, holder: str, purpose: str) -> tuple[int, ...]:
    """:func:`resolve_seeds`, refusing any seed outside the ``train`` split; the error reads
    "``holder`` [seeds] outside the training split 0-15; ``purpose``"."""
    seeds = resolve_seeds(spec, arg)
    leaked = sorted(set(seeds) - set(SPLITS["train"]))
    if leaked:
        raise ValueError(f"{holder} {leaked} outside the training split {SPLITS['train'][0]}-{SPLITS['train'][-1]}; "
                         f"{purpose}")
    return seeds

def _check_count(spec: Any, arg: str, count: int) -> None:
    """Refuse a spec that gives more than :data:`MAX_SEEDS` seeds (``count``: at least that many)."""
    if count > MAX_SEEDS:
        raise ValueError(f"{arg}={_shown(spec)} gives more than {MAX_SEEDS:,} seeds ({count:,}); allowed: at most "
                         f"{MAX_SEEDS:,} seeds")


def _shown(spec: Any) -> str:
    """``spec`` for a message: its repr, shortened when long (a long sequence by its length alone)."""
    if not isinstance(spec, str) and hasattr(spec, "__len__") and len(spec) > 20:
        return f"<{type(spec).__name__} of {len(spec):,} entries>"
    text = repr(spec)
    return text if len(text) <= 60 else f"{text[:40]}... ({len(text):,} characters)"


def seed_text(seeds: tuple[int, ...]) -> str:
    """``"A-B"`` for a contiguous run of seeds, else a comma list."""
    if len(seeds) > 2 and seeds == tuple(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))
