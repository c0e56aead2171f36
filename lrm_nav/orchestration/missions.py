"""The missions a bring-up runs: goals sent one after another as Nav2's ``navigate_to_pose`` action (or on
``/goal_pose`` where the controller serves none), each followed until reached, aborted or out of time; the
recoveries on the way come from ``/lrm/mission/status`` (``core.mission.MissionStatus``)."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

from lrm_nav.core.geometry import yaw_from_quaternion
from lrm_nav.core.mission import MissionOutcome, MissionState, MissionStatus, RecoveryStep


@dataclass
class MissionResult:
    name: str
    outcome: MissionOutcome
    reason: str
    started: float
    ended: float
    goals_reached: int = 0
    path: list = field(default_factory=list)  # (t, x, y, yaw): the truth in a simulation, else the stack's pose
    compared: list = field(default_factory=list)  # (t, true x, y, yaw, believed x, y, yaw), in a simulation
    goals: list = field(default_factory=list)  # (x, y) of each goal
    recoveries: list = field(default_factory=list)  # RecoveryStep, each step the controller reported, in order

    @property
    def reached(self) -> bool:
        return self.outcome is MissionOutcome.REACHED

    def end(self, outcome: MissionOutcome, reason: str) -> MissionResult:
        self.outcome, self.reason, self.ended = outcome, reason, time.monotonic()
        return self


# A mission's goals before its last are via points (a doorstep on the way into a tent): passed once the
# stack's pose is this near, the next goal sent at once (preempting the one passed), as Nav2's
# NavigateThroughPoses drops a pose passed within its RemovePassedGoals radius (0.5 m by default). Only
# the last goal is stopped at. Stopping at each one held the chair short of a doorstep a person stood
# beside: the goal reachable only by brushing past them, the chair waited for the whole mission's time.
VIA_POINT_RADIUS = 0.5  # m


class MissionRunner:
    """Sends each mission's goals (Nav2's navigate_to_pose, or /goal_pose), the next once the controller
    says ``reached`` or, for every goal before the last, once the chair is within ``via_point_radius``.

    The chair's pose is the stack's (``pose_topic``). Where a simulation gives the truth (``/lrm/sim/truth``),
    a goal counts as reached only when the true chair is within ``goal_tolerance`` of it: the stack may
    believe it is there while its pose has drifted (``MissionOutcome.MISSED``). The driven path is the true
    one where it is known."""

    # The truth, and the stack's pose, are taken as current for this long after their newest message (s).
    TRUTH_FRESH = POSE_FRESH = 1.0

    def __init__(self, node, missions: dict, places: dict, world_frame: str, goal_tolerance: float | None = None,
                 pose_topic: str | None = None, via_point_radius: float = VIA_POINT_RADIUS):
        from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
        from std_msgs.msg import String

        from lrm_nav.core.mppi.controller import ControllerSettings
        from lrm_nav.core.stack import PoseInputSettings
        from lrm_nav.io.ros import LIVE_QOS

        goal_tolerance = ControllerSettings().goal_tolerance if goal_tolerance is None else goal_tolerance
        pose_topic = pose_topic or PoseInputSettings().pose_topic
        self.node = node
        self.missions = missions
        self.places = places
        self.world_frame = world_frame
        self.goal_tolerance = float(goal_tolerance)
        self.via_point_radius = float(via_point_radius)
        self.goal_pub = node.create_publisher(PoseStamped, "/goal_pose", 10)
        self.status: list[MissionStatus] = []  # heard since the current goal was sent, looked through, newest last
        self.pose = None  # (time, x, y, yaw): the stack's belief
        self.truth = None  # (time, x, y, yaw): the simulation's truth, where there is one
        node.create_subscription(String, "/lrm/mission/status", self._on_status, LIVE_QOS)
        node.create_subscription(PoseWithCovarianceStamped, pose_topic, self._on_pose, 10)
        node.create_subscription(PoseStamped, "/lrm/sim/truth", self._on_truth, LIVE_QOS)
        self._msg_type = PoseStamped
        self._action = None  # the navigate_to_pose client once looked for (False: the controller has none)

    def _on_status(self, msg) -> None:
        try:
            self.status.append(MissionStatus.from_json(msg.data))
        except ValueError as err:
            self.node.get_logger().warning(str(err), throttle_duration_sec=10.0)

    def _on_pose(self, msg) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        self.pose = (time.monotonic(), p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w))

    def _on_truth(self, msg) -> None:
        p, q = msg.pose.position, msg.pose.orientation
        self.truth = (time.monotonic(), p.x, p.y, yaw_from_quaternion(q.x, q.y, q.z, q.w))

    def true_pose(self):
        """The truth where a simulation gives it now, else None."""
        if self.truth is None or time.monotonic() - self.truth[0] > self.TRUTH_FRESH:
            return None
        return self.truth

    @property
    def where(self):
        """Where the chair is, as well as it is known: the truth in a simulation, else the stack's pose."""
        return self.true_pose() or self.pose

    def point(self, goal) -> tuple:
        if isinstance(goal, str):
            if goal not in self.places:
                raise KeyError(f"mission goal {goal!r} is not a known place ({', '.join(sorted(self.places))})")
            return tuple(self.places[goal])
        return float(goal[0]), float(goal[1])

    def goal_msg(self, x: float, y: float):
        msg = self._msg_type()
        msg.header.frame_id = self.world_frame
        msg.header.stamp = self.node.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y = float(x), float(y)
        msg.pose.orientation.w = 1.0
        return msg

    # How long the runner waits for the controller's navigate_to_pose before it sends /goal_pose instead.
    ACTION_WAIT = 10.0  # s

    def _channel(self, x: float, y: float):
        """How a goal goes to the controller: its navigate_to_pose action (Nav2's) where it serves one,
        else /goal_pose, followed on /lrm/mission/status."""
        if self._action is None:
            from lrm_nav.io import navigate

            self._action = False
            if navigate.available():
                from nav2_msgs.action import NavigateToPose
                from rclpy.action import ActionClient

                client = ActionClient(self.node, NavigateToPose, "navigate_to_pose")
                self._action = client if client.wait_for_server(timeout_sec=self.ACTION_WAIT) else False
        if self._action:
            return _ActionGoal(self._action, self.goal_msg(x, y))
        return _TopicGoal(self, x, y)

    # Seconds between progress lines (distance to the goal) while a mission runs.
    PROGRESS_PERIOD = 10.0

    def run(self, name: str, should_stop, on_progress=print) -> MissionResult:
        mission = self.missions[name]
        goals = [self.point(g) for g in mission["goals"]]
        start = time.monotonic()
        deadline = start + float(mission.get("timeout", 300.0))
        result = MissionResult(name, MissionOutcome.STOPPED, "", start, start, goals=goals)
        for i, goal in enumerate(goals):
            label = f"mission {name}: goal {i + 1}/{len(goals)}"
            via = i + 1 < len(goals)
            ended = self._drive_to(goal, label, result, deadline, mission.get("timeout"), should_stop, on_progress,
                                   via)
            if ended is not None:
                return ended
            result.goals_reached += 1
        return result.end(MissionOutcome.REACHED, "all goals reached")

    def _drive_to(self, goal, label: str, result: MissionResult, deadline: float, timeout, should_stop,
                  on_progress, via: bool = False) -> MissionResult | None:
        """Send ``goal`` until the controller has it and follow its status; None once reached (or, ``via``,
        passed within ``via_point_radius`` by the stack's pose), else the ended ``result``."""
        gx, gy = goal
        self.status.clear()
        channel = self._channel(gx, gy)
        on_progress(f"{label} -> ({gx:.1f}, {gy:.1f})")
        told_at = time.monotonic()
        while True:
            now = time.monotonic()
            latest = self._look_through(label, result, on_progress)
            where = self.where
            if where is not None and now - told_at >= self.PROGRESS_PERIOD:
                told_at = now
                on_progress(f"{label}, {math.hypot(gx - where[1], gy - where[2]):.1f} m to go, "
                            f"{now - result.started:.0f} s in ({latest.reason if latest else 'no status yet'})")
            if where is not None and (not result.path or now - result.path[-1][0] >= 0.1):
                result.path.append(where)
                truth = self.true_pose()
                if truth is not None and self.pose is not None:  # the same moment: the belief against the truth
                    result.compared.append((now, *truth[1:], *self.pose[1:]))
            if should_stop():
                channel.cancel()
                return result.end(MissionOutcome.STOPPED, "stopped")
            if now > deadline:
                channel.cancel()
                last = latest.reason if latest else "no status from the controller"
                return result.end(MissionOutcome.TIMEOUT, f"timed out after {timeout} s (last status: {last})")
            if via and (passed := self._passed(gx, gy, now)) is not None:
                on_progress(f"{label}: passed {passed:.2f} m from it (a via point), on to the next")
                return None  # not cancelled: the next goal preempts it, so the chair does not stop
            outcome = channel.outcome(latest, now)
            if outcome == "reached":
                truth = self.true_pose()
                missed = None if truth is None else math.hypot(gx - truth[1], gy - truth[2])
                if missed is not None and missed > self.goal_tolerance:
                    return result.end(MissionOutcome.MISSED,
                                      f"the stack reached the goal by its own pose, but the chair is {missed:.2f} m "
                                      f"from it (goal_tolerance {self.goal_tolerance} m)")
                return None
            if outcome is not None:
                return result.end(MissionOutcome.ABORTED, f"aborted: {outcome}")
            time.sleep(0.05)

    def _passed(self, gx: float, gy: float, now: float) -> float | None:
        """How far the stack's pose (not the simulation's truth: the chair goes by what it believes) is from
        (gx, gy), where it is fresh and within ``via_point_radius``; else None."""
        if self.pose is None or now - self.pose[0] > self.POSE_FRESH:
            return None
        distance = math.hypot(gx - self.pose[1], gy - self.pose[2])
        return distance if distance <= self.via_point_radius else None

    def _look_through(self, label: str, result: MissionResult, on_progress) -> MissionStatus | None:
        """Every recovery step in the statuses heard since the last look, said once (so no stop goes
        unexplained); keeps only the newest status (a bound on a long goal) and returns it."""
        heard = len(self.status)
        for status in self.status[:heard]:
            step = RecoveryStep(status.recovery, status.reason)
            if status.state is MissionState.STALLED and (not result.recoveries or result.recoveries[-1] != step):
                result.recoveries.append(step)
                on_progress(f"{label}: {status.reason}")
        if heard > 1:
            del self.status[:heard - 1]
        return self.status[-1] if self.status else None


