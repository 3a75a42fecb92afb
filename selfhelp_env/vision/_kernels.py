"""Numba kernels of the vision stage."""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True)
def nearest_from_dots(dots: np.ndarray, c_norms: np.ndarray, x_norms: np.ndarray,
                      out_ids: np.ndarray, out_dist: np.ndarray) -> None:
    """Row-wise argmin of ``|c_j|^2 - 2 x_i . c_j`` given ``dots = x @ c.T`` (float32).

    Writes the nearest column (lowest index on ties) and the squared distance
    ``|x_i|^2 + |c_j|^2 - 2 x_i . c_j`` (clipped at 0) of every row.
    """
    n, k = dots.shape
    for i in range(n):
        best = np.inf
        bj = 0
        for j in range(k):
            v = c_norms[j] - 2.0 * dots[i, j]
            if v < best:
                best = v
                bj = j
        out_ids[i] = bj
        d = best + x_norms[i]
        out_dist[i] = d if d > 0.0 else 0.0
