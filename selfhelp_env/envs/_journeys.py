"""Journey pools of ``SelfHelp/SamplingSet-v2``: :class:`~selfhelp_env.scenario.PoolEntry` objects,
one per journey (scenario seed), loaded once per process.

Two sources:

- ``"scenario"``: the pool entries in the scenario cache (memory-mapped). They are never built
  silently: :func:`load_journeys` raises :class:`MissingPoolError`, naming the ``selfhelp build``
  command that builds the missing ones, unless ``build=True`` (then it builds them here, with a
  progress bar).
- ``"synthetic"``: :func:`synthetic_journey`, a structured random stand-in for the journeys of
  world v3 (no rendering, no LDA; for tests, smoke runs and benchmarks of the env machinery). One
  repository per preset, shared by every journey; district kinds grouped in families; a journey
  visits a few kinds in a recurring schedule (A B A C B ...), each section of one kind, with loop
  closures within a section (its end revisits its start) and across sections of the same kind.
  Seeds 2000-2999 visit only kinds that no seed below 2000 visits (the ``unseen`` split).
"""

from __future__ import annotations

import logging
import os
import shlex
from collections.abc import Sequence
from typing import Any

import numpy as np

from selfhelp_env import _config
from selfhelp_env.envs._common import synthetic_sizes
from selfhelp_env.envs._loading import ProcessCache, cache_root

log = logging.getLogger(__name__)

JOURNEY_SOURCES = ("scenario", "synthetic")

#: Shape of the synthetic world per preset: kinds in the repository, images per kind (range),
#: kind families, kinds one journey visits, sections per journey and images per section.
SYNTHETIC_WORLDS: dict[str, dict[str, Any]] = {
    "tiny": {"n_kinds": 24, "kind_size": (8, 16), "n_families": 6, "journey_kinds": 2, "n_sections": 20,
             "section_size": 8},
    "small": {"n_kinds": 40, "kind_size": (30, 70), "n_families": 8, "journey_kinds": 4, "n_sections": 20,
              "section_size": 30},
    "paper": {"n_kinds": 40, "kind_size": (50, 90), "n_families": 8, "journey_kinds": 4, "n_sections": 20,
              "section_size": 60},
    "city": {"n_kinds": 200, "kind_size": (60, 140), "n_families": 8, "journey_kinds": 4, "n_sections": 20,
             "section_size": 124},
}
#: FAB-MAP log-likelihood model of the synthetic world: topic similarity (times the kind's
#: aliasing strength), the same place, and the spread of single likelihoods (FAB-MAP's are peaked)
LL_KIND, LL_PLACE, LL_NOISE = 30.0, 30.0, 12.0
#: seeds from here on are journeys into kinds no lower seed visits (the last quarter of the kinds)
UNSEEN_SEEDS_FROM = 2000


class MissingPoolError(FileNotFoundError):
    """Pool entries are not in the cache; the message names the command that builds them."""


#: journeys of this process, keyed by ``(source, preset, seed, cache root or None, journeys)``
_CACHE: ProcessCache[tuple[Any, ...], Any] = ProcessCache()
_ENTRIES = _CACHE.items
#: the synthetic world's repository per preset
_REPOSITORY_CACHE: ProcessCache[str, dict[str, np.ndarray]] = ProcessCache()
_REPOSITORIES = _REPOSITORY_CACHE.items


def build_command(preset: str, seeds: tuple[int, ...], cache_root: str, journeys: str = "recurring") -> str:
    """The ``selfhelp build`` command line that builds the pool entries of ``seeds``."""
    from selfhelp_env.scenario import SPLITS

    split = next((name for name, s in SPLITS.items() if tuple(s) == tuple(seeds)), None)
    if split is not None:
        spec = split
    elif len(seeds) > 2 and tuple(seeds) == tuple(range(seeds[0], seeds[-1] + 1)):
        spec = f"{seeds[0]}-{seeds[-1]}"
    else:
        spec = ",".join(map(str, seeds))
    flag = "" if journeys == "recurring" else f" --journeys {journeys}"
    return f"selfhelp build --preset {preset} --seeds {spec}{flag} --cache-dir {shlex.quote(cache_root)}"


