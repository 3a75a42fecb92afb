"""One cached bundle of everything a run of the paper's experiment needs.

:class:`Scenario` holds, for one preset and seed: the urban repository, the college set, the
citycentre route (sections and ground truth), the visual vocabulary (learnt on the repository),
the bags of words of all three sets, the LDA topic model learnt on the repository, the topic
proportions of repository and route images (route: fold-in, Eq. 5), the language-model retrieval
model on the repository (Eq. 6, 7), the Chow-Liu tree (learnt on the repository) and the FAB-MAP
likelihood matrices the evolution loop needs:

- ``route_repo_log_perplexity`` (N_route, D_repo): ``-log P(d_q | d_j) / N_q``
- ``repo_route_log_perplexity`` (D_repo, N_route): the reverse (repository image under a route
  image's document model, for the ``"most_perplexing"`` removal rule)
- ``route_repo_loglik`` (N_route, D_repo): FAB-MAP ``log p(Z_q | L_j)``, L_j made from repository j
- ``route_loc_loglik`` (N_route, N_route): FAB-MAP ``log p(Z_i | L_j)`` between route images

:meth:`Scenario.evolution_arrays` packs them into the plain-array bundle of
:mod:`selfhelp_env.evolution`; :meth:`Scenario.evolution` gives a ready
:class:`~selfhelp_env.evolution.SamplingSetEvolution`.

Caching: every artefact goes through one :class:`~selfhelp_env.cache.Cache`: rendered worlds
(kind ``world``), features, vocabulary and bags (``vision-*``), the topic model
(``topics.fit_cached``, kind ``lda``, keyed on the count matrix's content), the Chow-Liu tree
(``ChowLiuTree.fit_cached``, ``chowliu``), and this module's fold-in, perplexity and FAB-MAP
matrices (``scenario-arrays``, keyed on the world sources and the vision, topic and FAB-MAP
configs), so a second :meth:`Scenario.build` only loads arrays (about a second on ``small``).

:meth:`Scenario.build` renders the worlds and calls :meth:`Scenario.from_images`, which does
everything after rendering for any image sets (rendered worlds or folders of real images).

Pools: :class:`ScenarioPool` gives a pool of many seeds, each a
:class:`PoolEntry` (Algorithm 1's arrays, topic proportions, styles) memory-mapped from a cache
entry of kind ``scenario-pool``; :func:`build_scenarios` builds missing entries in spawned
processes (``selfhelp build --preset small --seeds train --workers 2``). Seeds are named by
:data:`SPLITS` (``train`` 0-15 for tuning and training, ``heldout`` 1000-1015 and ``unseen``
2000-2015, journeys into district kinds no training journey visits, for final comparisons only)
and parsed by :func:`resolve_seeds`.

Usage::

    cfg = ScenarioConfig.from_preset("small", seed=0)              # or overrides: vocab_size=500
    scn = Scenario.build(cfg, cache=None, progress=True)
    evo = scn.evolution(rng=0)                                      # Algorithm 1 on this scenario
    pool = ScenarioPool("small", "train", workers=2)              # 16 scenarios, built if missing
    entry = pool.get(3)                                             # PoolEntry; entry.arrays -> Algorithm 1

Modules: :mod:`~selfhelp_env.scenario.seeds` (splits and seed specs),
:mod:`~selfhelp_env.scenario.config` (``ScenarioConfig``), :mod:`~selfhelp_env.scenario.bundle`
(``Scenario``), :mod:`~selfhelp_env.scenario.entry` (``PoolEntry``),
:mod:`~selfhelp_env.scenario.pool` (``ScenarioPool``, ``build_scenarios``) and
:mod:`~selfhelp_env.scenario.cli` (``selfhelp build``).
"""

from __future__ import annotations

from selfhelp_env.scenario.bundle import Scenario
from selfhelp_env.scenario.config import (
    FOLDER_OVERRIDES,
    JOURNEY_SCHEDULES,
    MARKOV_KINDS_MAX,
    SCENARIO_VERSION,
    WORLD_ROLES,
    ScenarioConfig,
    journey_overrides,
    world_sources,
)
from selfhelp_env.scenario.entry import PoolEntry
from selfhelp_env.scenario.entry_cache import POOL_KIND, pool_key
from selfhelp_env.scenario.pool import ScenarioPool, build_scenarios
from selfhelp_env.scenario.seeds import SPLITS, resolve_seeds, training_seeds

__all__ = ["FOLDER_OVERRIDES", "JOURNEY_SCHEDULES", "MARKOV_KINDS_MAX", "POOL_KIND", "SCENARIO_VERSION", "SPLITS", "WORLD_ROLES", "PoolEntry", "Scenario", "ScenarioConfig",
           "ScenarioPool", "build_scenarios", "journey_overrides", "pool_key", "resolve_seeds", "training_seeds", "world_sources"]
