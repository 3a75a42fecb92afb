"""Loop-closure ground truth from camera poses (pure numpy/scipy).

:func:`pose_pairs` is the one rule: two route images show the same place when their cameras are
closer than a radius, look the same way (view directions within a heading tolerance, so the same
side of the street) and are more than ``window`` images apart in time (consecutive frames are not
loop closures). The simulator's strict ground truth uses it with ``WorldConfig.gt_radius`` and
45 degrees; the tolerant ground truth with ``WorldConfig.gt_tolerance_radius`` and
``WorldConfig.gt_tolerance_deg``, wide enough that the neighbouring frames of a true revisit count.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from selfhelp_env import _config

__all__ = ["pose_pairs"]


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
