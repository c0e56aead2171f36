"""A short history of the chair's pose, to find where it was when an image was taken."""

from __future__ import annotations

from bisect import bisect_left
from collections import deque


class PoseHistory:
    """(time s, pose) pairs in arrival order, the last ``keep_seconds`` of them, and at most ``max_poses``
    (a bound by count too: odometry whose stamps do not advance would otherwise never age out)."""

    def __init__(self, keep_seconds: float, max_poses: int = 2000):
        self.keep_seconds = keep_seconds
        self._times: deque = deque(maxlen=max_poses)
        self._poses: deque = deque(maxlen=max_poses)

    def add(self, t: float, pose) -> None:
        if self._times and t < self._times[-1]:
            # Time went backwards (a replayed bag looped): start again.
            self._times.clear()
            self._poses.clear()
        self._times.append(t)
        self._poses.append(pose)
        while self._times and self._times[0] < t - self.keep_seconds:
            self._times.popleft()
            self._poses.popleft()

    def latest(self):
        """(time, pose) of the newest pose, or None."""
        return (self._times[-1], self._poses[-1]) if self._times else None

    def at(self, t: float, tolerance: float):
        """The pose nearest in time to ``t`` if within ``tolerance`` seconds, else None."""
        if not self._times:
            return None
        times = list(self._times)
        i = bisect_left(times, t)
        best = min((j for j in (i - 1, i) if 0 <= j < len(times)), key=lambda j: abs(times[j] - t))
        return self._poses[best] if abs(times[best] - t) <= tolerance else None
