"""``mppi_controller``: risk-aware MPPI over ``/lrm/risk/fused`` towards ``/goal_pose``, ``/cmd_vel`` out.

A global route over the latched slope and static maps with the newest fused window pasted on top leads
MPPI to goals beyond its window; MPPI never chooses a rollout that touches a lethal cell. The chair is
told to stop (a zero command, and a status line) with no goal, at the goal, when every way is blocked,
or when the fused map or the pose is older than its timeout.
"""

from __future__ import annotations

import json
import math
import sys

from geometry_msgs.msg import PoseStamped, Twist, TwistStamped
from nav_msgs.msg import OccupancyGrid, Odometry, Path
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from std_msgs.msg import String

from lrm_nav.core.mppi.controller import NavigationController, State
from lrm_nav.core.settings import SettingsError
from lrm_nav.core.stack import MPPIControllerSettings
from lrm_nav.io.grid_msg import GridMessageError, drop_reason, grid_in_frame, quaternion_from_yaw
from lrm_nav.io.pose_msg import PoseMessageError, planar_pose, pose_from_odometry
from lrm_nav.io.ros import ERROR, LATCHED_QOS, LIVE_QOS, OK, WARN, NodeStartupError, StatusReporter, run_node
from lrm_nav.io.ros_params import declare_settings

# The controller's state as /lrm/mission/status names it (INTERFACES.md: active, reached, aborted), and
# how loud /diagnostics says it.
MISSION_STATE = {State.IDLE: ("active", OK), State.ACTIVE: ("active", OK), State.PAUSED: ("active", WARN),
                 State.BLOCKED: ("active", WARN), State.REACHED: ("reached", OK)}


