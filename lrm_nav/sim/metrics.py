"""Ground-truth measures of a drive: clearance from the chair's outline to structures and people."""

from __future__ import annotations

import numpy as np

from lrm_nav.core.q500m import Footprint


def outline_points(pose, footprint: Footprint = Footprint(), spacing: float = 0.05) -> np.ndarray:
    """Points every ``spacing`` m along the chair's (unpadded) outline at ``pose`` (x, y, yaw)."""
    corners = footprint.corners(*pose)
    pts = []
    for a, b in zip(corners, np.roll(corners, -1, axis=0)):
        n = max(2, int(np.ceil(np.hypot(*(b - a)) / spacing)))
        t = np.linspace(0.0, 1.0, n, endpoint=False)[:, None]
        pts.append(a + t * (b - a))
    return np.vstack(pts)


def clearance(pose, boxes, people, person_radius: float, footprint: Footprint = Footprint()) -> float:
    """Least distance (m) from the chair's outline to any wall box (xmin, xmax, ymin, ymax) or person
    (a circle); 0 when touching or overlapping."""
    pts = outline_points(pose, footprint)
    best = np.inf
    if len(boxes):
        b = np.asarray(boxes, dtype=np.float64)
        dx = np.maximum(np.maximum(b[None, :, 0] - pts[:, None, 0], pts[:, None, 0] - b[None, :, 1]), 0.0)
        dy = np.maximum(np.maximum(b[None, :, 2] - pts[:, None, 1], pts[:, None, 1] - b[None, :, 3]), 0.0)
        best = min(best, float(np.hypot(dx, dy).min()))
    if len(people):
        p = np.asarray(people, dtype=np.float64).reshape(-1, 2)
        d = np.hypot(pts[:, None, 0] - p[None, :, 0], pts[:, None, 1] - p[None, :, 1]) - person_radius
        best = min(best, float(d.min()))
    return max(0.0, best)
