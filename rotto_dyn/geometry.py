"""Plane geometry of soles: the signed distance of a point to a convex polygon."""

from __future__ import annotations

import numpy as np

Array = np.ndarray


def polygon_margin(polygon: Array, point: Array) -> float:
    """Signed distance [m] from ``point`` to the edges of a convex ``polygon`` (k x 2 or
    k x 3, only x, y used): the smallest distance to an edge's line, positive inside,
    negative outside (then a lower bound of the distance); ``-|point - p|`` for one point."""
    P = np.asarray(polygon, float)[:, :2]
    c = np.asarray(point, float)[:2]
    if len(P) < 3:
        return -float(np.linalg.norm(c - P[0]))
    E = np.roll(P, -1, axis=0) - P
    area2 = float(np.sum(P[:, 0] * np.roll(P[:, 1], -1) - np.roll(P[:, 0], -1) * P[:, 1]))
    cross = E[:, 0] * (c[1] - P[:, 1]) - E[:, 1] * (c[0] - P[:, 0])
    return float(np.min(np.sign(area2) * cross / np.linalg.norm(E, axis=1)))
