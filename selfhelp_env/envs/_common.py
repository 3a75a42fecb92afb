"""Input checks shared by the SamplingSet environments (actions, index lists, action-space sizes)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from selfhelp_env import _config
from selfhelp_env.evolution import EvolutionConfig


def check_options(options: Any, allowed: tuple[str, ...]) -> dict[str, Any]:
    """``reset``'s ``options`` as a dict holding only ``allowed`` keys (``None``: none), or
    ``ValueError`` naming them."""
    if options is None:
        return {}
    if not isinstance(options, dict):
        raise ValueError(f"options={options!r} must be a dict (or None); allowed keys: {', '.join(map(repr, allowed))}")
    unknown = sorted(set(options) - set(allowed), key=str)
    if unknown:
        raise ValueError(f"options {unknown} are not understood; allowed: {', '.join(map(repr, allowed))}")
    return dict(options)


def check_action(action: Any, space: spaces.MultiDiscrete, action_mode: str) -> np.ndarray:
    """``action`` as int64 if it is an element of ``space`` (integral floats accepted), else a
    ``ValueError`` naming the shape, the non-integer values or the first entry out of range."""
    a = np.asarray(action)
    if a.shape != space.shape:
        raise ValueError(f"action has shape {a.shape}; expected {space.shape} for action_mode={action_mode!r} "
                         f"(an element of {space})")
    if not np.issubdtype(a.dtype, np.integer):
        if not (np.issubdtype(a.dtype, np.floating) and np.all(np.isfinite(a)) and np.all(a == np.round(a))):
            raise ValueError(f"action={a.tolist()!r} must hold integers (an element of {space})")
    a = a.astype(np.int64)
    hi = space.nvec - 1
    bad = (a < 0) | (a > hi)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"action[{i}]={int(a[i])} is out of range; allowed: 0..{int(hi[i])} "
                         f"(action_mode={action_mode!r}, {space})")
    return a


def index_list(name: str, value: Any, n: int) -> np.ndarray:
    """Repository indices given exactly as integers (``1.5``, ``True`` or ``"3"`` are refused)."""
    a = np.asarray(value)
    if a.ndim != 1 or a.size == 0 or not np.issubdtype(a.dtype, np.integer):
        raise ValueError(f"{name}={value!r} must be a non-empty 1-d sequence of integer repository indices 0..{n - 1}")
    if a.min() < 0 or a.max() >= n:
        raise ValueError(f"{name} holds {a.min()}..{a.max()}; allowed: repository indices 0..{n - 1}")
    return a.astype(np.int64)


def cycle_sizes(preset: str, overrides: dict[str, Any], n_candidates: Any, max_queries: Any,
                max_samples: Any) -> tuple[EvolutionConfig, int, int, int, int, int]:
    """The env's Algorithm 1 settings (the preset's with ``overrides``) and its action sizes.

    Returns ``(evolution_config, k_novel, n_samples, n_candidates, max_queries, max_samples)``:
    ``k_novel``/``n_samples`` are the preset's paper-policy values; the sizes default to ``2 k``
    candidates, ``n_candidates`` queries and ``2 n`` samples, each checked when given."""
    base = EvolutionConfig.from_preset(preset)
    config = EvolutionConfig.from_preset(preset, **overrides)  # validates
    n_cand = max(1, 2 * base.k_novel) if n_candidates is None else _config.check_int("n_candidates", n_candidates, 1)
    max_q = n_cand if max_queries is None else _config.check_int("max_queries", max_queries, 0, n_cand)
    max_s = max(1, 2 * base.n_samples) if max_samples is None else _config.check_int("max_samples", max_samples, 0)
    return config, base.k_novel, base.n_samples, n_cand, max_q, max_s


def synthetic_sizes(preset: str, world: dict[str, Any] | None = None) -> tuple[int, int, int, int, int]:
    """``(route images, repository images, sections, topics, vocabulary)`` of ``preset`` (with the
    ``WorldConfig`` overrides ``world``) for ``source="synthetic"``, read from the stage configs'
    presets (the one source of sizes)."""
    from selfhelp_env.topics import TopicConfig
    from selfhelp_env.vision import VisionConfig  # the vision package imports OpenCV and faiss
    from selfhelp_env.world import WorldConfig

    preset = _config.check_preset(preset)
    w = WorldConfig.from_preset(preset, **(world or {}))
    v, t = VisionConfig.from_preset(preset), TopicConfig.from_preset(preset)
    return w.n_citycentre, w.n_urban, w.n_sections, t.n_topics, v.vocab_size
