"""Benchmark of the safety monitor and the who-may-drive check.

- The monitor's work per 640 x 480 depth frame (back-projection, band, pooling) beside the dynamic layer's
  add_frame on the same frame (the same back-projection plus its grid work): the reference run.
- One command check (zones, approach along the command) with that frame's points, beside the 100 ms control
  period it must fit in many times over.
- The who-may-drive check (``get_publishers_info_by_topic`` on /cmd_vel with three publishers) beside one
  tick of the base's 50 Hz loop it runs between (the fake chair's step and its /odom message).
- Over DDS (``--dds N``): q500m_base (fake) and safety_monitor as processes, the chair driven at 0.4 m/s
  through the monitor; the time from an emergency stop, and from a stranger appearing on /cmd_vel and on
  /cmd_vel_nav, to the first zero /cmd_vel and to the chair at rest, N times each.
Run through scripts/bench_safety (sets up .venv and the ROS environment).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from lrm_nav.tools.benchmark import median_ms
from lrm_nav.core.camera import Intrinsics
from lrm_nav.core.grid import WindowSettings
from lrm_nav.core.layers.dynamic import DynamicMapper, DynamicSettings
from lrm_nav.core.camera import rig_cameras
from lrm_nav.core.safety import SafetyMonitor
from lrm_nav.io.config import load_settings
from lrm_nav.core.stack import SafetyMonitorSettings
from lrm_nav.io.who_drives import RECHECK


def scene_depth(intrinsics: Intrinsics) -> np.ndarray:
    """A 640 x 480 frame of floor with a person-sized box 1.5 m ahead and a wall at 5 m (metres)."""
    depth = np.full((intrinsics.height, intrinsics.width), 5.0, np.float32)
    depth[intrinsics.height // 2:, :] = np.linspace(5.0, 0.9, intrinsics.height - intrinsics.height // 2)[:, None]
    depth[150:420, 260:380] = 1.5
    depth[::37, ::41] = np.nan  # no-return speckle
    return depth


def bench_frames(repeats: int) -> tuple:
    settings = load_settings(SafetyMonitorSettings, "safety_monitor").safety
    monitor = SafetyMonitor(settings)
    intrinsics = Intrinsics.from_fov(640, 480, math.radians(90.0))
    depth = scene_depth(intrinsics)
    ns = settings.rig.cameras[0]
    ours = median_ms(lambda: monitor.add_depth(ns, depth, intrinsics, 0.0, (0.0, 0.0, 0.0)), repeats)
    camera = rig_cameras(settings.rig)[ns]
    mapper = DynamicMapper(WindowSettings(), DynamicSettings())
    from lrm_nav.core.camera import Pose3

    reference = median_ms(lambda: mapper.add_frame(camera, depth, intrinsics, Pose3.planar(0.0, 0.0, 0.0), 0.0),
                          repeats)
    points = len(monitor.scans[ns].xy)
    print(f"monitor: one 640x480 depth frame      median {ours:7.2f} ms   dynamic_layer add_frame on it "
          f"{reference:7.2f} ms   ratio x{ours / reference:.2f}   ({points} pooled obstacle points)")
    for other in settings.rig.cameras[1:]:
        monitor.add_depth(other, depth, intrinsics, 0.0, (0.0, 0.0, 0.0))
    monitor.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0)
    check = median_ms(lambda: monitor.check(0.6, 0.2, 0.0), repeats * 5)
    verdict = monitor.check(0.6, 0.2, 0.0)
    print(f"monitor: one command check ({len(settings.rig.cameras)} cameras) median {check:7.3f} ms   control "
          f"period 100 ms   share {check / 100.0:.1%}   (verdict {verdict.state.value}, scale {verdict.scale:.2f})")
    return ours, check


def bench_who_drives(repeats: int) -> None:
    import rclpy
    from geometry_msgs.msg import Twist

    from lrm_nav.io.pose_msg import odometry_msg
    from lrm_nav.io.ros import LIVE_QOS
    from lrm_nav.sim.fake_base import FakeBackend

    rclpy.init()
    try:
        base = rclpy.create_node("bench_base")
        others = [rclpy.create_node(name) for name in ("safety_monitor", "teleop_a", "teleop_b")]
        for node in others:
            node.create_publisher(Twist, "/cmd_vel", LIVE_QOS)
        odom_pub = base.create_publisher(type(odometry_msg(base.get_clock().now().to_msg(), "map", "base_link",
                                                           (0, 0, 0), (0, 0, 0, 1), 0, 0)), "/odom", LIVE_QOS)
        import time

        deadline = time.monotonic() + 5.0
        while len(base.get_publishers_info_by_topic("/cmd_vel")) < 3 and time.monotonic() < deadline:
            time.sleep(0.05)
        found = len(base.get_publishers_info_by_topic("/cmd_vel"))
        check = median_ms(lambda: base.get_publishers_info_by_topic("/cmd_vel"), repeats * 20)
        backend = FakeBackend("", (0.0, 0.0, 0.0), 250.0)

        def tick():
            backend.drive(0.5, 0.0, 0.02)
            x, y, yaw, v, w, z, q = backend.state()
            odom_pub.publish(odometry_msg(base.get_clock().now().to_msg(), "map", "base_link", (x, y, z), q, v, w))

        loop = median_ms(tick, repeats * 20)
        # The check runs on each new match and every RECHECK s, the loop every 20 ms.
        period_ms = RECHECK * 1e3
        share = (check / period_ms) / (loop / 20.0)
        print(f"who drives: graph query ({found} publishers) median {check:7.3f} ms every {period_ms:.0f} ms   "
              f"base tick {loop:7.3f} ms every 20 ms   the check adds {share:.1%} to the base's work, "
              f"{check / period_ms:.2%} of a core")
    finally:
        rclpy.shutdown()


def bench_stops(trials: int) -> None:
    """Stop times over DDS, each ``trials`` times (see the module's text)."""
    import os
    import statistics
    import time

    import rclpy
    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger

    from lrm_nav.core.camera import Intrinsics
    from lrm_nav.io.image_msg import camera_info_msg, image_msg
    from lrm_nav.io.ros import LIVE_QOS
    from lrm_nav.io.spin import BackgroundNode
    from lrm_nav.orchestration.process import NodeProcess, wait_for

    domain = int(os.environ.get("ROS_DOMAIN_ID", "1"))
    harness = BackgroundNode("lrm_bench_harness", domain_id=domain)
    node = harness.node
    intrinsics = Intrinsics.from_fov(32, 24, math.radians(90.0))
    odom, out = [], []
    node.create_subscription(Odometry, "/odom", odom.append, 10)
    node.create_subscription(Twist, "/cmd_vel", lambda m: out.append((time.monotonic(), m)), LIVE_QOS)
    from lrm_nav.io.camera_inputs import IMAGE_RELIABLE_QOS
    from sensor_msgs.msg import CameraInfo, Image

    depth_pub = node.create_publisher(Image, "/camera/depth/image_raw", IMAGE_RELIABLE_QOS)
    info_pub = node.create_publisher(CameraInfo, "/camera/color/camera_info", IMAGE_RELIABLE_QOS)
    frame = np.full((24, 32), 6000, np.uint16)  # something 6 m ahead: nothing in any zone

    def camera():
        stamp = node.get_clock().now().to_msg()
        info_pub.publish(camera_info_msg(intrinsics, "camera_color_optical_frame", stamp))
        depth_pub.publish(image_msg(frame, "16UC1", stamp=stamp))

    cmd = Twist()
    cmd.linear.x = 0.4
    nav = node.create_publisher(Twist, "/cmd_vel_nav", LIVE_QOS)
    estop = node.create_publisher(Bool, "/lrm/estop", 10)
    harness.every(0.066, camera)
    harness.every(0.05, lambda: nav.publish(cmd))
    env = {"ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    procs = [NodeProcess("q500m_base", params={"backend": "fake"}, env=env).start(),
             NodeProcess("safety_monitor", env=env, params={
                 "cameras": ["camera"], "camera.xyz": [0.3, 0.0, 0.6], "camera.rpy": [0.0, 0.0, 0.0],
                 "allowed_cmd_publishers": ["lrm_bench_harness"]}).start()]
    reset = node.create_client(Trigger, "/lrm/estop/reset")

    def speed():
        return odom[-1].twist.twist.linear.x if odom else 0.0

    def first_zero(since):
        zeros = [t for t, m in out if t > since and m.linear.x == 0.0 and m.angular.z == 0.0]
        return min(zeros) if zeros else None

    results = {"emergency stop": [], "stranger on /cmd_vel": [], "stranger on /cmd_vel_nav": []}
    try:
        for _ in range(trials):
            for what in results:
                assert wait_for(lambda: speed() > 0.38, 30.0), "the chair never drove"
                t0 = time.monotonic()
                if what == "emergency stop":
                    estop.publish(Bool(data=True))
                else:
                    rogue = rclpy.create_node("teleop_rogue", context=harness.context)
                    pub = rogue.create_publisher(Twist, what.split()[-1], LIVE_QOS)
                    slow = Twist()
                    slow.linear.x = 0.3
                    timer = harness.every(0.05, lambda: pub.publish(slow))
                wait_for(lambda: abs(speed()) < 0.005, 5.0, interval=0.005)
                at_rest = time.monotonic() - t0
                zero = first_zero(t0)
                results[what].append((None if zero is None else zero - t0, at_rest))
                if what == "emergency stop":
                    estop.publish(Bool(data=False))
                    time.sleep(0.2)
                    future = reset.call_async(Trigger.Request())
                    wait_for(future.done, 5.0)
                else:
                    timer.cancel()
                    rogue.destroy_node()
        for what, values in results.items():
            zeros = [z for z, _ in values if z is not None]
            rests = [r for _, r in values]
            zero_text = f"{statistics.median(zeros):.3f} s" if zeros else "none (the base brakes by itself)"
            print(f"stop from 0.4 m/s, {what:<26} first zero /cmd_vel {zero_text:<12}  at rest median "
                  f"{statistics.median(rests):.3f} s, max {max(rests):.3f} s   target < 0.5 s "
                  f"({'met' if max(rests) < 0.5 else 'missed'})   n={len(values)}")
    finally:
        for proc in procs:
            proc.stop()
        harness.close()


def bench_latency(frames: int) -> None:
    """safety_monitor alone, fed 640 x 480 depth at 15 Hz, /odom and a 0.4 m/s /cmd_vel_nav by this process:
    the time from publishing a depth frame with an obstacle in the stop zone to the first zero /cmd_vel,
    ``frames`` times (each after the way is clear again)."""
    import os
    import statistics
    import threading
    import time

    from geometry_msgs.msg import Twist
    from nav_msgs.msg import Odometry
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import CameraInfo, Image

    from lrm_nav.io.camera_inputs import IMAGE_RELIABLE_QOS
    from lrm_nav.io.image_msg import camera_info_msg, image_msg
    from lrm_nav.io.ros import LIVE_QOS
    from lrm_nav.io.spin import BackgroundNode
    from lrm_nav.orchestration.process import NodeProcess, wait_for

    domain = int(os.environ.get("ROS_DOMAIN_ID", "1"))
    harness = BackgroundNode("lrm_bench_harness", domain_id=domain)
    node = harness.node
    intrinsics = Intrinsics.from_fov(640, 480, math.radians(90.0))
    clear = np.full((480, 640), 6000, np.uint16)
    blocked = np.full((480, 640), 350, np.uint16)  # 0.35 m from a level camera 0.3 m ahead: 0.1 m from the outline
    out = []
    lock = threading.Lock()
    node.create_subscription(Twist, "/cmd_vel", lambda m: out.append((time.monotonic(), m.linear.x)), LIVE_QOS)
    depth_pub = node.create_publisher(Image, "/camera/depth/image_raw", IMAGE_RELIABLE_QOS)
    info_pub = node.create_publisher(CameraInfo, "/camera/color/camera_info", IMAGE_RELIABLE_QOS)
    odom_pub = node.create_publisher(Odometry, "/odom", qos_profile_sensor_data)
    nav = node.create_publisher(Twist, "/cmd_vel_nav", LIVE_QOS)
    state = {"frame": clear}
    cmd = Twist()
    cmd.linear.x = 0.4
    messages = {key: image_msg(frame, "16UC1") for key, frame in (("clear", clear), ("blocked", blocked))}

    def frame():
        with lock:
            is_blocked = state["frame"] is blocked
            msg = messages["blocked" if is_blocked else "clear"]
        stamp = node.get_clock().now().to_msg()
        msg.header.stamp = stamp
        info_pub.publish(camera_info_msg(intrinsics, "camera_color_optical_frame", stamp))
        if is_blocked and state.get("sent") is None:
            state["sent"] = time.monotonic()  # the first frame with the obstacle goes out now
        depth_pub.publish(msg)

    def odom():
        msg = Odometry()
        msg.header.frame_id = "map"
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.pose.pose.orientation.w = 1.0
        odom_pub.publish(msg)
        nav.publish(cmd)

    harness.every(1.0 / 15.0, frame)
    harness.every(0.05, odom)
    env = {"ROS_DOMAIN_ID": str(domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    proc = NodeProcess("safety_monitor", env=env, params={
        "cameras": ["camera"], "camera.xyz": [0.3, 0.0, 0.6], "camera.rpy": [0.0, 0.0, 0.0],
        "allowed_cmd_publishers": ["lrm_bench_harness"]}).start()
    latencies = []
    try:
        for _ in range(frames):
            assert wait_for(lambda: out and out[-1][1] > 0.3, 30.0), "the monitor never passed the command"
            # The obstacle goes into the very next frame published: time from its publishing.
            n = len(out)
            with lock:
                state["sent"] = None
                state["frame"] = blocked
            wait_for(lambda: any(v == 0.0 for _, v in out[n:]), 5.0, interval=0.002)
            zero = next((t for t, v in out[n:] if v == 0.0), None)
            latencies.append(None if zero is None or state["sent"] is None else zero - state["sent"])
            with lock:
                state["frame"] = clear
        done = [x for x in latencies if x is not None]
        median = statistics.median(done) * 1e3
        print(f"obstacle in the stop zone -> zero /cmd_vel, 640x480 at 15 Hz: median {median:.0f} ms, worst "
              f"{max(done) * 1e3:.0f} ms over {len(done)} frames ({len(latencies) - len(done)} missed); target "
              f"< 100 ms ({'met' if max(done) < 0.1 else 'missed'}); a frame period is {1e3 / 15:.0f} ms")
    finally:
        proc.stop()
        harness.close()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--dds", type=int, default=5, help="stop-time trials over DDS (0: none)")
    parser.add_argument("--frames", type=int, default=200, help="obstacle frames for the latency (0: none)")
    args = parser.parse_args(argv)
    # This process publishes 640 x 480 depth frames: it needs the Fast DDS segment they fit in (lrm_nav.orchestration.dds),
    # set before its first participant.
    import os

    from lrm_nav.orchestration.dds import frame_publisher_env

    os.environ.update(frame_publisher_env(os.environ))
    bench_frames(args.repeats)
    bench_who_drives(args.repeats)
    if args.dds:
        bench_stops(args.dds)
    if args.frames:
        bench_latency(args.frames)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
