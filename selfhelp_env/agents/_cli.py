"""What the agent commands share on the command line (``selfhelp baseline | compare | sweep train``,
``python -m selfhelp_env.agents.X``): the one builder of the environment options
(:func:`add_env_arguments`), their checks before any work, the options of the measurements on
training scenarios, ``KEY=VALUE`` lists, and the script entry (:func:`script_main`)."""

from __future__ import annotations

import argparse
import logging
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import Any

from selfhelp_env import ENV_IDS, _config
from selfhelp_env.agents.policies import ConstantChoice, load_constant
from selfhelp_env.envs.journey_env import VERSION_KWARGS, JourneyEnv
from selfhelp_env.envs.legacy import EARLIER_WORLD, get_backend
from selfhelp_env.envs.legacy.sampling_set_v0 import REWARDS as V0_REWARDS
from selfhelp_env.envs.legacy.sampling_set_v1 import REWARDS, SamplingSetV1Env
from selfhelp_env.scenario import resolve_seeds

#: the ``--env`` choices of the commands that train and compare over a pool (v0 is refused there)
POOL_ENVS = ("v0", "v1", "v2")
#: the ``--env`` choices of ``selfhelp compare``
COMPARE_ENVS = ("v1", "v2", "v3")
#: the ``--env`` choices of the training command
TRAIN_ENVS = ("v1", "v2", "v3")
#: the journey envs (one class, :class:`~selfhelp_env.envs.journey_env.JourneyEnv`)
JOURNEY_ENVS = (ENV_IDS["v2"], ENV_IDS["v3"])
#: what each environment option defaults to, per version (the help texts name them)
_DEFAULTS = {
    "reward": {"v0": "max_precision", "v1": "tolerant_average_precision", "v2": "tolerant_average_precision",
               "v3": "tolerant_average_precision"},
    "sample_cost": {"v0": "0", "v1": "sampling_set_v1.SAMPLE_COSTS[preset] (measured)", "v2": "1 / budget AP points",
                    "v3": "journey_env.SAMPLE_COSTS[source][preset] AP points (measured; none for scenario tiny)"},
    "budget": {"v0": "none", "v1": "the preset's budget", "v2": "journey_env.BUDGETS['recurring'][source][preset]",
               "v3": "journey_env.BUDGETS['markov'][source][preset]"},
    "n_cycles": {"v0": "the preset's cycles", "v1": "the preset's cycles",
                 "v2": "n_steps: the most the pool's journeys allow, at most 19",
                 "v3": "n_steps: the most the pool's journeys allow, at most 250"},
}


def _per_env(name: str, envs: tuple[str, ...]) -> str:
    """``"v1, v2 X; v3 Y"``: the default of option ``name`` for each version of ``envs``."""
    groups: dict[str, list[str]] = {}
    for v in envs:
        groups.setdefault(_DEFAULTS[name][v], []).append(v)
    return "; ".join(f"{', '.join(vs)} {text}" for text, vs in groups.items())


def _budget(text: str) -> int | str | None:
    """``--budget``: an integer >= 1, ``none`` (unbounded) or ``preset`` (the env's default)."""
    t = text.strip().lower()
    if t in ("none", "preset"):
        return None if t == "none" else "preset"
    try:
        return int(t)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--budget={text!r}: give an integer >= 1, 'none' or 'preset'") from None


