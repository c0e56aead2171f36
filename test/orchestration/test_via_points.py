"""The mission runner's via points: every goal before a mission's last (a doorstep on the way into a tent)
is passed once the stack's pose is within ``via_point_radius``, the next goal sent without a stop; the
last goal is reached only when the controller says so. A stand-in node (no DDS) takes the runner's
subscriptions and publisher, so the test plays the controller and the localiser itself."""

import threading
import time

from geometry_msgs.msg import PoseWithCovarianceStamped
from std_msgs.msg import String

from lrm_nav.core.mission import MissionOutcome, MissionState, MissionStatus
from lrm_nav.orchestration.missions import VIA_POINT_RADIUS, MissionRunner
from lrm_nav.orchestration.process import wait_for


class _Clock:
    def now(self):
        class _Now:
            def to_msg(self):
                from builtin_interfaces.msg import Time

                return Time()
        return _Now()


class _Publisher:
    def __init__(self):
        self.sent = []

    def publish(self, msg):
        self.sent.append((msg.pose.position.x, msg.pose.position.y))


class StandInNode:
    """What MissionRunner asks of a node: subscriptions kept by topic, one publisher, a clock."""

    def __init__(self):
        self.callbacks, self.goals = {}, _Publisher()

    def create_publisher(self, kind, topic, qos):
        assert topic == "/goal_pose"
        return self.goals

    def create_subscription(self, kind, topic, callback, qos):
        self.callbacks[topic] = callback

    def get_clock(self):
        return _Clock()

    def get_logger(self):
        import logging

        return logging.getLogger("via_points")


def pose_at(x, y):
    msg = PoseWithCovarianceStamped()
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
    msg.pose.pose.orientation.w = 1.0
    return msg


def status_of(goal, state):
    return String(data=MissionStatus("m", [goal[0], goal[1], 0.0], state, state.value).to_json())


def start(goals, timeout=20.0):
    node = StandInNode()
    runner = MissionRunner(node, {"m": {"goals": goals, "timeout": timeout}}, {}, "map")
    runner._action = False  # goals on /goal_pose: no navigate_to_pose server here
    said, result = [], {}
    thread = threading.Thread(target=lambda: result.update(r=runner.run("m", lambda: False, said.append)))
    thread.start()
    return node, runner, said, result, thread


def test_a_doorstep_on_the_way_is_passed_within_the_radius_and_the_next_goal_sent_at_once():
    doorstep, inside = (-10.0, -3.5), (-10.0, -7.0)
    node, _, said, result, thread = start([list(doorstep), list(inside)])
    try:
        assert wait_for(lambda: node.goals.sent and node.goals.sent[-1] == doorstep, 5.0)
        on_pose = node.callbacks["/lrm/pose"]
        # Outside the radius (the chair held 0.6 m short by a person beside the doorstep): still goal 1.
        on_pose(pose_at(doorstep[0] + VIA_POINT_RADIUS + 0.1, doorstep[1]))
        time.sleep(0.5)
        assert inside not in node.goals.sent
        # Within it, with no word from the controller: passed, and the tent's inside sent.
        on_pose(pose_at(doorstep[0] - 0.24, doorstep[1] - 0.2))
        assert wait_for(lambda: node.goals.sent[-1] == inside, 5.0), node.goals.sent
        assert any("goal 1/2: passed 0.31 m from it (a via point)" in s for s in said), said
        # The last goal is not passed by nearness: only the controller's "reached" ends the mission.
        on_pose(pose_at(inside[0], inside[1] + 0.3))
        time.sleep(0.5)
        assert "r" not in result
        node.callbacks["/lrm/mission/status"](status_of(inside, MissionState.REACHED))
        thread.join(5.0)
        assert result["r"].outcome is MissionOutcome.REACHED and result["r"].goals_reached == 2
    finally:
        thread.join(25.0)


def test_a_stale_pose_does_not_pass_a_via_point():
    node, runner, said, result, thread = start([[0.0, 0.0], [0.0, -4.0]], timeout=2.0)
    try:
        assert wait_for(lambda: node.goals.sent, 5.0)
        runner.pose = (time.monotonic() - 2.0 * MissionRunner.POSE_FRESH, 0.0, 0.0, 0.0)  # on the via point, but old
        thread.join(5.0)
        assert (0.0, -4.0) not in node.goals.sent
        assert result["r"].outcome is MissionOutcome.TIMEOUT
    finally:
        thread.join(5.0)