class _ActionGoal:
    """A goal sent as Nav2's NavigateToPose: its result says how it ended."""

    def __init__(self, client, pose):
        from nav2_msgs.action import NavigateToPose

        goal = NavigateToPose.Goal()
        goal.pose = pose
        self._sent = client.send_goal_async(goal)
        self._result = None

    def outcome(self, latest, now: float) -> str | None:
        """None while it is under way; "reached"; or why it was aborted."""
        from action_msgs.msg import GoalStatus

        if self._result is None:
            if not self._sent.done():
                return None
            handle = self._sent.result()
            if handle is None or not handle.accepted:
                return "the controller refused the goal"
            self._handle = handle
            self._result = handle.get_result_async()
        if not self._result.done():
            return None
        answer = self._result.result()
        if answer.status == GoalStatus.STATUS_SUCCEEDED:
            return "reached"
        return answer.result.error_msg or f"ended with status {answer.status}"

    def cancel(self) -> None:
        if self._result is not None:
            if not self._result.done():
                self._handle.cancel_goal_async()
            return
        # Not yet answered: cancel it once the server has (an accepted goal left running would drive on).
        def cancel_when_accepted(sent):
            handle = sent.result()
            if handle is not None and handle.accepted:
                handle.cancel_goal_async()

        self._sent.add_done_callback(cancel_when_accepted)


