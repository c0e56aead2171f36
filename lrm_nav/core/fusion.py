"""The four fusion rules of the paper, over a stack of risk layers on one grid.

Layers come in as a float array ``(n_layers, rows, cols)`` of risk 0..100 with
NaN for unknown; each is normalised to mu_i = R_i / 100. The fused result is
mu_fused in [0, 1]. Whatever the rule, a cell where an obstacle layer (static
or dynamic) is lethal stays 1.0: the rule combines risks, it never dilutes a
known obstacle.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from lrm_nav.core.grid import LETHAL
from lrm_nav.core.settings import setting

NOISY_OR = "noisy_or"
MAX = "max"
LOG_ODDS = "log_odds"
NONE = "none"
FUSION_METHODS = (NOISY_OR, MAX, LOG_ODDS, NONE)


def noisy_or(mu: np.ndarray) -> np.ndarray:
    """1 - prod_i (1 - mu_i): the probability that at least one independent hazard strikes."""
    # A loop over the few layers (not cells) with one scratch array: a third faster than np.prod on 1000x1000.
    safe = np.subtract(1.0, mu[0], dtype=mu.dtype)
    scratch = np.empty_like(safe)
    for layer in mu[1:]:
        np.subtract(1.0, layer, out=scratch)
        safe *= scratch
    return np.subtract(1.0, safe, out=safe)


def max_rule(mu: np.ndarray) -> np.ndarray:
    """max_i mu_i, the Nav2 layered-costmap default."""
    return np.max(mu, axis=0)


def log_odds(mu: np.ndarray, eps: float, prior: float) -> np.ndarray:
    """Bayesian evidence accumulation against a common prior p0 (the occupancy-grid update of Thrun, Burgard
    and Fox, Probabilistic Robotics, ch. 9): sigmoid(l0 + sum_i (logit(m_i) - l0)), l0 = logit(p0), each
    m_i = mu_i clamped to [p0, 1 - eps]. A layer at or below the prior adds no evidence, so one hazard
    alone comes out as itself, agreeing hazards reinforce each other, and all-safe cells are the prior."""
    if not (0.0 < eps < 0.5):
        raise ValueError(f"log_odds_eps must be in (0, 0.5), got {eps}")
    if not (0.0 < prior < 1.0 - eps):
        raise ValueError(f"log_odds_prior must be in (0, 1 - log_odds_eps), got {prior}")
    l0 = np.float32(math.log(prior) - math.log1p(-prior))
    clamped = np.clip(mu, np.float32(prior), np.float32(1.0 - eps))
    evidence = np.sum(np.log(clamped) - np.log1p(-clamped) - l0, axis=0) + l0
    return (1.0 / (1.0 + np.exp(-evidence))).astype(np.float32)


@dataclass(frozen=True)
class FusionRule:
    """Which rule combines the layers, and what it counts for a cell no layer has seen."""

    method: str = setting(NOISY_OR, "fusion rule: noisy_or (the paper's), max (Nav2's default), log_odds, none "
                                    "(risk-unaware baseline: obstacles only)", dynamic=True, choices=FUSION_METHODS)
    unknown_risk: float = setting(0.0, "risk counted for never-observed cells", "0..1", dynamic=True)
    log_odds_prior: float = setting(0.01, "log_odds: p0, the risk of a cell no layer has evidence about; a layer "
                                          "at or below it adds nothing", "0..1", dynamic=True)
    log_odds_eps: float = setting(0.001, "log_odds: each mu_i at most 1 - eps, so its logit stays finite", "0..1",
                                  dynamic=True)

    def validate(self) -> None:
        if self.method not in FUSION_METHODS:
            raise ValueError(f"unknown fusion method {self.method!r}; expected one of {', '.join(FUSION_METHODS)}")
        if not 0.0 <= self.unknown_risk <= 1.0:
            raise ValueError(f"unknown_risk must be in [0, 1], got {self.unknown_risk}")
        if not 0.0 < self.log_odds_eps < 0.5:
            raise ValueError(f"log_odds_eps must be in (0, 0.5), got {self.log_odds_eps}")
        if not 0.0 < self.log_odds_prior < 1.0 - self.log_odds_eps:
            raise ValueError(f"log_odds_prior must be in (0, 1 - log_odds_eps), got {self.log_odds_prior}")


def fuse(stack: np.ndarray, rule: FusionRule, lethal_layers=None) -> np.ndarray:
    """Fuse layers ``stack`` (n, rows, cols; risk 0..100, NaN unknown) into mu_fused (rows, cols) in [0, 1].

    ``lethal_layers`` marks (bool per layer) the obstacle layers whose lethal
    cells (100) stay 1.0 under every method, ``none`` included. Unknown cells
    count as ``rule.unknown_risk`` (0..1).
    """
    stack = np.asarray(stack, dtype=np.float32)
    if stack.ndim != 3:
        raise ValueError(f"expected a stack of layers (n, rows, cols), got shape {stack.shape}")
    rule.validate()
    n_layers, rows, cols = stack.shape
    lethal_layers = np.zeros(n_layers, bool) if lethal_layers is None else np.asarray(lethal_layers, dtype=bool)
    if lethal_layers.shape != (n_layers,):
        raise ValueError(f"lethal_layers needs one flag per layer ({n_layers}), got {lethal_layers.shape}")
    if n_layers == 0 or rule.method == NONE:
        fused = np.zeros((rows, cols), dtype=np.float32)
    else:
        mu = probabilities(stack, rule.unknown_risk)
        if rule.method == NOISY_OR:
            fused = noisy_or(mu)
        elif rule.method == MAX:
            fused = max_rule(mu)
        else:
            fused = log_odds(mu, rule.log_odds_eps, rule.log_odds_prior)
        np.clip(fused, 0.0, 1.0, out=fused)
    for i in np.flatnonzero(lethal_layers):
        np.copyto(fused, np.float32(1.0), where=stack[i] >= LETHAL)
    return fused


def probabilities(stack: np.ndarray, unknown_risk: float) -> np.ndarray:
    """mu_i = R_i / 100 as float32, unknown (NaN) cells set to ``unknown_risk``."""
    mu = np.multiply(stack, np.float32(0.01), dtype=np.float32)
    if unknown_risk == 0.0:
        # fmax drops NaN for the other operand: the fast path for the default.
        np.fmax(mu, np.float32(0.0), out=mu)
    else:
        np.copyto(mu, np.float32(unknown_risk), where=np.isnan(mu))
    return mu


def to_risk_percent(mu: np.ndarray) -> np.ndarray:
    """round(100 * mu) as int8 0..100 (halves round up), the fused map's cell values."""
    return np.floor(np.clip(mu, 0.0, 1.0) * 100.0 + 0.5).astype(np.int8)
