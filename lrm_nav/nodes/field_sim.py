"""``field_sim``: the simulated field hospital, in place of the chair and its cameras.

Runs the world of trial ``seed`` at density ``rho`` (people walking), hosts the fake base's pymunk chair
(``/cmd_vel`` in through the Q500M envelope and watchdog, ``/odom`` out) and renders the seat-rail RGB-D
cameras as the Orbbec driver publishes them (colour, 16UC1 depth, ADE20K segmentation, camera_info).
Ground truth goes on its own ``/lrm/sim/*`` topics; the layer nodes never see it.
"""

from __future__ import annotations

import math
import sys

import numpy as np
from geometry_msgs.msg import Pose, PoseArray, Twist
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import CameraInfo, Image
from std_msgs.msg import Float32, Int32

from lrm_nav.core.camera import Intrinsics, Pose3, rotation_quaternion
from lrm_nav.core.q500m import CommandGate
from lrm_nav.io.base_backends import declare_envelope, envelope_from_parameters
from lrm_nav.io.camera_inputs import declare_cameras
from lrm_nav.io.image_msg import camera_info_msg, image_msg
from lrm_nav.io.ros import ERROR, LIVE_QOS, OK, WARN, NodeStartupError, StatusReporter, run_node
from lrm_nav.sim.cameras import camera_pose, render
from lrm_nav.sim.chair import SimulatedChair, ground_quaternion
from lrm_nav.sim.hospital import PERSON_RADIUS, Crowd, generate_world, load_layout
from lrm_nav.sim.metrics import clearance