class _TopicGoal:
    """A goal sent on /goal_pose (resent until the controller has it), followed on /lrm/mission/status."""

    def __init__(self, runner: MissionRunner, x: float, y: float):
        self._runner, self._goal, self._sent_at = runner, (x, y), 0.0

    def outcome(self, latest, now: float) -> str | None:
        gx, gy = self._goal
        if latest is None or latest.goal is None or math.hypot(latest.goal[0] - gx, latest.goal[1] - gy) > 1e-3:
            if now - self._sent_at > 1.0:  # resend until the controller has taken it
                self._runner.goal_pub.publish(self._runner.goal_msg(gx, gy))
                self._sent_at = now
            return None
        if latest.state is MissionState.REACHED:
            return "reached"
        if latest.state is MissionState.ABORTED:
            return latest.reason
        return None

    def cancel(self) -> None:
        pass


def run_missions(runner: MissionRunner, names, plan, recorder, should_stop, say) -> tuple[list, bool]:
    """The bring-up's missions: ``names`` in order, ending at the first not reached; or, with ``plan`` (the
    soak run), the plan's missions without end, each result handed to ``plan.done`` and none kept here.
    ``recorder`` (or None) brackets each mission. Returns (results, whether every one was reached)."""

    def one(name):
        if recorder:
            recorder.begin(name)
        result = runner.run(name, should_stop)
        if recorder:
            recorder.end(result)
        say(f"mission {name}: {'reached' if result.reached else 'NOT reached'} ({result.reason}) in "
            f"{result.ended - result.started:.1f} s")
        return result

    results: list = []
    if plan is not None:
        while not should_stop():
            drawn = plan.next(runner.where)
            if drawn is None:
                break
            name, runner.missions[name] = drawn
            plan.done(one(name))
            del runner.missions[name]
        return results, True
    for name in names:
        if should_stop():
            break
        results.append(one(name))
        if not results[-1].reached:
            return results, False
    return results, True
