"""The tiny scenario end to end: build (once per session, conftest's ``tiny_scenario``), cache
hits, ``from_images``, seed splits, pools built in spawned processes and loaded memory-mapped, and
Algorithm 1 on the real arrays; a route without a ground-truth loop closure is refused."""

from __future__ import annotations

import numpy as np
import pytest

from selfhelp_env.cache import Cache
from selfhelp_env.evolution import EvolutionConfig, SamplingSetEvolution
from selfhelp_env.scenario import (
    POOL_KIND,
    SPLITS,
    PoolEntry,
    Scenario,
    ScenarioConfig,
    ScenarioPool,
    build_scenarios,
    pool_key,
    resolve_seeds,
)


class _Forbidden(Exception):
    pass


@pytest.fixture(scope="session")
def built(tiny_scenario, tiny_cache):
    """The session's tiny scenario, then a second build with the scenario's own expensive steps
    made to fail: it must come entirely from the cache."""
    cfg = tiny_scenario.config
    from selfhelp_env import fabmap, topics

    def forbid(*a, **k):
        raise _Forbidden("recomputed instead of loaded from the cache")

    mp = pytest.MonkeyPatch()
    mp.setattr(topics.LDA, "fit", forbid)
    mp.setattr(topics.LDA, "transform", forbid)
    mp.setattr(fabmap.ChowLiuTree, "fit", classmethod(lambda cls, *a, **k: forbid()))
    mp.setattr(fabmap.FabMap, "loglik_matrix", forbid)
    mp.setattr("selfhelp_env.vision.build.extract_features", forbid)
    mp.setattr("selfhelp_env.world.imageset.build_world", forbid)
    try:
        warm = Scenario.build(cfg, cache=tiny_cache)
        no_college = Scenario.build(cfg, cache=tiny_cache, college=False)  # same arrays, no college set
    finally:
        mp.undo()
    return {"cfg": cfg, "root": tiny_cache, "scn": tiny_scenario, "warm": warm, "no_college": no_college}


ARRAYS = ("route_repo_log_perplexity", "repo_route_log_perplexity", "route_repo_loglik", "route_loc_loglik",
          "repo_theta", "route_theta")


def test_config_overrides_are_routed_and_validated():
    cfg = ScenarioConfig.from_preset("tiny", seed=3, vocab_size=150, k_novel=2, fabmap__exclude_window=1)
    assert cfg.vision.vocab_size == 150 and cfg.evolution.k_novel == 2 and cfg.fabmap.exclude_window == 1
    assert cfg.seed == 3 and cfg.world.n_urban == 120 and cfg.world.layout == "journeys"
    # journeys share the repository: its vocabulary and topics are seeded by the repository seed;
    # Algorithm 1 runs one cycle per route section
    assert cfg.vision.seed == cfg.topics.seed == cfg.world.repository_seed == 0
    assert cfg.evolution.n_cycles == cfg.world.n_sections == 4
    towns = ScenarioConfig.from_preset("tiny", seed=3, world__layout="towns")
    assert towns.vision.seed == towns.topics.seed == 3 and towns.world.n_urban == 60 and towns.evolution.n_cycles == 3
    with pytest.raises(ValueError, match="no_such_field"):
        ScenarioConfig.from_preset("tiny", no_such_field=1)
    with pytest.raises(ValueError, match="preset"):
        ScenarioConfig.from_preset("huge")
    with pytest.raises(ValueError, match="n_cycles"):
        ScenarioConfig.from_preset("tiny", n_cycles=5)  # more cycles than the route's 4 sections
    with pytest.raises(ValueError, match="motion_model"):  # a FAB-MAP setting Algorithm 1 cannot honour
        ScenarioConfig.from_preset("tiny", motion_model=True)


def test_second_build_hits_the_cache(built):
    a, b = built["scn"], built["warm"]
    c = built["no_college"]
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
        assert np.array_equal(getattr(a, name), getattr(c, name)), name
    assert c.college is None and c.college_bags is None and a.college_bags.n_images == len(a.college)
    assert a.sources == b.sources and set(a.sources) == {"repository", "route", "college"}
    assert b.timings["total"] < 10


def test_from_images_equals_build_on_the_same_images(built):
    scn = built["scn"]
    # no source keys: the images are named by their pixels' hash, so vision and the scenario
    # arrays are computed again under new keys (the LDA is keyed on the counts, so it is shared)
    other = Scenario.from_images(scn.config, scn.repository, scn.route, cache=built["root"])
    assert other.sources["repository"] != scn.sources["repository"] and "college" not in other.sources
    assert other.college is None and other.college_bags is None
    assert other.repo_bags == scn.repo_bags and other.route_bags == scn.route_bags
    for name in ARRAYS:
        assert np.array_equal(getattr(scn, name), getattr(other, name)), name
    with pytest.raises(ValueError, match="source_keys"):
        Scenario.from_images(scn.config, scn.repository, scn.route, source_keys={"urban": "x"})
    with pytest.raises(ValueError, match="route"):
        Scenario.from_images(scn.config, scn.repository, None)