def add_env_arguments(parser: argparse.ArgumentParser, preset: str = "small", pool: str | None = None,
                      envs: tuple[str, ...] = ("v0", "v1"), default_env: str = "v1",
                      action_mode_help: str = "the env's action mode (default counts)") -> None:
    """The environment options of the agent commands (``None`` = the env's own default); with
    ``pool``, also ``--pool``, the scenario seeds the env draws from (default ``pool``);
    ``envs``: the ``--env`` choices, ``default_env`` the default. The help texts name each
    default of the versions in ``envs``."""
    g = parser.add_argument_group("environment")
    g.add_argument("--env", default=default_env, choices=envs, help=f"SamplingSet version (default {default_env})")
    g.add_argument("--preset", default=preset, choices=_config.PRESET_NAMES, help=f"sizes (default {preset})")
    g.add_argument("--action-mode", default="counts", choices=("counts", "select"), help=action_mode_help)
    g.add_argument("--reward", default=None, choices=REWARDS,
                   help=f"metric whose gain is rewarded (default: {_per_env('reward', envs)})")
    g.add_argument("--sample-cost", type=float, default=None,
                   help=f"reward cost per image added (default: {_per_env('sample_cost', envs)})")
    g.add_argument("--budget", type=_budget, default="preset",
                   help="maximum sampling-set size: an integer, 'none' or 'preset' (default preset: "
                        f"{_per_env('budget', envs)})")
    g.add_argument("--n-cycles", type=int, default=None,
                   help=f"steps per episode (default: {_per_env('n_cycles', envs)})")
    g.add_argument("--source", default="scenario", choices=("scenario", "synthetic"),
                   help="'scenario' (simulated worlds, cached) or 'synthetic' arrays (smoke runs) (default scenario)")
    g.add_argument("--cache-dir", default=None, help="artefact cache (default: $SELFHELP_CACHE or the user cache)")
    if pool is not None:
        parser.add_argument("--pool", default=pool,
                            help=f"scenario seeds of the env: a split name, 'A-B' or '0,3,5' (default {pool})")


def env_id_from_args(args: argparse.Namespace) -> str:
    return ENV_IDS[getattr(args, "env", "v0")]


def env_kwargs_from_args(args: argparse.Namespace) -> dict[str, Any]:
    """Keyword arguments of the env (those left at ``None`` take the env's default)."""
    if env_id_from_args(args) in JOURNEY_ENVS:
        return _journey_kwargs(args)
    v1 = env_id_from_args(args).endswith("-v1")
    kw: dict[str, Any] = dict(preset=args.preset, action_mode=args.action_mode, source=args.source,
                              cache_dir=args.cache_dir)
    if args.reward is not None:
        kw["reward"] = args.reward
    elif not v1:
        kw["reward"] = "max_precision"
    if args.sample_cost is not None:
        kw["sample_cost"] = args.sample_cost
    elif not v1:
        kw["sample_cost"] = 0.0
    if args.budget != "preset":
        kw["budget"] = args.budget
    elif not v1:
        kw["budget"] = None
    if args.n_cycles is not None:
        kw["n_cycles"] = args.n_cycles
    return kw


def _journey_kwargs(args: argparse.Namespace) -> dict[str, Any]:
    """SamplingSet-v2's and -v3's keyword arguments: only the options given (every other one at the
    env's default); ``--n-cycles`` is its ``n_steps``; it always has a budget (``--budget none`` is refused)."""
    kw: dict[str, Any] = dict(preset=args.preset, action_mode=args.action_mode, source=args.source,
                              cache_dir=args.cache_dir)
    if args.budget is None:
        raise ValueError(f"--budget=none: SamplingSet-{args.env} always has an on-board budget; give an integer "
                         "or 'preset'")
    if args.budget != "preset":
        kw["budget"] = args.budget
    for name, value in (("reward", args.reward), ("sample_cost", args.sample_cost), ("n_steps", args.n_cycles)):
        if value is not None:
            kw[name] = value
    return kw


def check_env_args(args: argparse.Namespace) -> dict[str, Any]:
    """Validate the environment options and ``--cache-dir`` before any work (v1's argument rules,
    which v0 shares; v2's and v3's own). Returns the env's resolved sizes (see ``SamplingSetV1Env.check_arguments``
    and ``JourneyEnv.check_arguments``)."""
    kw = env_kwargs_from_args(args)
    if args.source == "scenario":
        _config.check_cache_dir("--cache-dir", args.cache_dir)
    env_id = env_id_from_args(args)
    if env_id in JOURNEY_ENVS:
        return JourneyEnv.check_arguments(**{**VERSION_KWARGS[env_id], **kw, "scenario_seeds": [0]})
    if not env_id_from_args(args).endswith("-v1"):
        _config.check_choice("--reward", kw["reward"], V0_REWARDS)
    return SamplingSetV1Env.check_arguments(**{**kw, "scenario_seeds": [0]})


