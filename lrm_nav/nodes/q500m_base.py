"""``q500m_base``: the Q500M base driver. ``/cmd_vel`` in, ``/odom`` out, the envelope always enforced.

Every command is clamped to the envelope (speed, yaw rate) and rate-limited (acceleration); NaN or
infinite commands are ignored with a log line; with no command for ``cmd_timeout`` the chair brakes to a
stop. The ``fake`` backend is the pymunk-simulated chair; ``luci`` drives the real one.
"""

from __future__ import annotations

import math
import sys

from geometry_msgs.msg import Twist, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node

from lrm_nav.core.q500m import CommandGate
from lrm_nav.io.base_backends import (BackendError, FakeBackend, LuciBackend, declare_envelope,
                                      envelope_from_parameters)
from lrm_nav.io.ros import ERROR, LIVE_QOS, OK, WARN, NodeStartupError, StatusReporter, run_node

BACKENDS = ("fake", "luci")


class Q500MBaseNode(Node):
    def __init__(self):
        super().__init__("q500m_base")
        self.declare_parameter("backend", "fake")
        self.declare_parameter("initial_pose", [0.0, 0.0, 0.0],
                               ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE_ARRAY))
        self.declare_parameter("scenario", "")
        declare_envelope(self)
        self.declare_parameter("mass", 250.0)  # kg, chair and patient
        self.declare_parameter("cmd_timeout", 0.5)
        self.declare_parameter("odom_rate", 50.0)
        self.declare_parameter("world_frame", "map")
        self.declare_parameter("base_frame", "base_link")
        self.declare_parameter("use_stamped_cmd_vel", False)
        p = lambda name: self.get_parameter(name).value  # noqa: E731
        self.status = StatusReporter(self)
        try:
            self.envelope = envelope_from_parameters(self)
            for name in ("cmd_timeout", "odom_rate", "mass"):
                if not float(p(name)) > 0.0:
                    raise ValueError(f"{name} must be positive, got {p(name)}")
            pose = list(p("initial_pose"))
            if len(pose) != 3 or not all(math.isfinite(v) for v in pose):
                raise ValueError(f"initial_pose must be [x, y, yaw], got {pose}")
            backend = p("backend")
            if backend == "fake":
                self.backend = FakeBackend(p("scenario"), pose, float(p("mass")))
            elif backend == "luci":
                self.backend = LuciBackend(self, self.envelope)
            else:
                raise ValueError(f"backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
        except (ValueError, BackendError) as err:
            raise NodeStartupError(f"q500m_base cannot start: {err}") from None
        self.world_frame = p("world_frame")
        self.base_frame = p("base_frame")
        self.cmd_timeout = float(p("cmd_timeout"))
        self.dt = 1.0 / float(p("odom_rate"))
        self.gate = CommandGate(self.envelope, self.cmd_timeout)
        if p("use_stamped_cmd_vel"):
            self.create_subscription(TwistStamped, "/cmd_vel", lambda m: self._on_cmd(m.twist), LIVE_QOS)
        else:
            self.create_subscription(Twist, "/cmd_vel", self._on_cmd, LIVE_QOS)
        self.odom_pub = self.create_publisher(Odometry, "/odom", LIVE_QOS) if self.backend.provides_odometry else None
        self.create_timer(self.dt, self._on_timer)
        self.create_timer(1.0, lambda: self.status.publish({"contacts": self.backend.contacts}))
        self.get_logger().info(f"Q500M base ({backend}): max {self.envelope.max_speed} m/s, "
                               f"{self.envelope.max_yaw_rate} rad/s, stop after {self.cmd_timeout} s without commands")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_cmd(self, twist) -> None:
        problem = self.gate.accept(twist.linear.x, twist.angular.z, self._now())
        if problem is None:
            self.status.report("cmd_vel", OK, "commands within the envelope")
        else:
            self.status.report("cmd_vel", ERROR if problem.startswith("ignored") else WARN, problem)

    def _on_timer(self) -> None:
        now = self._now()
        if self.gate.timed_out(now):
            if self.gate.last is not None:
                self.status.report("watchdog", WARN, f"no command for over cmd_timeout {self.cmd_timeout} s: stopping")
        else:
            self.status.report("watchdog", OK, "commands arriving")
        self.backend.drive(*self.gate.wheels(now, self.dt), self.dt)
        state = self.backend.state()
        if self.odom_pub is None or state is None:
            return
        x, y, yaw, v, w, z, q = state
        msg = Odometry()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.world_frame
        msg.child_frame_id = self.base_frame
        msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = x, y, z
        o = msg.pose.pose.orientation
        o.x, o.y, o.z, o.w = q
        msg.twist.twist.linear.x = v
        msg.twist.twist.angular.z = w
        self.odom_pub.publish(msg)


def main(args=None):
    sys.exit(run_node(Q500MBaseNode, args))


if __name__ == "__main__":
    main()
