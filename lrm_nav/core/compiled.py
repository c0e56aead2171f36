"""The decorator for the core's few compiled loops (numba).

Numpy runs one call per operation over a whole array; where a hot path needs a loop over time steps (a
rate limit, a rollout) or several gathers per element (footprint circles), a cycle became ~150 numpy
calls whose overhead outweighed their arithmetic. Those loops are compiled instead, still over whole
batches (never a Python loop per sample). Compiled once per machine and cached beside the module (or in
the user's cache when the install is read-only).
"""

from __future__ import annotations

import numba

jit = numba.njit(cache=True, nogil=True)
