"""The unicycle motion model (v, w) and its control limits, for a whole batch of sequences at once.

Arrays are time-major, (h, k): step t of every sample is contiguous. The two loops that must run in time
order (the rate limit, the pose integration) are compiled and run across all k samples at each step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from lrm_nav.core.compiled import jit


@jit
def _perturb(noise, sigma, nominal, out):
    # out = nominal + sigma * noise, column 0 the nominal itself, column 1 zero (braking to a stop).
    h, k = noise.shape
    for t in range(h):
        for j in range(k):
            out[t, j] = nominal[t] + sigma * noise[t, j]
        out[t, 0] = nominal[t]
        out[t, 1] = 0.0


def perturbed(noise: np.ndarray, sigma: float, nominal: np.ndarray) -> np.ndarray:
    """(h, k) control samples: ``nominal`` (h,) plus ``sigma`` times ``noise`` (h, k) of standard normals;
    sample 0 is the nominal sequence unchanged and sample 1 all zeros (a stop)."""
    out = np.empty(noise.shape, dtype=np.float32)
    _perturb(noise, np.float32(sigma), np.ascontiguousarray(nominal, dtype=np.float32), out)
    return out


@jit
def _rate_limit(u, start, low, high, max_step):
    h, k = u.shape
    raw_before = np.full(k, start, dtype=u.dtype)
    level = np.full(k, start, dtype=u.dtype)
    for t in range(h):  # step by step, each across all k samples (contiguous)
        for j in range(k):
            raw = u[t, j]
            level[j] += min(max(raw - raw_before[j], -max_step), max_step)
            raw_before[j] = raw
            u[t, j] = min(max(level[j], low), high)


def rate_limit(u: np.ndarray, start: float, low: float, high: float, max_step: float) -> np.ndarray:
    """``u`` (h, k) made feasible in place and returned: its step-to-step changes (the first from
    ``start``) clipped to ``max_step`` and summed, then every value clipped into [low, high]. Clipping is
    1-Lipschitz, so the box clip keeps the rate limit. Summing clipped changes of the noisy sequence lets
    the speed wander over its whole range within a horizon, which a limit that tracks each noisy value
    does not (the chair then never explores crossing a costly band)."""
    _rate_limit(u, np.float32(start), np.float32(low), np.float32(high), np.float32(max_step))
    return u


@jit
def _integrate_yaw(yaw0, w, dt, yaw):
    h, k = w.shape
    for t in range(h):
        for j in range(k):
            yaw[t, j] = (yaw0 if t == 0 else yaw[t - 1, j]) + w[t, j] * dt


@jit
def _integrate_position(x0, y0, cos0, sin0, v, cos, sin, dt, x, y):
    h, k = v.shape
    for t in range(h):
        for j in range(k):
            step = v[t, j] * dt
            if t == 0:
                x[t, j] = x0 + step * cos0
                y[t, j] = y0 + step * sin0
            else:
                x[t, j] = x[t - 1, j] + step * cos[t - 1, j]
                y[t, j] = y[t - 1, j] + step * sin[t - 1, j]


@dataclass
class Rollout:
    """Poses after steps 1..h of every sequence, each (h, k), with the heading's cosine and sine (the
    footprint reads them too)."""

    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray
    cos: np.ndarray
    sin: np.ndarray

    def column(self, j: int) -> "Rollout":
        return Rollout(*(np.ascontiguousarray(a[:, j : j + 1]) for a in (self.x, self.y, self.yaw, self.cos,
                                                                          self.sin)))


def rollout(state, v: np.ndarray, w: np.ndarray, dt: float) -> Rollout:
    """Poses after steps 1..h of every sequence from ``state`` (x, y, yaw); ``v``, ``w`` (h, k): speed (m/s)
    and yaw rate (rad/s). Each step turns and moves with the heading it starts with (explicit Euler)."""
    x0, y0, yaw0 = (np.float32(s) for s in state)
    dt = np.float32(dt)
    v = np.ascontiguousarray(v, dtype=np.float32)
    w = np.ascontiguousarray(w, dtype=np.float32)
    yaw = np.empty_like(w)
    _integrate_yaw(yaw0, w, dt, yaw)
    cos, sin = np.cos(yaw), np.sin(yaw)  # numpy's vectorised trigonometry beats a compiled scalar loop
    x, y = np.empty_like(v), np.empty_like(v)
    _integrate_position(x0, y0, np.float32(np.cos(yaw0)), np.float32(np.sin(yaw0)), v, cos, sin, dt, x, y)
    return Rollout(x, y, yaw, cos, sin)