def _same_entry(a: PoolEntry, b: PoolEntry) -> None:
    (xa, ma), (xb, mb) = a.to_arrays(), b.to_arrays()
    assert ma == mb and xa.keys() == xb.keys()
    for name in xa:
        assert xa[name].dtype == xb[name].dtype and np.array_equal(xa[name], xb[name]), name


def test_pool_built_in_a_spawned_process_loads_memory_mapped(built):
    scn, root = built["scn"], built["root"]
    # without its pool entry but with every stage of the scenario cached, the spawned worker only
    # loads, packs and stores
    Cache(root).remove(POOL_KIND, pool_key(scn.config))
    done = build_scenarios("tiny", [0], workers=2, cache=root, progress=False)
    assert list(done) == [0]
    assert build_scenarios("tiny", "0", workers=2, cache=root, progress=False) == {}  # cached now
    # the evolution settings are not part of a pool entry: another k_novel shares it
    assert build_scenarios("tiny", [0], workers=2, cache=root, progress=False, k_novel=3) == {}
    pool = ScenarioPool("tiny", "0", cache=root)
    assert pool.seeds == (0,) and len(pool) == 1 and 0 in pool and 1 not in pool and list(pool) == [0]
    entry = pool.get(0)
    _same_entry(entry, scn.pool_entry())  # the worker's result equals this process's, bit for bit
    for a in (entry.route_theta, entry.arrays.route_repo_loglik, entry.arrays.route_loc_loglik):
        assert isinstance(a, np.memmap) or isinstance(a.base, np.memmap)
        assert not a.flags.writeable
    n, d = len(scn.route), len(scn.repository)
    assert entry.route_styles.shape == (n,) and entry.repo_styles.shape == (d,)
    assert entry.vocab_size == scn.config.vision.vocab_size and entry.repo_theta.shape == scn.repo_theta.shape
    # the entry runs Algorithm 1 exactly as the scenario does
    a = SamplingSetEvolution(entry.arrays, scn.config.evolution, rng=1).run(rng=2)
    b = scn.evolution(rng=1).run(rng=2)
    assert [r.metrics.summary() for r in a] == [r.metrics.summary() for r in b]
    with pytest.raises(ValueError, match="seed=5"):
        pool.get(5)
    with pytest.raises(ValueError, match="workers"):
        build_scenarios("tiny", [0], workers=0, cache=root)
    # a journey that fails (more district kinds than its split has) is named in the error; the
    # shared repository does not depend on the journeys' settings
    with pytest.raises(RuntimeError, match=r"seeds \[2000\].*journey_kinds=8"):
        build_scenarios("tiny", [2000], workers=1, cache=root, progress=False, journey_kinds=8)


def test_a_second_journey_reuses_the_repository(built):
    """A journey built after the first one renders, describes and models only its route: every
    repository step (shards, vocabulary, topic fit, Chow-Liu tree) is made to fail."""
    from selfhelp_env import fabmap, topics
    from selfhelp_env.scenario.pool import load_entry

    scn, root = built["scn"], built["root"]

    def forbid(*a, **k):
        raise _Forbidden("a repository step ran again for a second journey")

    cfg = ScenarioConfig.from_preset("tiny", seed=1)
    mp = pytest.MonkeyPatch()
    mp.setattr("selfhelp_env.world.imageset.build_shard", forbid)
    mp.setattr("selfhelp_env.vision.build.vocabulary_from_descriptors", forbid)
    mp.setattr(topics.LDA, "fit", forbid)
    mp.setattr(fabmap.ChowLiuTree, "fit", classmethod(lambda cls, *a, **k: forbid()))
    try:
        entry = load_entry(cfg, Cache(root))
    finally:
        mp.undo()
    first = scn.pool_entry()
    assert entry.repository == first.repository
    assert np.array_equal(entry.repo_theta, first.repo_theta) and np.array_equal(entry.repo_kinds, first.repo_kinds)
    assert entry.journey_kinds != first.journey_kinds or not np.array_equal(entry.route_theta, first.route_theta)
    assert entry.route_theta.shape[1] == first.route_theta.shape[1]


