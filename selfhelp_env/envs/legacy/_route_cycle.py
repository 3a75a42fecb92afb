"""What ``SelfHelp/SamplingSet-v0`` and ``-v1`` share on top of the env base: both are runs of
improvement cycles over one whole route of world-v4 (one cycle a route section), so both check
the same arguments (:class:`RouteCycleConfig`), keep the same settings and whole-route metrics
(:class:`RouteCycleEnv`) and cost an image added in units of a metric in [0, 1]."""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

from selfhelp_env import _config
from selfhelp_env.envs._common import cycle_sizes
from selfhelp_env.evolution import EvolutionConfig

ACTION_MODES = ("counts", "select")
RENDER_MODES = ("rgb_array",)
#: The largest cost per image added (rewards are gains of a metric in [0, 1]): at 1, one image
#: costs the whole range of the metric, so any larger cost only scales the penalty towards an
#: infinite reward.
MAX_SAMPLE_COST = 1.0


def check_sample_cost(value: Any) -> float:
    """``sample_cost`` as a float in ``[0, MAX_SAMPLE_COST]``, or ``ValueError`` naming it."""
    return _config.check_float("sample_cost", value, 0.0, MAX_SAMPLE_COST)


@dataclass(frozen=True)
class RouteCycleConfig:
    """What v0's and v1's configs (its subclasses) hold alike: the arguments both check the same
    way (:meth:`check`), validated and resolved."""

    preset: str
    reward: str
    action_mode: str
    source: str
    render_mode: str | None
    cache_dir: str | None
    evolution_config: EvolutionConfig
    k_novel: int
    n_samples: int
    n_candidates: int
    max_queries: int
    max_samples: int

    @staticmethod
    def check(*, preset: str, reward: str, rewards: tuple[str, ...], action_mode: str, source: str,
              sources: tuple[str, ...], render_mode: str | None, cache_dir: str | os.PathLike[str] | None,
              budget: int | None, removal: str, n_cycles: int | None, temperature: float | None,
              per_word: bool, n_candidates: int | None, max_queries: int | None,
              max_samples: int | None) -> dict[str, Any]:
        """The fields of this class from the arguments v0's and v1's constructors share
        (``preset`` already checked; ``rewards`` and ``sources``: what the version allows), by
        name; ``ValueError`` names a bad argument."""
        reward = _config.check_choice("reward", reward, rewards)
        action_mode = _config.check_choice("action_mode", action_mode, ACTION_MODES)
        source = _config.check_choice("source", source, sources)
        if render_mode is not None:
            _config.check_choice("render_mode", render_mode, RENDER_MODES)
        overrides: dict[str, Any] = {"budget": budget, "removal": removal}
        if n_cycles is not None:
            overrides["n_cycles"] = _config.check_int("n_cycles", n_cycles, 1)
        if temperature is not None:
            overrides["temperature"] = _config.check_float("temperature", temperature, 0.0, lo_open=True)
        if _config.check_choice("per_word", per_word, (True, False)):
            overrides["length_scaled"] = False
        sizes = cycle_sizes(preset, overrides, n_candidates, max_queries, max_samples)
        names = ("evolution_config", "k_novel", "n_samples", "n_candidates", "max_queries", "max_samples")
        return {"preset": preset, "reward": reward, "action_mode": action_mode, "source": source,
                "render_mode": render_mode, "cache_dir": None if cache_dir is None else os.fspath(cache_dir),
                **dict(zip(names, sizes, strict=True))}


class RouteCycleEnv:
    """What v0 and v1, the envs of improvement cycles over one whole route, share on top of the
    base: the whole-route metrics they keep of their sampling set, :attr:`metrics` now and :attr:`initial_metrics` at reset (``fabmap.LoopClosureMetrics``;
    privileged; ``None`` before the first reset; the env sets ``_metrics`` and
    ``_initial_metrics``), and the settings their configs have in common (:meth:`_keep_settings`)."""

    _metrics: Any = None
    _initial_metrics: Any = None

    def _keep_settings(self, config: RouteCycleConfig) -> None:
        """Keep ``config`` (``self.config``) and the settings of its :class:`RouteCycleConfig` part
        as the env's attributes."""
        self.config = config
        self.preset, self.reward_name, self.action_mode = config.preset, config.reward, config.action_mode
        self.source, self.render_mode, self.cache_dir = config.source, config.render_mode, config.cache_dir
        self.evolution_config, self.k_novel, self.n_samples = config.evolution_config, config.k_novel, config.n_samples
        self.n_candidates, self.max_queries, self.max_samples = (config.n_candidates, config.max_queries,
                                                                 config.max_samples)

    @property
    def metrics(self) -> Any:
        """Whole-route metrics of the current sampling set."""
        return self._metrics

    @property
    def initial_metrics(self) -> Any:
        """Whole-route metrics of the sampling set at reset."""
        return self._initial_metrics