def env_from_args(args: argparse.Namespace) -> tuple[str, dict[str, Any]]:
    """``(env_id, env kwargs)`` of options built with ``add_env_arguments(..., pool=...)``,
    validated before any work (v1, v2 or v3: the agents train and are compared over a pool)."""
    env_id = env_id_from_args(args)
    if env_id not in (ENV_IDS["v1"], *JOURNEY_ENVS):
        raise ValueError(f"--env={args.env!r} is not allowed here; training and comparison use a pool env "
                         "(--env v1, v2 or v3)")
    seeds = resolve_seeds(args.pool, "--pool")
    check_env_args(args)
    return env_id, {**env_kwargs_from_args(args), "scenario_seeds": list(seeds)}


#: the options that make a tuned constant another env's: each one the file records must equal the
#: env's (``budget`` and ``n_cycles`` as the env resolves them)
CONSTANT_ENV_OPTIONS = ("preset", "source", "action_mode", "reward", "sample_cost", "budget", "n_cycles")


def check_constant_file(arg: str, path: Any, heldout: Any, env_kwargs: dict[str, Any],
                        env_id: str = ENV_IDS["v1"]) -> ConstantChoice:
    """The best constant saved in file ``path`` (``--constant``), checked whole before any output
    exists: a readable ``policies.save_constant`` JSON, tuned on none of the ``heldout`` seeds, for
    env ``env_id`` with the same :data:`CONSTANT_ENV_OPTIONS` as ``env_kwargs`` (those the file
    records), whose ``(k, n)`` fits the action space of that env. Errors name ``arg``."""
    p = Path(os.fspath(path)).expanduser()
    if not p.is_file():
        raise ValueError(f"{arg}={str(path)!r} is not a file; allowed: a best-constant JSON written by "
                         f"python -m selfhelp_env.agents.best_constant")
    try:
        choice = load_constant(p)
    except ValueError as exc:  # (its message starts with the file, which the flag's value names)
        raise ValueError(f"{arg}={str(path)!r}: {str(exc).removeprefix(f'{p}: ')}") from None
    leaked = sorted(set(resolve_seeds(heldout)) & set(choice.train_seeds))
    if leaked:
        raise ValueError(f"{arg}={str(path)!r} was tuned on held-out scenarios {leaked}; allowed: a constant tuned "
                         f"on training seeds only")
    if choice.env_id != env_id:
        raise ValueError(f"{arg}={str(path)!r} was tuned for {choice.env_id}; allowed: a constant tuned for {env_id} "
                         f"(python -m selfhelp_env.agents.best_constant)")
    sizes = SamplingSetV1Env.check_arguments(**{**env_kwargs, "scenario_seeds": [0]})
    here = {**env_kwargs, "budget": sizes["budget"], "n_cycles": sizes["n_cycles"]}
    differ = [f"{name}={choice.env_kwargs[name]!r} (here {here[name]!r})" for name in CONSTANT_ENV_OPTIONS
              if name in choice.env_kwargs and name in here and choice.env_kwargs[name] != here[name]]
    if differ:
        raise ValueError(f"{arg}={str(path)!r} was tuned with {', '.join(differ)}; allowed: a constant tuned for "
                         f"these environment options")
    for name, value, most in (("k", choice.k, sizes["max_queries"]), ("n", choice.n, sizes["max_samples"])):
        if value > most:
            raise ValueError(f"{arg}={str(path)!r}: {name}={value} exceeds the env's {most}; allowed: a constant "
                             f"tuned for these environment options")
    return choice