class MPPIControllerNode(Node):
    def __init__(self):
        super().__init__("mppi_controller")
        try:
            settings = declare_settings(self, MPPIControllerSettings)
        except SettingsError as err:
            raise NodeStartupError(f"mppi_controller cannot start: {err}") from None
        self.controller = NavigationController(settings.controller)
        self.world_frame = settings.frame.world_frame
        self.status = StatusReporter(self)
        self.pose = self.velocity = None
        self.odom_at = self.map_at = None
        self.goal_id = 0
        self.mission = None  # the status JSON of the current goal
        self.stamped = settings.cmd_vel.use_stamped_cmd_vel
        self.cmd_pub = self.create_publisher(TwistStamped if self.stamped else Twist, "/cmd_vel", LIVE_QOS)
        self.plan_pub = self.create_publisher(Path, "/lrm/mppi/plan", LIVE_QOS)
        self.route_pub = self.create_publisher(Path, "/lrm/route", LIVE_QOS)
        self.status_pub = self.create_publisher(String, "/lrm/mission/status", LIVE_QOS)
        self.create_subscription(OccupancyGrid, "/lrm/risk/fused", self._on_fused, LIVE_QOS)
        for name in ("slope", "static"):
            self.create_subscription(OccupancyGrid, f"/lrm/risk/{name}",
                                     lambda msg, name=name: self._on_precomputed(name, msg), LATCHED_QOS)
        self.create_subscription(Odometry, "/odom", self._on_odom, qos_profile_sensor_data)
        self.create_subscription(PoseStamped, "/goal_pose", self._on_goal, 10)
        self.create_timer(1.0 / settings.rate, self._on_timer)
        self.create_timer(1.0, self._heartbeat)
        self._route_sent = None
        mppi, footprint = settings.controller.mppi, self.controller.footprint
        self.get_logger().info(f"MPPI {mppi.samples} x {mppi.horizon} at {settings.rate} Hz, footprint "
                               f"{footprint.length} x {footprint.width} m, critics "
                               f"{', '.join(settings.controller.critics.critics)}")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # Inputs -------------------------------------------------------------------------------------------
    def _grid(self, msg, key):
        try:
            return grid_in_frame(msg, self.world_frame)
        except GridMessageError as err:
            self.status.report(key, ERROR, drop_reason(err))
            return None

    def _on_fused(self, msg) -> None:
        grid = self._grid(msg, "fused map")
        if grid is None:
            return
        risk, geometry = grid
        try:
            self.controller.set_fused(risk / 100.0, geometry)
        except ValueError as err:
            self.status.report("fused map", ERROR, f"dropped: {err}")
            return
        self.map_at = self._now()
        self.status.report("fused map", OK, "fused map arriving")

    def _on_precomputed(self, name, msg) -> None:
        grid = self._grid(msg, f"{name} map")
        if grid is not None:
            self.controller.set_precomputed(name, *grid)
            self.status.report(f"{name} map", OK, f"{name} map for the route: {grid[1].width}x{grid[1].height}")

    def _on_odom(self, msg) -> None:
        try:
            self.pose = pose_from_odometry(msg, self.world_frame)
        except PoseMessageError as err:
            self.status.report("odom", ERROR, f"dropped a message: {err}")
            return
        self.velocity = (msg.twist.twist.linear.x, msg.twist.twist.angular.z)
        if not all(math.isfinite(v) for v in self.velocity):
            self.velocity = (0.0, 0.0)
        self.odom_at = self._now()

    def _on_goal(self, msg) -> None:
        self.goal_id += 1
        goal = [msg.pose.position.x, msg.pose.position.y, 0.0]
        try:
            goal = list(planar_pose(msg.pose, msg.header.frame_id, self.world_frame))
        except PoseMessageError as err:
            self.controller.clear_goal()
            self._set_status("aborted", f"goal rejected: {err}", ERROR, goal)
            return
        self.controller.set_goal(*goal)
        self._set_status("active", "new goal", OK, goal)

    # Output -------------------------------------------------------------------------------------------
    def _set_status(self, state: str, reason: str, level, goal=None) -> None:
        goal = goal if goal is not None else (self.mission or {}).get("goal")
        mission = {"mission": f"goal-{self.goal_id}", "goal": [round(float(g), 3) for g in goal] if goal else None,
                   "state": state, "reason": reason}
        if mission != self.mission:
            self.mission = mission
            self.status_pub.publish(String(data=json.dumps(mission)))
            self.status.report("mission", level, f"{state}: {reason}")

    def _heartbeat(self) -> None:
        if self.mission is not None:
            self.status_pub.publish(String(data=json.dumps(self.mission)))
        self.status.publish()

    def _command(self, v: float, w: float) -> None:
        twist = Twist()
        twist.linear.x, twist.angular.z = float(v), float(w)
        if self.stamped:
            msg = TwistStamped()
            msg.header.stamp = self.get_clock().now().to_msg()
            msg.header.frame_id = "base_link"
            msg.twist = twist
            self.cmd_pub.publish(msg)
        else:
            self.cmd_pub.publish(twist)

    def _path(self, points, yaws=None) -> Path:
        msg = Path()
        msg.header.frame_id = self.world_frame
        msg.header.stamp = self.get_clock().now().to_msg()
        for i, point in enumerate(points):
            pose = PoseStamped()
            pose.header = msg.header
            pose.pose.position.x, pose.pose.position.y = float(point[0]), float(point[1])
            if yaws is not None:
                (pose.pose.orientation.x, pose.pose.orientation.y, pose.pose.orientation.z,
                 pose.pose.orientation.w) = quaternion_from_yaw(float(yaws[i]))
            else:
                pose.pose.orientation.w = 1.0
            msg.poses.append(pose)
        return msg

    def _on_timer(self) -> None:
        now = self._now()
        decision = self.controller.watchdog(now, self.odom_at, self.map_at)
        if decision is None:
            decision = self.controller.step(self.pose, self.velocity, now)
        self._command(*decision.command)
        if decision.state is State.IDLE:
            return
        if decision.plan is not None:
            self.plan_pub.publish(self._path(decision.plan[:, :2], decision.plan[:, 2]))
        if decision.route is not None and decision.route is not self._route_sent:
            self.route_pub.publish(self._path(decision.route))
            self._route_sent = decision.route
        state, level = MISSION_STATE[decision.state]
        reason = decision.reason if decision.state in (State.ACTIVE, State.REACHED) else \
            f"{decision.state.value}: {decision.reason}"
        self._set_status(state, reason, level)


def main(args=None):
    sys.exit(run_node(MPPIControllerNode, args, MPPIControllerSettings))


if __name__ == "__main__":
    main()