def missing_seeds(preset: str, seeds: tuple[int, ...], cache_dir: str | os.PathLike[str] | None = None,
                  journeys: str = "recurring") -> list[int]:
    """The seeds of ``seeds`` whose pool entries are not in the cache (nothing is loaded or built)."""
    from selfhelp_env.cache import as_cache
    from selfhelp_env.scenario import POOL_KIND, ScenarioConfig, journey_overrides, pool_key

    cache = as_cache(cache_dir)
    overrides = journey_overrides(preset, journeys)
    return [s for s in seeds
            if not cache.contains(POOL_KIND, pool_key(ScenarioConfig.from_preset(preset, seed=s, **overrides)))]


def load_journeys(source: str, preset: str, seeds: Any, cache_dir: str | os.PathLike[str] | None = None,
                  build: bool = False, journeys: str = "recurring") -> dict[int, Any]:
    """``{seed: PoolEntry}`` of the journeys ``seeds`` (a split name, ``"A-B"``, a sequence), in order;
    ``journeys`` is how they move between districts (``"recurring"`` or ``"markov"``,
    :data:`~selfhelp_env.scenario.JOURNEY_SCHEDULES`).

    ``source="scenario"``: the pool entries must be in the cache; if some are not, raises
    :class:`MissingPoolError` naming the ``selfhelp build`` command, unless ``build=True`` (they are
    then built here, two at a time in spawned processes, with a progress bar). Entries are loaded
    once per process and shared."""
    from selfhelp_env.scenario import JOURNEY_SCHEDULES, journey_overrides, resolve_seeds

    _config.check_choice("source", source, JOURNEY_SOURCES)
    _config.check_preset(preset)
    _config.check_choice("journeys", journeys, JOURNEY_SCHEDULES)
    seeds = resolve_seeds(seeds, "scenario_seeds")
    if source == "synthetic":
        return {s: synthetic_journey(preset, s, journeys) for s in seeds}
    root = cache_root(cache_dir)

    def make_missing(todo: Sequence[int]) -> Any:
        absent = missing_seeds(preset, tuple(todo), root, journeys)
        if absent and not build:
            raise MissingPoolError(
                f"the {preset} pool entries of scenario seeds {absent} ({journeys} journeys) are not in the cache "
                f"{root}; build them with `{build_command(preset, tuple(absent), root, journeys)}`, or pass "
                "build=True to build them here")
        from selfhelp_env.scenario import ScenarioPool

        pool = ScenarioPool(preset, list(todo), cache=root, workers=min(2, len(absent)) or 1, progress=bool(absent),
                             **journey_overrides(preset, journeys))
        return {s: pool.get(s) for s in todo}

    return _CACHE.load({s: ("scenario", preset, s, root, journeys) for s in seeds}, make_missing)


def route_images(preset: str, seed: int, cache_dir: str | os.PathLike[str] | None = None,
                 journeys: str = "recurring") -> np.ndarray | None:
    """The rendered images ``(N, H, W, 3)`` of journey ``seed`` from the cache, memory-mapped (for
    frames only), or ``None`` when they are not cached; nothing is rendered."""
    from selfhelp_env.cache import as_cache
    from selfhelp_env.scenario import ScenarioConfig, journey_overrides
    from selfhelp_env.world.imageset import world_key

    world = ScenarioConfig.from_preset(preset, seed=seed, **journey_overrides(preset, journeys)).world
    hit = as_cache(cache_dir).load("world", world_key("citycentre", world, int(seed)), mmap=True)
    return None if hit is None else hit[0]["images"]