def test_splits_and_resolve_seeds():
    assert SPLITS["train"] == tuple(range(16)) and SPLITS["heldout"] == tuple(range(1000, 1016))
    assert SPLITS["unseen"] == tuple(range(2000, 2016))
    assert not set(SPLITS["train"]) & set(SPLITS["heldout"]) and not set(SPLITS["heldout"]) & set(SPLITS["unseen"])
    assert resolve_seeds("train") == SPLITS["train"] and resolve_seeds("heldout") == SPLITS["heldout"]
    assert resolve_seeds("3-6") == (3, 4, 5, 6) and resolve_seeds("7") == (7,) and resolve_seeds(" 2-2 ") == (2,)
    assert resolve_seeds("0,5,9-10") == (0, 5, 9, 10)
    assert resolve_seeds(4) == (4,) and resolve_seeds([9, 1]) == (9, 1) and resolve_seeds(np.arange(2)) == (0, 1)
    for bad in ("trian", "5-3", "a-b", "", -1, [1, 1], [], 1.5, None, [0, -2]):
        with pytest.raises(ValueError, match="^--seeds"):
            resolve_seeds(bad, "--seeds")


def test_scenario_arrays_are_consistent(built):
    scn = built["scn"]
    cfg = built["cfg"]
    n, d = len(scn.route), len(scn.repository)
    assert (n, d) == (cfg.world.n_citycentre, cfg.world.n_urban)
    assert scn.route_repo_log_perplexity.shape == (n, d)
    assert scn.repo_route_log_perplexity.shape == (d, n)
    assert scn.route_repo_loglik.shape == (n, d) and scn.route_loc_loglik.shape == (n, n)
    for m in (scn.route_repo_log_perplexity, scn.repo_route_log_perplexity):
        assert np.all(np.isfinite(m))
        # a perplexity is at least 1 and at most about the vocabulary size
        assert m.min() >= 0 and m.max() < np.log(cfg.vision.vocab_size) + 2
    assert not np.isnan(scn.route_repo_loglik).any() and not np.isnan(scn.route_loc_loglik).any()
    assert scn.repo_theta.shape == (d, cfg.topics.n_topics)
    assert np.allclose(scn.route_theta.sum(1), 1)
    arrays = scn.evolution_arrays()
    assert arrays.n_sections == cfg.world.n_sections


def test_evolution_on_the_tiny_scenario(built):
    scn = built["scn"]
    runs = []
    for _ in range(2):
        evo = scn.evolution(rng=1)
        start = evo.sampling_set
        results = evo.run(rng=2)
        runs.append((evo.sampling_set, [r.metrics.summary() for r in results]))
        ss = evo.sampling_set
        assert np.unique(ss).size == ss.size and ss[0] == start[0]
        for r in results:
            assert np.unique(r.added).size == r.added.size
            for v in r.metrics.summary().values():
                assert np.isfinite(v)
    assert np.array_equal(runs[0][0], runs[1][0]) and runs[0][1] == runs[1][1]
    budget = SamplingSetEvolution(scn.evolution_arrays(), EvolutionConfig.from_preset("tiny", budget=4), rng=1)
    for r in budget.run(rng=2):
        assert r.sampling_set_size <= 4


# ----------------------------------------------------------------------------------------------
# a route without a ground-truth loop closure is refused wherever a scenario is built


@pytest.mark.tiny_scenario
@pytest.mark.parametrize("pairs, why", [([], "no ground-truth loop closure more than exclude_window=3"),
                                        ([[5, 4], [9, 7]], r"no ground-truth .* \(2 pairs, all within the window\)")],
                         ids=["none", "within-the-window"])
def test_scenarios_refuse_a_route_without_loop_closures(request, pairs, why, monkeypatch):
    """Scenario.from_images (any image sets) and build_journey (the journeys world) check the route."""
    import dataclasses

    from selfhelp_env import vision
    from selfhelp_env.scenario import Scenario, journey
    from selfhelp_env.scenario.repository import repository_key

    scn = request.getfixturevalue("tiny_scenario")
    route = dataclasses.replace(scn.route, gt_pairs=np.asarray(pairs, np.int64).reshape(-1, 2))
    monkeypatch.setattr(vision, "build_vocabulary", lambda *a, **k: pytest.fail("work started before the check"))
    with pytest.raises(ValueError, match=f"^route 'citycentre': {why}"):
        Scenario.from_images(scn.config, scn.repository, route)
    monkeypatch.setattr(journey, "render_world", lambda *a, **k: route)
    monkeypatch.setattr(vision, "build_bags", lambda *a, **k: pytest.fail("work started before the check"))
    repository = type("Repository", (), {"key": repository_key(scn.config)})()
    with pytest.raises(ValueError, match=f"^journey 0: {why}.*gt_radius=3 m"):
        journey.build_journey(scn.config, repository)
