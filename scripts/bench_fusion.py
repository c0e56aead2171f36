"""Benchmark of the fusion: core time for 34x34 and 1000x1000 layers, and risk_fusion's latency over DDS.

Each number is printed beside its target and beside a reference run: the
same fusion written as a per-cell Python loop, the way it reads in the paper.
Run through scripts/bench_fusion (sets up .venv and the ROS environment).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from lrm_nav.tools.benchmark import median_ms
from lrm_nav.core.fused_map import FusionSettings, RiskFuser
from lrm_nav.core.fusion import NOISY_OR, FusionRule, fuse
from lrm_nav.core.grid import GridGeometry

LETHAL = [False, False, True, True]  # slope, terrain, static, dynamic


def loop_noisy_or(stack: np.ndarray) -> np.ndarray:
    """Reference: Noisy-OR with the lethal rule, one cell at a time."""
    n, rows, cols = stack.shape
    out = np.zeros((rows, cols))
    for r in range(rows):
        for c in range(cols):
            if stack[2, r, c] >= 100 or stack[3, r, c] >= 100:
                out[r, c] = 1.0
                continue
            safe = 1.0
            for i in range(n):
                value = stack[i, r, c]
                safe *= 1.0 - (0.0 if value != value else value / 100.0)
            out[r, c] = 1.0 - safe
    return out


def bench_core(size: int, repeats: int, target_ms: float) -> None:
    rng = np.random.default_rng(size)
    stack = rng.integers(0, 101, size=(4, size, size)).astype(np.float32)
    stack[rng.random(stack.shape) < 0.05] = np.nan
    ours = median_ms(lambda: fuse(stack, FusionRule(NOISY_OR), lethal_layers=LETHAL), repeats) / 1e3
    reference = median_ms(lambda: loop_noisy_or(stack), 1 if size > 100 else 5, warmup=size <= 100) / 1e3
    np.testing.assert_allclose(fuse(stack, FusionRule(NOISY_OR), lethal_layers=LETHAL), loop_noisy_or(stack), atol=1e-5)
    print(f"fuse 4 layers {size}x{size:<5}  median {ours * 1e3:8.3f} ms   target < {target_ms:g} ms "
          f"({'met' if ours * 1e3 < target_ms else 'MISSED'})   per-cell loop {reference * 1e3:9.1f} ms   "
          f"speed-up x{reference / ours:,.0f}")


def bench_window(repeats: int) -> None:
    """The node's whole cycle in the core: resample two big precomputed maps and two windows, then fuse."""
    fuser = RiskFuser(FusionSettings())
    big = GridGeometry.covering(-50, -50, 50, 50, 0.3)
    fine = GridGeometry.covering(-50, -50, 50, 50, 0.1)
    window = fuser.window(0.0, 0.0)
    fuser.update("slope", np.zeros(big.shape, np.float32), big, 0.0)
    fuser.update("static", np.zeros(fine.shape, np.float32), fine, 0.0)
    fuser.update("terrain", np.zeros(window.shape, np.float32), window, 0.0)
    fuser.update("dynamic", np.zeros(window.shape, np.float32), window, 0.0)
    t = median_ms(lambda: fuser.fuse_at(0.05, 0.05), repeats) / 1e3
    print(f"fused window cycle (resample 0.3 m + 0.1 m maps, two windows, fuse)  median {t * 1e3:.3f} ms")


def bench_node_latency(samples: int) -> None:
    """risk_fusion as a process: time from publishing a new live layer to receiving the fused map holding it."""
    from nav_msgs.msg import OccupancyGrid, Odometry

    from lrm_nav.io.grid_msg import msg_from_grid
    from lrm_nav.io.ros import LATCHED_QOS, LIVE_QOS
    from lrm_nav.io.spin import BackgroundNode
    from lrm_nav.orchestration.process import NodeProcess

    harness = BackgroundNode("bench_fusion")
    node = harness.node
    window = GridGeometry.rolling_window(0.0, 0.0, 10.0, 0.3)
    big = GridGeometry.covering(-50, -50, 50, 50, 0.3)
    pubs = {name: node.create_publisher(OccupancyGrid, f"/lrm/risk/{name}",
                                        LATCHED_QOS if name in ("slope", "static") else LIVE_QOS)
            for name in ("slope", "terrain", "static", "dynamic")}
    odom_pub = node.create_publisher(Odometry, "/odom", 10)
    pubs["slope"].publish(msg_from_grid(np.zeros(big.shape, np.float32), big, "map"))
    pubs["static"].publish(msg_from_grid(np.zeros(big.shape, np.float32), big, "map"))
    sent: dict[int, float] = {}
    latencies = []

    def on_fused(msg):
        marker = msg.data[0]
        if marker in sent:
            latencies.append(time.perf_counter() - sent.pop(marker))

    node.create_subscription(OccupancyGrid, "/lrm/risk/fused", on_fused, LIVE_QOS)
    proc = NodeProcess("risk_fusion", params={"rate": 10.0, "stale_timeout": 5.0}).start()
    odom = Odometry()
    odom.header.frame_id = "map"
    odom.pose.pose.orientation.w = 1.0
    empty = msg_from_grid(np.zeros(window.shape, np.float32), window, "map")
    try:
        deadline = time.monotonic() + 30.0
        marker = 0
        while len(latencies) < samples and time.monotonic() < deadline:
            odom_pub.publish(odom)
            pubs["dynamic"].publish(empty)
            # Terrain carries a marker (risk 1..60 in cell 0) that the fused map shows in cell 0.
            marker = marker % 60 + 1
            risk = np.zeros(window.shape, np.float32)
            risk[0, 0] = marker
            msg = msg_from_grid(risk, window, "map")
            time.sleep(0.2)  # slower than the rate, so each input may be published at once
            sent.clear()
            sent[marker] = time.perf_counter()
            pubs["terrain"].publish(msg)
    finally:
        proc.stop()
        harness.close()
    if not latencies:
        print("node latency: no fused map received (is risk_fusion installed?)")
        return
    ms = sorted(x * 1e3 for x in latencies)
    median = statistics.median(ms)
    print(f"risk_fusion latency, newest input -> fused publish received ({len(ms)} samples): "
          f"median {median:.2f} ms, p95 {ms[int(0.95 * (len(ms) - 1))]:.2f} ms   target < 5 ms "
          f"({'met' if median < 5 else 'MISSED'})   timer-only reference (half a 10 Hz period) 50 ms, "
          f"x{50.0 / median:.0f}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=50, help="latency samples (default 50)")
    parser.add_argument("--no-node", action="store_true", help="core timings only")
    args = parser.parse_args(argv)
    bench_core(34, 2000, 0.1)
    bench_core(1000, 20, 20.0)
    bench_window(500)
    if not args.no_node:
        bench_node_latency(args.samples)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
