"""Benchmark of one MPPI cycle with the footprint, ours beside pytorch_mppi solving the same problem.

One process, one core (OMP_NUM_THREADS=1, torch.set_num_threads(1)). The problem: the chair 1 m into a
34 x 34 fused window with a lethal post and a risk-50 band ahead, heading for a target 3 m on. The cost
is the same for both: the fused risk read over the footprint's three circles from the same table, a
collision penalty where a circle touches a lethal cell (ours never picks such a rollout; pytorch_mppi
takes a large constant), and the terminal distance and heading terms with the paper's weights.
"""

from __future__ import annotations

import argparse
import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from lrm_nav.tools.benchmark import median_ms  # noqa: E402
from lrm_nav.core.grid import GridGeometry  # noqa: E402
from lrm_nav.core.mppi.costmap import IN_CLEARANCE, FootprintCostMap  # noqa: E402
from lrm_nav.core.mppi.critics import CriticsSettings  # noqa: E402
from lrm_nav.core.mppi.optimizer import MPPIOptimizer, MPPISettings  # noqa: E402
from lrm_nav.core.mppi.controller import ControllerSettings  # noqa: E402

STATE = (1.0, 0.2, 0.1)
TARGET = (4.0, 0.0)
CASES = ((1000, 40, 2.0), (2000, 56, 6.0))  # samples, horizon, target ms


def problem() -> FootprintCostMap:
    window = GridGeometry.rolling_window(1.0, 0.0, 10.0, 0.3)
    x, y = window.cell_centers()
    mu = np.zeros(window.shape, np.float32)
    mu[(np.abs(x - 2.6) < 0.3) & (np.abs(y - 0.2) < 0.3)] = 1.0  # a post
    mu[(x > 3.2) & (x < 3.8)] = 0.5  # a band of 5-8 degree slope
    return FootprintCostMap(mu, window, ControllerSettings().footprint_model())


# The paper's three terms only (risk, terminal distance, heading), as the reference solves.
PAPER_CRITICS = CriticsSettings(critics=("risk", "terminal", "heading"))


def ours(costmap, samples, horizon, noise_bank):
    opt = MPPIOptimizer(MPPISettings(samples=samples, horizon=horizon, noise_bank=noise_bank), PAPER_CRITICS)
    return lambda: opt.optimize(STATE, (0.3, 0.0), costmap, TARGET)


def reference(costmap, samples, horizon):
    import torch
    from pytorch_mppi import MPPI

    torch.set_num_threads(1)
    s = MPPISettings(samples=samples, horizon=horizon)
    weights = PAPER_CRITICS
    table = torch.from_numpy(costmap.table)
    offsets = torch.from_numpy(costmap.offsets)
    inv = 1.0 / costmap.fine_resolution

    def dynamics(state, u):
        x, y, yaw = state[:, 0], state[:, 1], state[:, 2]
        v = u[:, 0].clamp(s.v_min, s.v_max)
        w = u[:, 1].clamp(-s.w_max, s.w_max)
        return torch.stack([x + v * torch.cos(yaw) * s.dt, y + v * torch.sin(yaw) * s.dt, yaw + w * s.dt], dim=1)

    def footprint_cost(state, u):
        x, y, yaw = state[:, 0:1], state[:, 1:2], state[:, 2:3]
        px = x + offsets * torch.cos(yaw)
        py = y + offsets * torch.sin(yaw)
        col = ((px - costmap._x0) * inv).clamp(0, costmap._max_u).long()
        row = ((py - costmap._y0) * inv).clamp(0, costmap._max_v).long()
        value = table[row * costmap._stride + col].max(dim=1).values
        return torch.where(value >= float(IN_CLEARANCE), torch.full_like(value, 1e6), value * weights.risk.weight)

    def terminal(states, actions):
        last = states[..., -1, :]
        dx, dy = TARGET[0] - last[..., 0], TARGET[1] - last[..., 1]
        error = torch.remainder(torch.atan2(dy, dx) - last[..., 2] + torch.pi, 2 * torch.pi) - torch.pi
        return weights.terminal.weight * torch.hypot(dx, dy) + weights.heading.weight * error ** 2

    mppi = MPPI(dynamics, footprint_cost, 3, torch.diag(torch.tensor([s.sigma_v ** 2, s.sigma_w ** 2])),
                num_samples=samples, horizon=horizon, lambda_=s.temperature, terminal_state_cost=terminal,
                u_min=torch.tensor([s.v_min, -s.w_max]), u_max=torch.tensor([s.v_max, s.w_max]))
    state = torch.tensor(STATE)
    return lambda: mppi.command(state)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args(argv)
    costmap = problem()
    print(f"one MPPI cycle with the footprint, one core; median of {args.repeats}")
    for samples, horizon, target in CASES:
        t_bank = median_ms(ours(costmap, samples, horizon, 16384), args.repeats)
        t_fresh = median_ms(ours(costmap, samples, horizon, 0), args.repeats)
        t_ref = median_ms(reference(costmap, samples, horizon), max(5, args.repeats // 5))
        print(f"K={samples:4d} H={horizon:2d}: ours {t_bank:6.2f} ms (noise bank), {t_fresh:6.2f} ms (fresh noise)"
              f"   target <= {target:g} ms ({'met' if t_bank <= target else 'MISSED'})   pytorch_mppi {t_ref:7.2f} ms"
              f"   ratio x{t_ref / t_bank:.1f} (target >= 3: {'met' if t_ref / t_bank >= 3 else 'MISSED'})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