def prebuild(env_kwargs: dict[str, Any], scenario_seeds: list[int]) -> None:
    """Load or build each scenario once with a progress bar (the env then finds it in memory)."""
    for s in scenario_seeds:
        print(f"scenario {env_kwargs['source']}/{env_kwargs['preset']} seed {s}: loading (building on a cold cache)",
              file=sys.stderr, flush=True)
        get_backend(env_kwargs["source"], env_kwargs["preset"], int(s), env_kwargs.get("cache_dir"), progress=True,
                    world=EARLIER_WORLD)


def add_measurement_arguments(parser: argparse.ArgumentParser, episodes_help: str) -> None:
    """The options of the command that tunes on training scenarios (``agents.best_constant``)."""
    parser.add_argument("--preset", default="small", choices=_config.PRESET_NAMES, help="sizes (default small)")
    parser.add_argument("--seeds", default="train",
                        help="training scenario seeds (default train; held-out seeds are refused)")
    parser.add_argument("--episodes", type=int, default=2, help=f"{episodes_help} (default 2)")
    parser.add_argument("--source", default="scenario", choices=("scenario", "synthetic"),
                        help="'scenario' (simulated worlds, cached) or 'synthetic' arrays (default scenario)")
    parser.add_argument("--cache-dir", default=None, help="artefact cache (default: $SELFHELP_CACHE or the user cache)")
    parser.add_argument("--out", required=True, help="JSON file to write")


def check_measurement_args(args: argparse.Namespace) -> Path:
    """Check the options of :func:`add_measurement_arguments` before any work; returns ``--out``."""
    _config.check_int("--episodes", args.episodes, 1)
    out = _config.check_output_file("--out", args.out, (".json",))
    if args.source == "scenario":
        _config.check_cache_dir("--cache-dir", args.cache_dir)
    return out


def parse_kv(items: list[str], arg: str = "--hp") -> dict[str, Any]:
    """``["ent_coef=0", "n_steps=64", "removal=oldest"]`` -> ``{"ent_coef": 0, "n_steps": 64, "removal": "oldest"}``
    (ints, then floats, then ``none``/``true``/``false``, else the string)."""
    out: dict[str, Any] = {}
    for it in items:
        k, sep, v = it.partition("=")
        if not sep or not k:
            raise ValueError(f"{arg} {it!r} must be KEY=VALUE")
        for conv in (int, float):
            try:
                out[k] = conv(v)
                break
            except ValueError:
                continue
        else:
            out[k] = {"none": None, "true": True, "false": False}.get(v.lower(), v)
    return out


def parse_timesteps(items: list[str], algos: list[str], arg: str = "--timesteps") -> dict[str, int]:
    """``["20000"]`` (every algorithm) or ``["ppo=17000", "a2c=12000", ...]`` (one per algorithm of
    ``algos``) -> ``{algo: steps}``."""
    if len(items) == 1 and "=" not in items[0]:
        try:
            n = int(items[0])
        except ValueError:
            raise ValueError(f"{arg}={items[0]!r} is not an integer (or give ALGO=N per algorithm)") from None
        return {a: _config.check_int(arg, n, 1) for a in algos}
    out: dict[str, int] = {}
    for it in items:
        a, sep, steps = it.partition("=")
        if not sep or a not in algos:
            raise ValueError(f"{arg} {it!r}: give ALGO=N for each --algo ({', '.join(algos)})")
        try:
            out[a] = _config.check_int(f"{arg} {a}", int(steps), 1)
        except ValueError as exc:
            raise ValueError(f"{arg} {it!r}: {exc}") from None
    missing = [a for a in algos if a not in out]
    if missing:
        raise ValueError(f"{arg} names no count for {', '.join(missing)}")
    return out


def script_main(
    doc: str | None,
    add_arguments: Callable[[argparse.ArgumentParser], None],
    run: Callable[[argparse.Namespace], int],
    argv: list[str] | None = None,
) -> int:
    """Parse ``argv`` with ``add_arguments``, call ``run``; a ``ValueError`` becomes exit code 2."""
    parser = argparse.ArgumentParser(description=(doc or "").splitlines()[0] if doc else None)
    add_arguments(parser)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.WARNING)
    try:
        return run(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