# ----------------------------------------------------------------------------------------------
# synthetic journeys


def _tv_distance(a: np.ndarray, b: np.ndarray, rows: int = 64) -> np.ndarray:
    """Total-variation distance ``0.5 * sum |a_i - b_j|`` between the rows of ``a`` and ``b``."""
    out = np.empty((a.shape[0], b.shape[0]))
    for i in range(0, a.shape[0], rows):
        out[i: i + rows] = 0.5 * np.abs(a[i: i + rows, None, :] - b[None, :, :]).sum(axis=2)
    return out


def _synthetic_repository(preset: str) -> dict[str, np.ndarray]:
    """The synthetic world's one repository of ``preset`` (kinds, families, topic mixes)."""
    hit = _REPOSITORY_CACHE.get(preset)
    if hit is not None:
        return hit
    w = SYNTHETIC_WORLDS[preset]
    n_topics = synthetic_sizes(preset)[3]
    rng = np.random.default_rng([0, 20, len(preset)])
    family_mix = rng.dirichlet(np.full(n_topics, 0.3), size=w["n_families"])
    kind_family = np.arange(w["n_kinds"]) % w["n_families"]
    kind_mix = 0.5 * family_mix[kind_family] + 0.5 * rng.dirichlet(np.full(n_topics, 0.3), size=w["n_kinds"])
    lo, hi = w["kind_size"]
    sizes = rng.integers(lo, hi + 1, w["n_kinds"])
    kinds = np.repeat(np.arange(w["n_kinds"]), sizes)
    theta = np.stack([rng.dirichlet(30.0 * kind_mix[k] + 1e-3) for k in kinds])
    repo = {"kind_mix": kind_mix, "kind_family": kind_family, "kinds": kinds, "theta": theta,
            "aliasing": rng.uniform(0.6, 1.4, w["n_kinds"])}
    return _REPOSITORY_CACHE.keep(preset, repo)


def _schedule(rng: np.random.Generator, kinds: np.ndarray, n_sections: int) -> np.ndarray:
    """Kinds of the sections: each kind in ``kinds`` is reached in turn, visited kinds recur
    (never the same kind twice in a row when there is another)."""
    out = [int(kinds[0])]
    reached = 1
    for _ in range(1, n_sections):
        others = [int(k) for k in kinds[:reached] if k != out[-1]]
        if reached < kinds.size and (not others or rng.random() < 0.5
                                     or n_sections - len(out) <= kinds.size - reached):
            out.append(int(kinds[reached]))
            reached += 1
        else:
            out.append(others[int(rng.integers(len(others)))] if others else out[-1])
    return np.asarray(out, dtype=np.int64)