class FieldSimNode(Node):
    def __init__(self):
        super().__init__("field_sim")
        self.declare_parameter("layout", "")  # empty: the package's config/field_hospital.yaml
        self.declare_parameter("seed", 0)
        self.declare_parameter("rho", 1.0)
        self.declare_parameter("start", "triage")  # a place name, or use initial_pose
        self.declare_parameter("initial_pose", [float("nan"), float("nan"), 0.0],
                               ParameterDescriptor(type=ParameterType.PARAMETER_DOUBLE_ARRAY))
        self.declare_parameter("camera_width", 80)
        self.declare_parameter("camera_height", 60)
        self.declare_parameter("camera_hfov_deg", 90.0)  # the Gemini 336L's depth field of view is about 90
        self.declare_parameter("camera_rate", 5.0)
        self.declare_parameter("max_range", 10.0)
        declare_envelope(self)
        self.declare_parameter("mass", 250.0)
        self.declare_parameter("cmd_timeout", 0.5)
        self.declare_parameter("odom_rate", 50.0)
        self.declare_parameter("world_frame", "map")
        p = lambda name: self.get_parameter(name).value  # noqa: E731
        self.status = StatusReporter(self)
        try:
            self.world = generate_world(int(p("seed")), float(p("rho")), load_layout(p("layout") or None))
            self.crowd = Crowd(self.world.people)
            pose = list(p("initial_pose"))
            if len(pose) != 3:
                raise ValueError(f"initial_pose must be [x, y, yaw], got {pose}")
            if not math.isfinite(pose[0]):
                x, y = self.world.place(p("start"))
                pose = [x, y, pose[2]]
            envelope = envelope_from_parameters(self)
            self.cameras = declare_cameras(self)
            w, h = int(p("camera_width")), int(p("camera_height"))
            self.intrinsics = Intrinsics.from_fov(w, h, math.radians(float(p("camera_hfov_deg"))))
        except (ValueError, KeyError, OSError) as err:
            raise NodeStartupError(f"field_sim cannot start: {err}") from None
        self.chair = SimulatedChair(self.world.scenario(), pose, mass=float(p("mass")))
        self.gate = CommandGate(envelope, float(p("cmd_timeout")))
        self.world_frame = p("world_frame")
        self.max_range = float(p("max_range"))
        self.dt = 1.0 / float(p("odom_rate"))
        self.t0 = self._now()
        self.boxes = self.world.wall_boxes()
        self.create_subscription(Twist, "/cmd_vel", self._on_cmd, LIVE_QOS)
        self.odom_pub = self.create_publisher(Odometry, "/odom", LIVE_QOS)
        self.people_pub = self.create_publisher(PoseArray, "/lrm/sim/people", LIVE_QOS)
        self.contacts_pub = self.create_publisher(Int32, "/lrm/sim/contacts", LIVE_QOS)
        self.clearance_pub = self.create_publisher(Float32, "/lrm/sim/clearance", LIVE_QOS)
        self.camera_pubs = {}
        for ns in self.cameras:
            base = ns.rstrip("/")
            qos = qos_profile_sensor_data
            self.camera_pubs[ns] = (self.create_publisher(Image, f"{base}/color/image_raw", qos),
                                    self.create_publisher(Image, f"{base}/depth/image_raw", qos),
                                    self.create_publisher(Image, f"{base}/segmentation/image_raw", qos),
                                    self.create_publisher(CameraInfo, f"{base}/color/camera_info", qos))
        self.create_timer(self.dt, self._on_physics)
        self.create_timer(1.0 / float(p("camera_rate")), self._on_cameras)
        self.create_timer(1.0, self.status.publish)
        self.get_logger().info(
            f"field hospital seed {p('seed')} rho {p('rho')}: {len(self.world.patches)} terrain and "
            f"{len(self.world.hills)} slope patches, {len(self.world.people)} people; chair at "
            f"({pose[0]:.1f}, {pose[1]:.1f}); cameras {list(self.cameras)} {w}x{h}")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _on_cmd(self, twist) -> None:
        problem = self.gate.accept(twist.linear.x, twist.angular.z, self._now())
        self.status.report("cmd_vel", OK if problem is None else (ERROR if problem.startswith("ignored") else WARN),
                           problem or "commands within the envelope")

    def _on_physics(self) -> None:
        now = self._now()
        people = self.crowd.advance(self.dt, self.chair.pose[:2])
        self.chair.set_people(people, PERSON_RADIUS, self.dt)
        self.chair.step(*self.gate.wheels(now, self.dt), self.dt)
        x, y, yaw = self.chair.pose
        z, gx, gy = self.world.ground_at(x, y)
        v, w = self.chair.velocity
        msg = Odometry()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = self.world_frame
        msg.child_frame_id = "base_link"
        msg.pose.pose.position.x, msg.pose.pose.position.y, msg.pose.pose.position.z = x, y, z
        o = msg.pose.pose.orientation
        o.x, o.y, o.z, o.w = ground_quaternion(yaw, gx, gy)
        msg.twist.twist.linear.x, msg.twist.twist.angular.z = v, w
        self.odom_pub.publish(msg)
        self.contacts_pub.publish(Int32(data=self.chair.contacts))
        self.clearance_pub.publish(Float32(data=clearance((x, y, yaw), self.boxes, people, PERSON_RADIUS)))
        self._odom = msg

    def _on_cameras(self) -> None:
        odom = getattr(self, "_odom", None)
        if odom is None:
            return
        t = self._now() - self.t0
        p, q = odom.pose.pose.position, odom.pose.pose.orientation
        base = Pose3(rotation_quaternion(q.x, q.y, q.z, q.w), np.array([p.x, p.y, p.z]))
        stamp = odom.header.stamp
        for ns, camera in self.cameras.items():
            depth, labels, rgb = render(self.world, camera_pose(base, camera.mount), self.intrinsics, t,
                                        self.max_range, people=self.crowd.positions())
            color_pub, depth_pub, label_pub, info_pub = self.camera_pubs[ns]
            frame = f"{ns.strip('/')}_color_optical_frame"
            info_pub.publish(camera_info_msg(self.intrinsics, frame, stamp))
            color_pub.publish(image_msg(rgb, "rgb8", frame, stamp))
            label_pub.publish(image_msg(labels, "mono8", frame, stamp))
            depth_mm = np.where(np.isfinite(depth), np.round(depth * 1000.0), 0).astype(np.uint16)
            depth_pub.publish(image_msg(depth_mm, "16UC1", frame, stamp))
        people = PoseArray()
        people.header.frame_id = self.world_frame
        people.header.stamp = stamp
        for x, y in self.crowd.positions():
            pose = Pose()
            pose.position.x, pose.position.y = float(x), float(y)
            pose.orientation.w = 1.0
            people.poses.append(pose)
        self.people_pub.publish(people)


def main(args=None):
    sys.exit(run_node(FieldSimNode, args))


if __name__ == "__main__":
    main()
