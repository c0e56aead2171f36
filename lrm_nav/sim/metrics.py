"""Ground-truth measures of a drive: clearance from the chair's outline to structures and people."""

from __future__ import annotations

import math

import numpy as np

from lrm_nav.core.mppi.costmap import footprint_outline
from lrm_nav.core.q500m import Footprint


def outline_points(pose, footprint: Footprint = Footprint.q500m(), spacing: float = 0.05) -> np.ndarray:
    """Points every ``spacing`` m along the chair's (unpadded) outline at ``pose`` (x, y, yaw)."""
    local = footprint_outline(footprint, spacing)
    c, s = math.cos(pose[2]), math.sin(pose[2])
    return np.stack([pose[0] + c * local[:, 0] - s * local[:, 1], pose[1] + s * local[:, 0] + c * local[:, 1]],
                    axis=1)


def clearance(pose, boxes, people, person_radius: float, footprint: Footprint = Footprint.q500m()) -> float:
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