def synthetic_journey(preset: str, seed: int, journeys: str = "recurring") -> Any:
    """The synthetic journey ``seed`` of ``preset`` as a :class:`~selfhelp_env.scenario.PoolEntry`
    (see the module docstring; the same seed gives the same arrays). ``journeys="markov"``: the
    journey visits 2..``MARKOV_KINDS_MAX[preset]`` kinds in sections of 0.5-1.5 times the
    preset's section size (the arrays of ``"recurring"`` are unchanged by this option)."""
    from selfhelp_env.evolution import EvolutionArrays
    from selfhelp_env.scenario import PoolEntry

    _config.check_preset(preset)
    seed = _config.check_int("scenario_seed", seed, 0)
    key = ("synthetic", preset, seed, None, journeys)
    hit = _CACHE.get(key)
    if hit is not None:
        return hit
    w = SYNTHETIC_WORLDS[preset]
    repo = _synthetic_repository(preset)
    rng = np.random.default_rng([seed, 21])
    n_unseen = max(1, w["n_kinds"] // 4)
    allowed = np.arange(w["n_kinds"] - n_unseen, w["n_kinds"]) if seed >= UNSEEN_SEEDS_FROM else \
        np.arange(w["n_kinds"] - n_unseen)
    L = w["section_size"]
    if journeys == "markov":
        from selfhelp_env.scenario import MARKOV_KINDS_MAX

        m = int(rng.integers(2, min(MARKOV_KINDS_MAX[preset], allowed.size) + 1))
        lengths = rng.integers(max(2, L // 2), max(2, L // 2) + L + 1, w["n_sections"])
    else:
        m, lengths = w["journey_kinds"], np.full(w["n_sections"], L)
    journey = rng.choice(allowed, size=min(m, allowed.size), replace=False)
    sched = _schedule(rng, journey, w["n_sections"])

    # places: a section's last quarter revisits its first places; a kind's later sections revisit
    # half of their places from its earlier sections
    place_kind: list[int] = []
    seen: dict[int, list[int]] = {}
    route_place = []
    for k, L in zip(sched, lengths, strict=True):
        r = max(1, L // 4)
        fwd = []
        for _ in range(L - r):
            old = seen.get(int(k), [])
            if old and rng.random() < 0.5:
                fwd.append(old[int(rng.integers(len(old)))])
            else:
                place_kind.append(int(k))
                fwd.append(len(place_kind) - 1)
        known = seen.setdefault(int(k), [])
        known.extend(p for p in dict.fromkeys(fwd) if p not in known)
        route_place.extend(fwd + fwd[:r])
    place = np.asarray(route_place, dtype=np.int64)
    pk = np.asarray(place_kind, dtype=np.int64)
    n = place.size
    sections = np.repeat(np.arange(sched.size), lengths)
    place_theta = np.stack([rng.dirichlet(30.0 * repo["kind_mix"][k] + 1e-3) for k in pk])
    route_theta = np.stack([rng.dirichlet(200.0 * place_theta[p] + 1e-3) for p in place])

    alias = repo["aliasing"][pk[place]][:, None]
    tv_repo = _tv_distance(route_theta, repo["theta"])
    lp = 4.0 + 3.0 * tv_repo + rng.normal(0.0, 0.1, tv_repo.shape)
    ll_repo = -200.0 + LL_KIND * alias * (1.0 - tv_repo) + rng.normal(0.0, LL_NOISE, tv_repo.shape)
    same = place[:, None] == place[None, :]
    ll_loc = -200.0 + LL_KIND * alias * (1.0 - _tv_distance(route_theta, route_theta)) + LL_PLACE * same \
        + rng.normal(0.0, LL_NOISE, (n, n))
    i = np.arange(n)
    later = i[:, None] > i[None, :] + 1
    strict = np.stack(np.nonzero(same & later), 1)
    near = (np.abs(place[:, None] - place[None, :]) <= 1) & (pk[place][:, None] == pk[place][None, :])
    tolerant = np.stack(np.nonzero(near & later), 1)
    arrays = EvolutionArrays(
        route_repo_log_perplexity=lp, route_repo_loglik=ll_repo, route_loc_loglik=ll_loc, route_sections=sections,
        gt_pairs=strict.astype(np.int64), exclude_window=1,
        repo_route_log_perplexity=lp.T + rng.normal(0.0, 0.1, lp.T.shape),
        route_lengths=rng.integers(50, 150, n), tolerant_pairs=tolerant.astype(np.int64))
    fam = repo["kind_family"]
    entry = PoolEntry(
        seed=seed, arrays=arrays, route_theta=route_theta, repo_theta=repo["theta"],
        vocab_size=synthetic_sizes(preset)[4],
        route_styles=np.asarray([f"family{fam[k]}" for k in pk[place]]),
        repo_styles=np.asarray([f"family{fam[k]}" for k in repo["kinds"]]),
        route_kinds=np.asarray([f"kind{k}" for k in pk[place]]),
        repo_kinds=np.asarray([f"kind{k}" for k in repo["kinds"]]),
        repository=f"synthetic/{preset}")
    return _CACHE.keep(key, entry)
