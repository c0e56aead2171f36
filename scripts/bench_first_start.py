"""First start: mppi_controller's rate over its first seconds after activation, loading its compiled kernels
from numba's cache (what scripts/setup leaves: ``lrm_nav.study.warm_kernels``), beside the reference run, a
cold start (an empty NUMBA_CACHE_DIR: every kernel compiled inside the node's first callbacks).

q500m_base (fake chair) and the localizer (dead reckoning) run as processes; this process publishes the
fused map (open ground) around the chair's pose and a goal 8 m ahead; mppi_controller is asked for
``--rate`` Hz and started unconfigured (``autostart: false``), as a lifecycle manager starts it: configured,
then, once DDS has matched its subscriptions with this process's publishers, activated. Printed: the
first command's delay and /cmd_vel_nav's rate in each half second after the activate request, and the
first half second from which it stays within 10% of the asked rate. Target: within 2 s.
Run through scripts/bench_first_start (sets up .venv and the ROS environment).
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np

BIN = 0.5  # s
SECONDS = 6.0  # after activation
FIRST_WAIT = 120.0  # s: the longest wait for a first command


def first_start(rate: float, cache_dir: str | None, scratch: Path) -> tuple[list, float]:
    """(commands per second in each BIN after activation, seconds from activation to the kernels' first
    command) of one mppi_controller start; ``cache_dir``: an empty NUMBA_CACHE_DIR (a cold start), or None
    (the package's cache)."""
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped, Twist
    from nav_msgs.msg import OccupancyGrid
    from std_msgs.msg import String

    from lrm_nav.core.grid import GridGeometry
    from lrm_nav.io.grid_msg import msg_from_grid
    from lrm_nav.io.ros import LIVE_QOS
    from lrm_nav.io.spin import BackgroundNode
    from lrm_nav.orchestration.lifecycle_manager import LifecycleManager
    from lrm_nav.orchestration.process import NodeProcess, wait_for

    harness = BackgroundNode("bench_first_start")
    node = harness.node
    arrivals, poses, statuses = [], [], []
    node.create_subscription(Twist, "/cmd_vel_nav", lambda m: arrivals.append(time.time()), LIVE_QOS)
    node.create_subscription(PoseWithCovarianceStamped, "/lrm/pose", poses.append, 10)
    node.create_subscription(String, "/lrm/mission/status", lambda m: statuses.append(json.loads(m.data)), LIVE_QOS)
    fused = node.create_publisher(OccupancyGrid, "/lrm/risk/fused", LIVE_QOS)
    goals = node.create_publisher(PoseStamped, "/goal_pose", 10)

    def publish_map():
        if poses:
            p = poses[-1].pose.pose.position
            window = GridGeometry.rolling_window(p.x, p.y, 10.0, 0.3)
            fused.publish(msg_from_grid(np.zeros(window.shape, np.float32), window, "map"))
        if not any(s.get("state") in ("active", "stalled", "reached") for s in statuses):
            goal = PoseStamped()
            goal.header.frame_id = "map"
            goal.pose.position.x, goal.pose.orientation.w = 8.0, 1.0
            goals.publish(goal)

    node.create_timer(0.1, publish_map)
    env = {"NUMBA_CACHE_DIR": cache_dir} if cache_dir else None
    procs = [NodeProcess("q500m_base", params={"backend": "fake"}, log_path=scratch / "base.log"),
             NodeProcess("localizer", params={"registration": False, "initial_pose": [0.0, 0.0, 0.0]},
                         log_path=scratch / "localizer.log")]
    controller = NodeProcess("mppi_controller", params={"rate": float(rate), "autostart": False}, env=env,
                             log_path=scratch / "mppi_controller.log")
    manager = LifecycleManager(harness, [controller], lambda text: None)
    try:
        for proc in procs:
            proc.start()
        wait_for(lambda: len(poses) > 3, 30.0)
        controller.start()
        if manager.bring_to("mppi_controller", "inactive") is not None:
            raise RuntimeError(f"mppi_controller did not configure:\n{controller.log()}")
        wait_for(lambda: fused.get_subscription_count() > 0 and goals.get_subscription_count() > 0, 30.0)
        time.sleep(1.0)  # and its pose and odometry subscriptions matched with the localiser's and the base's
        activated = time.time()
        if not manager.transition("mppi_controller", "activate"):
            raise RuntimeError(f"mppi_controller did not activate:\n{controller.log()}")
        # The rate's bins, and the first command however late (a cold start compiles for tens of seconds).
        wait_for(lambda: any(t >= activated for t in arrivals), FIRST_WAIT)
        time.sleep(max(0.0, activated + SECONDS + 1.0 - time.time()))
    finally:
        controller.stop()
        for proc in procs:
            proc.stop()
        harness.close()
    t = np.asarray(arrivals) - activated
    counts = np.histogram(t, bins=np.arange(0.0, SECONDS + 1e-9, BIN))[0]
    first = float(t[t >= 0.0].min()) if np.any(t >= 0.0) else float("nan")
    return [c / BIN for c in counts], first


def at_rate_from(rates: list, asked: float) -> float | None:
    """The start of the first BIN from which every BIN is within 10% of ``asked``."""
    for i in range(len(rates)):
        if all(r >= 0.9 * asked for r in rates[i:]):
            return i * BIN
    return None


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=100.0, help="mppi_controller's rate (default 100 Hz)")
    args = parser.parse_args(argv)
    print(f"mppi_controller asked for {args.rate:g} Hz: /cmd_vel_nav per second in each {BIN} s after activation")
    runs = {}
    with tempfile.TemporaryDirectory() as scratch:
        for label, cold in (("cached (after scripts/setup)", False), ("cold (empty NUMBA_CACHE_DIR)", True)):
            folder = Path(scratch) / label.split()[0]
            folder.mkdir()
            cache = str(folder / "numba_cache") if cold else None
            runs[label] = first_start(args.rate, cache, folder)
    for label, (rates, first) in runs.items():
        settled = at_rate_from(rates, args.rate)
        verdict = "never" if settled is None else f"from {settled:.1f} s"
        said = f"{first:6.2f} s" if np.isfinite(first) else f"none in {FIRST_WAIT:.0f} s"
        print(f"  {label:30s} first command {said} after activation; at rate {verdict}   target <= 2 s "
              f"({'met' if settled is not None and settled <= 2.0 else 'MISSED'})")
        print("    " + " ".join(f"{r:5.0f}" for r in rates))
    (warm_first, cold_first) = (runs[k][1] for k in runs)
    if np.isfinite(cold_first) and np.isfinite(warm_first):
        print(f"  the cold start's first command came x{cold_first / max(warm_first, 1e-3):.0f} later")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
