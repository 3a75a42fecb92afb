"""Scenario seeds: the named splits and the parser of seed specs (``"train"``, ``"0-3"``, ``"0,3,5"``)."""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from selfhelp_env import _config

__all__ = ["SPLITS", "resolve_seeds", "seed_text"]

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
    """Scenario seeds from a split name (``"train"``, ``"heldout"``), a range ``"A-B"`` (both
    ends included), a comma list ``"0,3,5"``, an int or a sequence of ints; order kept, no
    duplicates allowed. Errors name ``arg`` (e.g. ``"--seeds"``)."""
    if isinstance(spec, str):
        text = spec.strip()
        if text in SPLITS:
            return SPLITS[text]
        seeds: list[int] = []
        for part in text.split(","):
            part = part.strip()
            a, sep, b = part.partition("-")
            try:
                if sep:
                    lo, hi = int(a), int(b)
                    if hi < lo:
                        raise ValueError
                    seeds.extend(range(lo, hi + 1))
                else:
                    seeds.append(int(part))
            except ValueError:
                raise ValueError(
                    f"{arg}={spec!r} is not a seed spec; allowed: a split name ({', '.join(SPLITS)}), "
                    f"'A-B' with A <= B, a comma list '0,3,5', an int or a sequence of ints"
                ) from None
    elif isinstance(spec, (int, np.integer)) and not isinstance(spec, bool):
        seeds = [int(spec)]
    elif isinstance(spec, Sequence) or isinstance(spec, np.ndarray):
        seeds = list(spec)
    else:
        raise ValueError(f"{arg}={spec!r} must be a split name, 'A-B', an int or a sequence of ints")
    out = tuple(_config.check_int(f"{arg} entry", s, 0) for s in seeds)
    if not out:
        raise ValueError(f"{arg}={spec!r} gives no seeds")
    if len(set(out)) != len(out):
        raise ValueError(f"{arg}={spec!r} repeats a seed; each scenario seed may appear once")
    return out



def seed_text(seeds: tuple[int, ...]) -> str:
    """``"A-B"`` for a contiguous run of seeds, else a comma list."""
    if len(seeds) > 2 and seeds == tuple(range(seeds[0], seeds[-1] + 1)):
        return f"{seeds[0]}-{seeds[-1]}"
    return ", ".join(map(str, seeds))
