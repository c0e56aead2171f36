"""A live window that follows the chair and remembers, per cell, a value and when it was last set.

Windows are snapped to the resolution lattice, so moving the window is an
exact shift by whole cells: what was seen stays on the same ground.
"""

from __future__ import annotations

import numpy as np

from lrm_nav.core.grid import GridGeometry


class RollingGrid:
    """Values (NaN unknown) and their times (s, -inf never) on a window of ``size`` m at ``resolution``."""

    def __init__(self, size: float, resolution: float):
        self.size = size
        self.resolution = resolution
        self.geometry: GridGeometry | None = None
        self.value: np.ndarray | None = None
        self.stamp: np.ndarray | None = None

    def recentre(self, x: float, y: float) -> GridGeometry:
        """Move the window to be centred on (x, y), keeping what lies in both the old and new window."""
        new = GridGeometry.rolling_window(x, y, self.size, self.resolution)
        if new == self.geometry:  # still on the same cells (the window moves in whole cells)
            return new
        value = np.full(new.shape, np.nan, dtype=np.float32)
        stamp = np.full(new.shape, -np.inf)
        if self.geometry is not None:
            dc = int(round((new.origin_x - self.geometry.origin_x) / self.resolution))
            dr = int(round((new.origin_y - self.geometry.origin_y) / self.resolution))
            h, w = new.shape
            # Overlap in old-window indices: rows dr..dr+h, cols dc..dc+w.
            r0, r1 = max(dr, 0), min(dr + h, h)
            c0, c1 = max(dc, 0), min(dc + w, w)
            if r0 < r1 and c0 < c1:
                value[r0 - dr : r1 - dr, c0 - dc : c1 - dc] = self.value[r0:r1, c0:c1]
                stamp[r0 - dr : r1 - dr, c0 - dc : c1 - dc] = self.stamp[r0:r1, c0:c1]
        self.geometry, self.value, self.stamp = new, value, stamp
        return new

    def set(self, mask: np.ndarray, values, now: float) -> None:
        """Cells where ``mask`` is true take ``values`` (array or scalar) at time ``now``."""
        self.value[mask] = values if np.isscalar(values) else np.asarray(values)[mask]
        self.stamp[mask] = now

    def recent(self, now: float, max_age: float) -> np.ndarray:
        """The values set within ``max_age`` seconds of ``now``; NaN elsewhere (forgotten or never seen)."""
        return np.where(now - self.stamp <= max_age, self.value, np.nan).astype(np.float32)
