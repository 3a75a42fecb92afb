"""The configuration of a scenario: every stage's config plus the scenario seed."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from selfhelp_env import _config
from selfhelp_env.evolution import EvolutionConfig
from selfhelp_env.fabmap import FabmapConfig
from selfhelp_env.topics import TopicConfig
from selfhelp_env.world import WorldConfig, shard_key, shard_sizes

if TYPE_CHECKING:  # the vision package imports OpenCV and faiss; it is loaded when a config is made
    from selfhelp_env.vision import VisionConfig

#: Version of the scenario arrays' layout and content (part of every scenario cache key).
SCENARIO_VERSION = "2"

#: ``ScenarioConfig.from_preset`` overrides for image folders (the robot's own images): the sizes,
#: route sections and ground-truth rule of the earlier world (``layout="towns"``: 10 route sections
#: on ``small`` and ``paper``, the paper's City Centre split), whatever the default world.
FOLDER_OVERRIDES: dict[str, Any] = {"world__layout": "towns"}

#: The scenario's image sets (roles) and the simulated world that provides each.
WORLD_ROLES: dict[str, str] = {"repository": "urban", "route": "citycentre", "college": "college"}

#: How journeys move between their districts (``WorldConfig.journey_schedule``): ``"recurring"``
#: (SamplingSet-v2's pools) or ``"markov"`` (SamplingSet-v3's), and the most district kinds a
#: ``"markov"`` journey visits per preset
JOURNEY_SCHEDULES = ("recurring", "markov")
MARKOV_KINDS_MAX: dict[str, int] = {"tiny": 3, "small": 6, "paper": 6, "city": 6}

__all__ = ["FOLDER_OVERRIDES", "JOURNEY_SCHEDULES", "MARKOV_KINDS_MAX", "SCENARIO_VERSION", "WORLD_ROLES",
           "ScenarioConfig", "journey_overrides", "world_sources"]


def journey_overrides(preset: str, journeys: str = "recurring") -> dict[str, Any]:
    """The :meth:`ScenarioConfig.from_preset` overrides of the journeys ``journeys`` (one of
    :data:`JOURNEY_SCHEDULES`) of ``preset``: none for ``"recurring"``."""
    _config.check_preset(preset)
    if _config.check_choice("journeys", journeys, JOURNEY_SCHEDULES) == "recurring":
        return {}
    return {"world__journey_schedule": "markov", "world__journey_kinds_max": MARKOV_KINDS_MAX[preset]}

_PARTS = ("world", "vision", "topics", "fabmap", "evolution")


def _part_classes() -> dict[str, Any]:  # the config classes, each with from_preset
    from selfhelp_env.vision import VisionConfig  # OpenCV and faiss: loaded when a config is made

    return {
        "world": WorldConfig,
        "vision": VisionConfig,
        "topics": TopicConfig,
        "fabmap": FabmapConfig,
        "evolution": EvolutionConfig,
    }


@dataclass(frozen=True)
class ScenarioConfig:
    """The configurations of every stage for one scenario, plus its seed.

    Build with :meth:`from_preset`; ``seed`` seeds the three worlds (the world stage mixes in each
    world's name) and, unless overridden, becomes ``vision.seed`` (vocabulary) and
    ``topics.seed`` (Gibbs chain and fold-in).
    """

    preset: str
    seed: int
    world: WorldConfig
    vision: VisionConfig
    topics: TopicConfig
    fabmap: FabmapConfig
    evolution: EvolutionConfig

    def __post_init__(self) -> None:
        _config.set_checked(self, preset=_config.check_preset(self.preset), seed=_config.check_int("seed", self.seed, 0, 2**32 - 1))
        classes = _part_classes()
        for name in _PARTS:
            if not isinstance(getattr(self, name), classes[name]):
                raise ValueError(f"{name}={getattr(self, name)!r} must be a {classes[name].__name__}")
        self.fabmap.check_evolution_settings()  # a FAB-MAP setting Algorithm 1 cannot honour fails here
        if self.evolution.n_cycles > self.world.n_sections:
            raise ValueError(
                f"n_cycles={self.evolution.n_cycles} exceeds the route's n_sections={self.world.n_sections}; "
                f"allowed: 1..{self.world.n_sections}"
            )

    @classmethod
    def from_preset(cls, preset: str, seed: int = 0, **overrides: Any) -> ScenarioConfig:
        """Every stage's preset with ``overrides`` applied.

        An override is either a whole part (``world=WorldConfig(...)``), a field name that exactly
        one part has (``vocab_size=500``, ``k_novel=3``), or ``part__field`` for any field
        (``vision__seed=3``).
        """
        _config.check_preset(preset)
        classes = _part_classes()
        per_part: dict[str, dict[str, Any]] = {p: {} for p in _PARTS}
        whole: dict[str, Any] = {}
        fields = {p: {f.name for f in dataclasses.fields(c)} for p, c in classes.items()}
        for key, value in overrides.items():
            if key in _PARTS:
                whole[key] = value
            elif "__" in key:
                part, fname = key.split("__", 1)
                if part not in _PARTS or fname not in fields[part]:
                    raise ValueError(f"override {key}={value!r}: unknown part or field; parts: {', '.join(_PARTS)}")
                per_part[part][fname] = value
            else:
                owners = [p for p in _PARTS if key in fields[p]]
                if not owners:
                    raise ValueError(f"override {key}={value!r} is not a field of any stage config ({', '.join(_PARTS)})")
                if len(owners) > 1:
                    raise ValueError(
                        f"override {key}={value!r} is ambiguous (a field of {', '.join(owners)}); "
                        f"write it as {owners[0]}__{key}=..."
                    )
                per_part[owners[0]][key] = value
        parts: dict[str, Any] = {}
        for p in _PARTS:
            if p in whole and per_part[p]:
                raise ValueError(f"override {p}= and {p} fields {sorted(per_part[p])} together; give one")
        parts["world"] = whole.get("world") or classes["world"].from_preset(preset, **per_part["world"])
        world = parts["world"]
        # the vocabulary and the Gibbs chain are seeded by the scenario seed, or by the repository
        # seed when every journey shares the repository, unless given explicitly; Algorithm 1
        # runs one cycle per route section unless told otherwise
        shared_seed = int(world.repository_seed) if getattr(world, "shared_repository", False) else int(seed)
        per_part["vision"].setdefault("seed", shared_seed)
        per_part["topics"].setdefault("seed", shared_seed)
        if "evolution" not in whole and hasattr(world, "n_sections"):
            per_part["evolution"].setdefault("n_cycles", world.n_sections)
        for p in _PARTS[1:]:
            parts[p] = whole[p] if p in whole else classes[p].from_preset(preset, **per_part[p])
        return cls(preset=preset, seed=int(seed), **parts)


def world_sources(config: ScenarioConfig) -> dict[str, str]:
    """The cache names of the rendered images of each role (the worlds' own cache keys; the shared
    repository of the journeys world is named by its shards')."""
    from selfhelp_env.vision import world_source_key  # OpenCV and faiss: loaded on use

    world = config.world
    if not world.shared_repository:
        return {role: world_source_key(name, world, config.seed) for role, name in WORLD_ROLES.items()}
    shards = [shard_key(world, s) for s in range(len(shard_sizes(world)))]
    return {"repository": _config.config_key("repository-images", shards),
            "route": world_source_key("citycentre", world, config.seed),
            "college": world_source_key("college", world, world.repository_seed)}
