"""Loop-closure ground truth from camera poses (pure numpy/scipy).

:func:`pose_pairs` is the one rule: two route images show the same place when their cameras are
closer than a radius, look the same way (view directions within a heading tolerance, so the same
side of the street) and are more than ``window`` images apart in time (consecutive frames are not
loop closures). The simulator's strict ground truth uses it with ``WorldConfig.gt_radius`` and
45 degrees; the tolerant ground truth with ``WorldConfig.gt_tolerance_radius`` and
``WorldConfig.gt_tolerance_deg``, wide enough that the neighbouring frames of a true revisit count.
:class:`GroundTruthRule` holds those five settings, so the simulated worlds and image folders with
poses apply the same rule.

:func:`check_loop_closures` is the one check that a route's ground truth can give a meaningful
score: a route with no strict pair a detector could report (more than FAB-MAP's exclusion window
apart) is refused, since every precision and recall would be 0 %, and one with fewer than
:data:`FEW_LOOP_CLOSURES` pairs is warned about.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from selfhelp_env import _config
from selfhelp_env.world.config import STRICT_HEADING_DEG

__all__ = ["FEW_LOOP_CLOSURES", "GroundTruthRule", "check_loop_closures", "pose_pairs"]

log = logging.getLogger(__name__)

#: Below this many strict ground-truth pairs a route's precision and recall move in steps of more
#: than 10 points per pair: the route is scored, with a warning.
FEW_LOOP_CLOSURES = 10


def check_loop_closures(pairs: np.ndarray, source: str, rule: str, exclude_window: int = 0) -> int:
    """The number of strict ground-truth ``pairs`` ``(i, j)`` a detector can report, those with
    ``i - j > exclude_window`` (FAB-MAP never matches a query to the ``exclude_window`` images
    before it).

    ``ValueError`` naming ``source`` (the route, or the file its ground truth comes from) and
    ``rule`` (how its pairs were made) when there is none; a warning when there are fewer than
    :data:`FEW_LOOP_CLOSURES`."""
    pairs = np.asarray(pairs, np.int64).reshape(-1, 2)
    window = _config.check_int("exclude_window", exclude_window, 0)
    n = int(((pairs[:, 0] - pairs[:, 1]) > window).sum())
    beyond = f" more than exclude_window={window} images apart" if window else ""
    if n == 0:
        within = f" ({len(pairs)} pairs, all within the window)" if len(pairs) else ""
        raise ValueError(f"{source}: no ground-truth loop closure{beyond}{within}: {rule}; every precision and "
                         f"recall would be 0 %; allowed: a route that revisits places, with at least one such pair")
    if n < FEW_LOOP_CLOSURES:
        log.warning("%s: only %d ground-truth loop closures%s (%s); with fewer than %d, precision and recall "
                    "move in steps of more than 10 points", source, n, beyond, rule, FEW_LOOP_CLOSURES)
    return n


def pose_pairs(positions: np.ndarray, headings: np.ndarray, radius: float, max_heading_deg: float = 45.0,
               window: int = 0) -> np.ndarray:
    """Pairs ``(i, j)``, ``i > j + window``, whose camera positions (x, y) are closer than
    ``radius`` and whose view directions differ by less than ``max_heading_deg`` degrees.

    Returns an ``(M, 2)`` int64 array sorted by ``i`` then ``j``."""
    positions = np.asarray(positions, np.float64)
    headings = np.asarray(headings, np.float64)
    if positions.ndim != 2 or positions.shape[1] < 2:
        raise ValueError(f"positions has shape {positions.shape}; expected (N, 2) or (N, 3)")
    if headings.shape != (len(positions),):
        raise ValueError(f"headings has shape {headings.shape}; expected ({len(positions)},)")
    radius = _config.check_float("radius", radius, 0.0, None, lo_open=True)
    max_heading_deg = _config.check_float("max_heading_deg", max_heading_deg, 0.0, 180.0)
    window = _config.check_int("window", window, 0)
    empty = np.zeros((0, 2), np.int64)
    if len(positions) < 2:
        return empty
    pairs = cKDTree(positions[:, :2]).query_pairs(radius * (1 - 1e-9), output_type="ndarray").astype(np.int64)
    if len(pairs) == 0:
        return empty
    i, j = pairs.max(1), pairs.min(1)
    same_way = np.cos(headings[i] - headings[j]) > math.cos(math.radians(max_heading_deg))
    keep = same_way & ((i - j) > window)
    out = np.stack([i[keep], j[keep]], 1)
    return out[np.lexsort((out[:, 1], out[:, 0]))] if len(out) else empty


@dataclass(frozen=True)
class GroundTruthRule:
    """The settings of :func:`pose_pairs` for a strict and a tolerant ground truth.

    Strict pairs: cameras closer than ``radius`` metres, views within ``heading_deg`` degrees;
    tolerant pairs: within ``tolerance_radius`` (at least ``radius``) and ``tolerance_deg`` (at
    least ``heading_deg``); both more than ``window`` frames apart. ``None`` tolerances are the
    strict values. Errors name the settings as :class:`~selfhelp_env.world.WorldConfig` and
    ``ImageSet.from_folder`` call them (``gt_radius``, ``gt_heading_deg``, ``gt_window``,
    ``gt_tolerance_radius``, ``gt_tolerance_deg``)."""

    radius: float
    heading_deg: float = STRICT_HEADING_DEG
    window: int = 0
    tolerance_radius: float | None = None
    tolerance_deg: float | None = None

    def __post_init__(self) -> None:
        radius = _config.check_float("gt_radius", self.radius, 0.0, 1e6, lo_open=True)
        heading = _config.check_float("gt_heading_deg", self.heading_deg, 0.0, 180.0)
        tolerance_radius = radius if self.tolerance_radius is None else self.tolerance_radius
        tolerance_deg = heading if self.tolerance_deg is None else self.tolerance_deg
        _config.set_checked(
            self, radius=radius, heading_deg=heading, window=_config.check_int("gt_window", self.window, 0, 100_000),
            tolerance_radius=_config.check_float("gt_tolerance_radius", tolerance_radius, radius, 1e6),
            tolerance_deg=_config.check_float("gt_tolerance_deg", tolerance_deg, heading, 180.0))

    @classmethod
    def from_world_config(cls, config: Any, **overrides: Any) -> GroundTruthRule:
        """The rule of ``config`` (a ``WorldConfig``: ``gt_radius``, 45 degrees, ``gt_window``,
        ``gt_tolerance_radius``, ``gt_tolerance_deg``); ``overrides`` that are not ``None``
        replace single fields (``radius=...``, ``window=...``)."""
        unknown = sorted(set(overrides) - {"radius", "heading_deg", "window", "tolerance_radius", "tolerance_deg"})
        if unknown:
            raise ValueError(f"unknown GroundTruthRule field(s) {unknown}; allowed: radius, heading_deg, window, "
                             "tolerance_radius, tolerance_deg")
        fields = dict(radius=config.gt_radius, heading_deg=STRICT_HEADING_DEG, window=config.gt_window,
                      tolerance_radius=config.gt_tolerance_radius, tolerance_deg=config.gt_tolerance_deg)
        fields.update({k: v for k, v in overrides.items() if v is not None})
        return cls(**fields)

    def describe(self) -> str:
        """The strict rule in words, with the settings' names (for messages)."""
        return (f"pairs of cameras closer than gt_radius={self.radius:g} m, looking within "
                f"gt_heading_deg={self.heading_deg:g} degrees of one direction, more than gt_window={self.window} "
                f"images apart (world.groundtruth.pose_pairs)")

    def pairs(self, positions: np.ndarray, headings: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``(strict, tolerant)`` pairs of the cameras at ``positions`` looking along ``headings``."""
        assert self.tolerance_radius is not None and self.tolerance_deg is not None  # set by __post_init__
        strict = pose_pairs(positions, headings, self.radius, max_heading_deg=self.heading_deg, window=self.window)
        tolerant = pose_pairs(positions, headings, self.tolerance_radius, max_heading_deg=self.tolerance_deg,
                              window=self.window)
        return strict, tolerant
