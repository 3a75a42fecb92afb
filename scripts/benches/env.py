"""Benchmark of ``SelfHelp/SamplingSet-v0`` to ``-v3``: scenario load, reset and step times.

    python scripts/bench.py env --preset small --out env.json
    python scripts/bench.py env --preset small --only-v3 --cache-dir C --out results/bench/env_small_v3.json

v3 keys (nested under ``v3``; ``--v3-seeds`` journeys, built with ``selfhelp build --journeys
markov``; skipped with ``--no-v3``; ``--only-v3`` measures v3 alone): ``step_s`` (median step of
the paper policy, counts mode, the defaults), ``step_s_p90``, ``nothing_step_s`` (fetching
nothing: driving and scoring alone), ``select_step_s``, ``random_step_s``, ``reset_s``,
``reset_switch_s``, ``render_s`` (one ``rgb_array`` frame), ``lookahead_s`` (the one-step lookahead
of the paper action), targets ``step_target_s`` 0.005 and ``reset_switch_target_s`` 0.05 with
``*_meets_target``.

v1 keys (nested under ``v1``, and flat as ``v1_step_s`` / ``reset_switch_s``): ``pool_load_s``
(loading the ``--v1-seeds`` pool and building the env), ``step_s`` (median step of the paper policy,
counts mode, default budget), ``select_step_s`` (select mode, paper queries plus dropping a quarter
of the slots), ``reset_s`` (median reset on the same scenario), ``reset_switch_s`` (median reset
that switches scenario, pinned round-robin over the pool), ``oracle_decision_s`` (median time of
one decision of the default oracle, horizon "episode": every grid action played to the episode end), ``oracle_actions`` (grid size), targets
``step_target_s`` 0.005 and ``reset_switch_target_s`` 0.05 with ``*_meets_target``.

v2 keys (nested under ``v2``, and flat as ``v2_step_s`` / ``v2_reset_switch_s``; skipped with
``--no-v2``): ``pool_load_s`` (loading the ``--v2-seeds`` journeys, which must be built, and building
the env), ``step_s`` (median step of the paper policy, counts mode, the default budget), ``step_s_p90``,
``select_step_s`` (select mode, the paper's queries plus dropping a quarter of the slots),
``random_step_s`` (uniformly random masked actions), ``reset_s`` (median reset on the same journey),
``reset_switch_s`` (median reset that switches journey, round-robin over the pool), ``lookahead_s``
(the privileged one-step lookahead of the paper action), ``oracle_decision_s`` (one decision of the
grid oracle at the first step: every plan played to the episode end) and ``oracle_plans``; targets
``step_target_s`` 0.005 and ``reset_switch_target_s`` 0.05 with ``*_meets_target``.

v0 keys (unchanged):

Keys: ``load_s`` (first backend load in this process: the cached scenario from disk, or a full
build on a cold cache), ``make_s`` (``gym.make`` once the scenario is in memory), ``reset_s``
(median), ``step_s`` (median over ``--steps`` steps of the paper policy, episodes restarted as
needed), ``step_s_p90``, ``steps_per_s`` (steps / wall time of that loop, resets included),
``evolution_step_s`` (median of a bare ``SamplingSetEvolution.step`` with the same k, n: the
reference measured in the same run) and ``env_overhead_ratio`` = step_s / evolution_step_s,
``render_s`` (median ``rgb_array`` frame), ``random_step_s`` (median step of uniformly random
actions, which can query and sample far more than the paper policy), ``vec_async2_steps_per_s``
(2-worker ``AsyncVectorEnv`` with spawn, env steps per second), ``peak_rss_mb``.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import numpy as np

from benches._common import peak_rss_mb


def add_arguments(parser) -> None:
    parser.add_argument("--preset", default="small", choices=("paper", "small", "tiny"))
    parser.add_argument("--source", default="scenario", choices=("scenario", "synthetic"))
    parser.add_argument("--scenario-seed", type=int, default=0)
    parser.add_argument("--action-mode", default="counts", choices=("counts", "select"))
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--no-vec", action="store_true", help="skip the 2-worker vector-env measurement")
    parser.add_argument("--v1-seeds", default="0-3", help="scenario pool of the v1 measurement (built if missing)")
    parser.add_argument("--v2-seeds", default="0-3", help="journeys of the v2 measurement (must be built)")
    parser.add_argument("--no-v2", action="store_true", help="skip the SamplingSet-v2 measurement")
    parser.add_argument("--v3-seeds", default="0-3", help="markov journeys of the v3 measurement (must be built; "
                        "default 0-3)")
    parser.add_argument("--no-v3", action="store_true", help="skip the SamplingSet-v3 measurement")
    parser.add_argument("--only-v3", action="store_true", help="measure SamplingSet-v3 alone (no v0, v1, v2)")


def _median_times(fn, n: int) -> list[float]:
    out = []
    for _ in range(n):
        t = time.perf_counter()
        fn()
        out.append(time.perf_counter() - t)
    return out


def _step_times(env, policy, n: int) -> list[float]:
    """Times of ``n`` steps of ``policy(obs) -> action`` from ``reset(seed=1)``, episodes restarted
    (reset seeds 2, 3, ...) as they end."""
    out = []
    obs, _ = env.reset(seed=1)
    for i in range(n):
        a = policy(obs)
        t = time.perf_counter()
        obs, _, term, trunc, _ = env.step(a)
        out.append(time.perf_counter() - t)
        if term or trunc:
            obs, _ = env.reset(seed=2 + i)
    return out


def _switch_times(env, seeds: list[int]) -> list[float]:
    """Times of resets pinned round-robin over ``seeds`` (each one switches the scenario)."""
    out = []
    for i in range(max(11, 2 * len(seeds))):
        t = time.perf_counter()
        env.reset(seed=i, options={"scenario_seed": seeds[i % len(seeds)]})
        out.append(time.perf_counter() - t)
    return out[1:] if len(seeds) > 1 else out  # the first reset may be on the same scenario


def run(args) -> dict:
    import gymnasium as gym

    import selfhelp_env  # noqa: F401

    if args.only_v3:
        return {"v3": _bench_v3(args), "peak_rss_mb": peak_rss_mb()}
    from selfhelp_env.envs.legacy import EARLIER_WORLD, get_backend
    from selfhelp_env.evolution import SamplingSetEvolution

    t = time.perf_counter()  # SamplingSet-v0's world (world-v4), not the journeys world
    backend = get_backend(args.source, args.preset, args.scenario_seed, args.cache_dir, progress=True,
                          world=EARLIER_WORLD)
    load_s = time.perf_counter() - t
    kw = dict(preset=args.preset, source=args.source, scenario_seed=args.scenario_seed,
              action_mode=args.action_mode, cache_dir=args.cache_dir)
    t = time.perf_counter()
    env = gym.make("SelfHelp/SamplingSet-v0", **kw)
    make_s = time.perf_counter() - t
    u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
    resets = _median_times(lambda: env.reset(seed=0), 11)

    # paper-policy steps, restarting episodes as needed
    steps = []
    env.reset(seed=1)
    a = u.paper_action()
    t_loop = time.perf_counter()
    for i in range(args.steps):
        t = time.perf_counter()
        _, _, term, trunc, _ = env.step(a)
        steps.append(time.perf_counter() - t)
        if term or trunc:
            env.reset(seed=2 + i)
    loop_s = time.perf_counter() - t_loop

    # reference: the bare Algorithm 1 step with the same k, n
    evo = SamplingSetEvolution(backend.arrays, u.evolution_config)
    rng = np.random.default_rng(0)
    evo.reset(rng)
    ref = []
    for _ in range(args.steps):
        if evo.done:
            evo.reset(rng)
        t = time.perf_counter()
        evo.step(rng=rng)
        ref.append(time.perf_counter() - t)

    # random actions (many more queries and samples than the paper policy)
    rnd = []
    arng = np.random.default_rng(0)
    env.reset(seed=3)
    for _ in range(min(args.steps, 50)):
        act = arng.integers(0, u.action_space.nvec)
        t = time.perf_counter()
        _, _, term, trunc, _ = env.step(act)
        rnd.append(time.perf_counter() - t)
        if term or trunc:
            env.reset()

    renv = gym.make("SelfHelp/SamplingSet-v0", render_mode="rgb_array", **kw)
    renv.reset(seed=0)
    ru: Any = renv.unwrapped
    renv.step(ru.paper_action())
    renders = _median_times(renv.render, 5)
    frame_shape = list(np.asarray(renv.render()).shape)

    out = {
        "preset": args.preset, "source": args.source, "action_mode": args.action_mode,
        "scenario": backend.label, "n_route": backend.n_route, "n_repository": backend.n_repository,
        "n_topics": backend.n_topics, "vocab_size": backend.vocab_size, "n_cycles": u.n_cycles,
        "paper_action": u.paper_action().tolist(),
        "load_s": round(load_s, 4), "make_s": round(make_s, 4),
        "reset_s": statistics.median(resets), "step_s": statistics.median(steps),
        "step_s_p90": float(np.percentile(steps, 90)), "steps_per_s": args.steps / loop_s,
        "evolution_step_s": statistics.median(ref),
        "env_overhead_ratio": statistics.median(steps) / max(statistics.median(ref), 1e-12),
        "random_step_s": statistics.median(rnd), "render_s": statistics.median(renders),
        "frame_shape": frame_shape, "n_steps": args.steps,
        "step_target_s": 0.2, "step_meets_target": statistics.median(steps) < 0.2,
    }
    if not args.no_vec:
        venv = gym.make_vec("SelfHelp/SamplingSet-v0", num_envs=2, vectorization_mode="async",
                            vector_kwargs={"context": "spawn"}, **kw)
        venv.reset(seed=0)
        acts = np.stack([u.paper_action()] * 2)
        n = max(20, args.steps // 2)
        t = time.perf_counter()
        for _ in range(n):
            venv.step(acts)  # autoreset handles episode ends
        out["vec_async2_steps_per_s"] = 2 * n / (time.perf_counter() - t)
        venv.close()
    out["v1"] = _bench_v1(args)
    out["v1_step_s"] = out["v1"]["step_s"]
    out["reset_switch_s"] = out["v1"]["reset_switch_s"]
    if not args.no_v2:
        out["v2"] = _bench_v2(args)
        out["v2_step_s"] = out["v2"]["step_s"]
        out["v2_reset_switch_s"] = out["v2"]["reset_switch_s"]
    if not args.no_v3:
        out["v3"] = _bench_v3(args)
    out["peak_rss_mb"] = peak_rss_mb()
    return out


def _bench_v1(args) -> dict:
    import gymnasium as gym

    from selfhelp_env.agents.oracle import OraclePolicy
    from selfhelp_env.scenario import resolve_seeds

    seeds = list(resolve_seeds(args.v1_seeds))
    kw = dict(preset=args.preset, source=args.source, scenario_seeds=seeds, cache_dir=args.cache_dir)
    t = time.perf_counter()
    env = gym.make("SelfHelp/SamplingSet-v1", **kw)
    pool_load_s = time.perf_counter() - t
    u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
    a = u.paper_action()

    step = _step_times(env, lambda o: a, args.steps)
    same = _median_times(lambda: env.reset(seed=0, options={"scenario_seed": seeds[0]}), 11)
    switch = _switch_times(env, seeds)
    senv = gym.make("SelfHelp/SamplingSet-v1", action_mode="select", **kw)
    su: Any = senv.unwrapped
    sel_a = su.paper_action(n_drop=max(1, su.n_drop_slots // 4))
    sel = _step_times(senv, lambda o: sel_a, args.steps)
    oracle = OraclePolicy(env)
    obs, _ = env.reset(seed=5)
    dec = []
    for _ in range(min(10, u.n_cycles)):
        t = time.perf_counter()
        act, _ = oracle.predict(obs)
        dec.append(time.perf_counter() - t)
        obs, _, term, _, _ = env.step(act)
        if term:
            obs, _ = env.reset()
    out = {
        "seeds": seeds, "budget": u.budget, "sample_cost": u.sample_cost, "n_cycles": u.n_cycles,
        "paper_action": a.tolist(), "pool_load_s": round(pool_load_s, 4),
        "step_s": statistics.median(step), "step_s_p90": float(np.percentile(step, 90)),
        "select_step_s": statistics.median(sel), "reset_s": statistics.median(same),
        "reset_switch_s": statistics.median(switch), "oracle_decision_s": statistics.median(dec),
        "oracle_actions": len(oracle.actions),
        "step_target_s": 0.005, "reset_switch_target_s": 0.05,
    }
    out["step_meets_target"] = out["step_s"] <= 0.005
    out["reset_switch_meets_target"] = out["reset_switch_s"] <= 0.05
    return out


def _journey_env_times(env_id: str, seeds_spec: Any, args, **make_kw: Any) -> tuple[Any, dict]:
    """What SamplingSet-v2 and -v3 (one class) are both measured on: the pool load, the paper
    action's step (counts and select mode), random actions, resets (same journey and switching)
    and the one-step lookahead. Returns the env (reset) and the measurements."""
    import gymnasium as gym

    from selfhelp_env.agents.policies import RandomPolicy
    from selfhelp_env.scenario import resolve_seeds

    seeds = list(resolve_seeds(seeds_spec))
    kw = dict(preset=args.preset, source=args.source, scenario_seeds=seeds, cache_dir=args.cache_dir)
    t = time.perf_counter()
    env = gym.make(env_id, **kw, **make_kw)
    pool_load_s = time.perf_counter() - t
    u: Any = env.unwrapped  # a SelfHelp env (each version has its own attributes)
    paper = u.paper_action()
    step = _step_times(env, lambda o: paper, args.steps)
    senv = gym.make(env_id, action_mode="select", **kw)
    su: Any = senv.unwrapped
    sel_a = su.paper_action(n_drop=max(1, su.n_drop_slots // 4))
    sel = _step_times(senv, lambda o: sel_a, args.steps)
    rnd_policy = RandomPolicy(env, seed=0)
    rnd = _step_times(env, lambda o: rnd_policy.predict(o)[0], min(args.steps, 50))
    same = _median_times(lambda: env.reset(seed=0, options={"scenario_seed": seeds[0]}), 11)
    switch = _switch_times(env, seeds)
    env.reset(seed=5)
    look = _median_times(lambda: u.lookahead(paper), 11)
    out = {
        "seeds": seeds, "budget": u.budget, "warm_start": u.warm_start, "sample_cost": u.sample_cost,
        "n_steps": u.n_steps, "n_repository": u.n_repository, "n_route": int(u.entry.arrays.n_route),
        "paper_action": paper.tolist(), "pool_load_s": round(pool_load_s, 4),
        "step_s": statistics.median(step), "step_s_p90": float(np.percentile(step, 90)),
        "select_step_s": statistics.median(sel), "random_step_s": statistics.median(rnd),
        "reset_s": statistics.median(same), "reset_switch_s": statistics.median(switch),
        "lookahead_s": statistics.median(look), "step_target_s": 0.005, "reset_switch_target_s": 0.05,
    }
    out["step_meets_target"] = out["step_s"] <= 0.005
    out["reset_switch_meets_target"] = out["reset_switch_s"] <= 0.05
    return env, out


def _bench_v2(args) -> dict:
    from selfhelp_env.agents.references import GridOracle

    env, out = _journey_env_times("SelfHelp/SamplingSet-v2", args.v2_seeds, args)
    oracle = GridOracle(env)
    obs, _ = env.reset(seed=5)
    t = time.perf_counter()
    oracle.predict(obs)
    out["oracle_decision_s"] = time.perf_counter() - t
    out["oracle_plans"] = len(oracle.constants) + len(oracle.schedules)
    return out


def _bench_v3(args) -> dict:
    env, out = _journey_env_times("SelfHelp/SamplingSet-v3", args.v3_seeds, args, render_mode="rgb_array")
    u: Any = env.unwrapped
    nothing = u.paper_action(0, 0, 0)
    out["nothing_step_s"] = statistics.median(_step_times(env, lambda o: nothing, args.steps))
    out["interval"] = u.interval
    out["render_s"] = statistics.median(_median_times(env.render, 5))
    return out
