"""What a pool keeps of one scenario: Algorithm 1's arrays plus what an agent may observe."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from selfhelp_env.evolution import EvolutionArrays

__all__ = ["PoolEntry", "image_styles"]


def image_styles(images: Any) -> np.ndarray:
    """The town style of each image of an image set (its themes when it has no styles)."""
    styles = getattr(images, "styles", None)
    return np.asarray(images.themes if styles is None else styles).astype(str)


@dataclass(frozen=True, eq=False)
class PoolEntry:
    """One scenario of a pool: Algorithm 1's arrays plus what an agent may observe.

    ``arrays`` (:class:`~selfhelp_env.evolution.EvolutionArrays`), ``route_theta`` ``(N, T)`` and
    ``repo_theta`` ``(D, T)`` topic proportions, ``vocab_size``, the town style (family) of every
    route and repository image (``route_styles`` ``(N,)``, ``repo_styles`` ``(D,)`` str), its
    district kind (``route_kinds``, ``repo_kinds``; default: the styles, for worlds whose styles
    have no sub-kinds) and ``repository``, the cache key of the repository the journey draws
    from (shared by every journey of a preset; ``""`` when each scenario has its own). Arrays
    loaded from a pool are read-only memory maps of the cache files.
    """

    seed: int
    arrays: EvolutionArrays
    route_theta: np.ndarray
    repo_theta: np.ndarray
    vocab_size: int
    route_styles: np.ndarray
    repo_styles: np.ndarray
    route_kinds: np.ndarray | None = None
    repo_kinds: np.ndarray | None = None
    repository: str = ""

    def __post_init__(self) -> None:
        if self.route_kinds is None:
            object.__setattr__(self, "route_kinds", self.route_styles)
        if self.repo_kinds is None:
            object.__setattr__(self, "repo_kinds", self.repo_styles)
        assert self.route_kinds is not None and self.repo_kinds is not None
        n, d = self.arrays.route_repo_log_perplexity.shape
        if self.route_theta.ndim != 2 or self.route_theta.shape[0] != n or self.repo_theta.shape != (d, self.route_theta.shape[1]):
            raise ValueError(f"route_theta {self.route_theta.shape} and repo_theta {self.repo_theta.shape} do not fit "
                             f"{n} route and {d} repository images with one topic count")
        if self.route_styles.shape != (n,) or self.repo_styles.shape != (d,):
            raise ValueError(f"route_styles {self.route_styles.shape} / repo_styles {self.repo_styles.shape}: "
                             f"expected ({n},) and ({d},)")
        if self.route_kinds.shape != (n,) or self.repo_kinds.shape != (d,):
            raise ValueError(f"route_kinds {self.route_kinds.shape} / repo_kinds {self.repo_kinds.shape}: "
                             f"expected ({n},) and ({d},)")

    @property
    def journey_kinds(self) -> tuple[str, ...]:
        """The district kinds the route visits, in the order it first reaches them."""
        assert self.route_kinds is not None  # __post_init__ defaults it to the styles
        return tuple(dict.fromkeys(str(k) for k in self.route_kinds))

    def oracle_indices(self) -> np.ndarray:
        """Repository indices of the images of the journey's own district kinds (ascending): the
        images an oracle sampling set is drawn from."""
        return np.flatnonzero(np.isin(np.asarray(self.repo_kinds).astype(str), self.journey_kinds)).astype(np.int64)

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        """``(arrays, meta)`` for the cache; :meth:`from_arrays` inverts it."""
        arrays: dict[str, Any] = {"route_theta": self.route_theta, "repo_theta": self.repo_theta,
                  "route_styles": self.route_styles, "repo_styles": self.repo_styles,
                  "route_kinds": self.route_kinds, "repo_kinds": self.repo_kinds}
        meta: dict[str, Any] = {"seed": int(self.seed), "vocab_size": int(self.vocab_size), "evolution": {},
                                "repository": self.repository}
        for f in dataclasses.fields(EvolutionArrays):
            value = getattr(self.arrays, f.name)
            if isinstance(value, np.ndarray):
                arrays[f"evolution.{f.name}"] = value
            elif value is not None:
                meta["evolution"][f.name] = value
        return arrays, meta

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> PoolEntry:
        evo: dict[str, Any] = {name.split(".", 1)[1]: a for name, a in arrays.items() if name.startswith("evolution.")}
        return cls(
            seed=int(meta["seed"]),
            arrays=EvolutionArrays(**evo, **meta["evolution"]),
            route_theta=arrays["route_theta"],
            repo_theta=arrays["repo_theta"],
            vocab_size=int(meta["vocab_size"]),
            route_styles=arrays["route_styles"],
            repo_styles=arrays["repo_styles"],
            route_kinds=arrays.get("route_kinds"),
            repo_kinds=arrays.get("repo_kinds"),
            repository=str(meta.get("repository", "")),
        )
