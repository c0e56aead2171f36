"""The console's side of DDS: what it hears of the running stack (pose, route, plan, fused risk, the moving
hazards the cameras see, the safety monitor's state, the mission's status and time left, contacts), and the
only three things it sends: goals (the mission runner's ``navigate_to_pose``), ``/lrm/estop`` and the
``/lrm/estop/reset`` service. It publishes no velocity, ever (docs/INTERFACES.md, "Safety")."""

from __future__ import annotations

import json
import math
import threading
import time

from lrm_nav.core.geometry import yaw_from_quaternion
from lrm_nav.core.mission import MissionOutcome
from lrm_nav.core.safety import ProtectiveStops

# The safety monitor's states in a nurse's words (the monitor's own reason follows them).
SAFETY_WORDS = {
    "clear": "clear", "slowdown": "slowing down", "approach": "slowing: something ahead",
    "tilt": "holding: the chair is tilted", "stop": "stopped", "drop": "stopped: an edge ahead",
    "lost": "stopped: position lost", "stale": "stopped: a sensor is silent", "estop": "emergency stop",
}
PATH_POINTS = 80  # a route or a plan is sent to the page with at most this many points
PEOPLE_RISK = 50  # a dynamic-layer cell this risky or more is drawn as a moving hazard (a person)


def safety_words(status: dict | None) -> str:
    """``/lrm/safety/state`` in words: "stopped: obstacle 0.30 m away (obstacle within stop_distance ...)"."""
    if not status:
        return "no word from the safety monitor"
    words = SAFETY_WORDS.get(status.get("state"), str(status.get("state")))
    nearest = status.get("nearest_m")
    if status.get("state") in ("stop", "slowdown", "approach", "drop") and isinstance(nearest, (int, float)):
        words += f": nearest {nearest:.2f} m away"
    reason = status.get("reason") or ""
    return f"{words} ({reason})" if reason and reason != status.get("state") else words


def _json_object(text: str) -> dict | None:
    """``text`` as a JSON object, or None (not JSON, or JSON but not an object)."""
    try:
        value = json.loads(text)
    except ValueError:
        return None
    return value if isinstance(value, dict) else None


def grid_json(msg) -> dict:
    info = msg.info
    return {"origin": [info.origin.position.x, info.origin.position.y], "resolution": info.resolution,
            "width": info.width, "height": info.height, "data": list(msg.data)}


def path_points(msg) -> list:
    points = [[round(p.pose.position.x, 2), round(p.pose.position.y, 2)] for p in msg.poses
              if math.isfinite(p.pose.position.x) and math.isfinite(p.pose.position.y)]
    step = max(1, math.ceil(len(points) / PATH_POINTS))
    return points[::step] + (points[-1:] if points and (len(points) - 1) % step else [])


class StackLink:
    """Subscriptions and the goal, stop and reset channels of the console's node (a BackgroundNode's)."""

    def __init__(self, node, site, pose_topic: str = "/lrm/pose", world_frame: str = "map", goal_tolerance=None,
                 say=print, pressed=None):
        """``pressed(value=None)``: reads (or, given True / False, writes) whether this console's stop is the
        one out on /lrm/estop, kept where a restart finds it (the store's flag): only its own press is
        released by its reset, never a stop button's still held."""
        from geometry_msgs.msg import PoseWithCovarianceStamped
        from nav_msgs.msg import OccupancyGrid, Path
        from std_msgs.msg import Bool, Int32MultiArray, String
        from std_srvs.srv import Trigger

        from lrm_nav.io.ros import LIVE_QOS
        from lrm_nav.orchestration.missions import MissionRunner

        self.node, self.site, self.say = node, site, say
        memory = {"pressed": False}
        self._pressed = pressed or (lambda value=None: memory.update(pressed=value) if value is not None
                                    else memory["pressed"])
        self._lock = threading.Lock()
        self.pose = None  # {"x", "y", "yaw", "stamp"}
        self.pose_seq = 0  # counts poses heard: the page is sent a pose when it moves on
        self.route: list = []
        self.plan: list = []
        self.risk = None
        self.people: list = []
        self.safety = None  # the last /lrm/safety/state object
        self.safety_at = 0.0
        self.mission = None  # the last /lrm/mission/status object
        self.feedback = None  # {"distance_remaining", "time_remaining"} of the goal under way
        self.contacts = None  # the simulation's contact counts by kind, where there is one
        self.estop_at = -math.inf  # when this console last pressed stop (monotonic)
        self.on_protective_stop = None  # called once per protective stop begun
        self._stops = ProtectiveStops(keep_spans=False)
        self.on_contacts = None  # called with the number of new contacts
        places = {name: site.point(name) for name in site.places}
        places.update({f"{t.name}_door": site.point(f"{t.name}_door") for t in site.tents})
        self.runner = MissionRunner(node, {}, places, world_frame, goal_tolerance, pose_topic)
        node.create_subscription(PoseWithCovarianceStamped, pose_topic, self._on_pose, 10)
        node.create_subscription(Path, "/lrm/route", lambda m: self._set("route", path_points(m)), LIVE_QOS)
        node.create_subscription(Path, "/lrm/mppi/plan", lambda m: self._set("plan", path_points(m)), LIVE_QOS)
        node.create_subscription(OccupancyGrid, "/lrm/risk/fused", lambda m: self._set("risk", grid_json(m)), LIVE_QOS)
        node.create_subscription(OccupancyGrid, "/lrm/risk/dynamic", self._on_dynamic, LIVE_QOS)
        node.create_subscription(String, "/lrm/safety/state", self._on_safety, LIVE_QOS)
        node.create_subscription(String, "/lrm/mission/status", self._on_mission, LIVE_QOS)
        node.create_subscription(Int32MultiArray, "/lrm/sim/contacts_by", self._on_contacts, LIVE_QOS)
        self._feedback_subscription()
        self.estop_pub = node.create_publisher(Bool, "/lrm/estop", 10)
        self.reset_client = node.create_client(Trigger, "/lrm/estop/reset")
        self._bool, self._trigger = Bool, Trigger

    def _feedback_subscription(self) -> None:
        from lrm_nav.io import navigate

        if not navigate.available():
            return
        from nav2_msgs.action import NavigateToPose

        def on_feedback(msg):
            fb = msg.feedback
            left = fb.estimated_time_remaining
            self._set("feedback", {"distance_remaining": float(fb.distance_remaining),
                                   "time_remaining": float(left.sec + left.nanosec * 1e-9)})

        self.node.create_subscription(NavigateToPose.Impl.FeedbackMessage, "/navigate_to_pose/_action/feedback",
                                      on_feedback, 10)

    def _set(self, name: str, value) -> None:
        with self._lock:
            setattr(self, name, value)

    def _on_pose(self, msg) -> None:
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        if not (math.isfinite(p.x) and math.isfinite(p.y)):
            return
        pose = {"x": p.x, "y": p.y, "yaw": yaw_from_quaternion(q.x, q.y, q.z, q.w),
                "stamp": msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9}
        with self._lock:
            self.pose, self.pose_seq = pose, self.pose_seq + 1

    def _on_dynamic(self, msg) -> None:
        import numpy as np

        info = msg.info
        data = np.asarray(msg.data, dtype=np.int16)
        if data.size != info.width * info.height:
            return
        rows, cols = np.nonzero(data.reshape(info.height, info.width) >= PEOPLE_RISK)
        x = info.origin.position.x + (cols + 0.5) * info.resolution
        y = info.origin.position.y + (rows + 0.5) * info.resolution
        self._set("people", [[round(float(a), 2), round(float(b), 2)] for a, b in zip(x, y)])

    def _on_safety(self, msg) -> None:
        status = _json_object(msg.data)
        if status is None:
            self.node.get_logger().warning("/lrm/safety/state is not a JSON object: ignored",
                                           throttle_duration_sec=10.0)
            return
        with self._lock:
            self.safety, self.safety_at = status, time.monotonic()
        # Counted as the study and the demo count them: the command zeroed, not a motion away let through.
        if self._stops.update_status(self.safety_at, status) and self.on_protective_stop:
            self.on_protective_stop()

    def _on_mission(self, msg) -> None:
        status = _json_object(msg.data)
        if status is not None:
            self._set("mission", status)

    def _on_contacts(self, msg) -> None:
        labels = msg.layout.dim[0].label.split(",") if msg.layout.dim else []
        if not all(0 <= n < 1 << 31 for n in msg.data):
            return
        counts = dict(zip(labels, map(int, msg.data))) if len(labels) == len(msg.data) else None
        new = 0
        if counts is not None and self.contacts is not None:
            new = max(0, sum(counts.values()) - sum(self.contacts.values()))
        self._set("contacts", counts)
        if new and self.on_contacts:
            self.on_contacts(new)

    def ready(self) -> bool:
        """Whether the stack has been heard: a pose and the safety monitor's state."""
        return self.pose is not None and self.safety is not None

    def where(self):
        pose = self.pose
        return (pose["x"], pose["y"]) if pose else None

    def drive(self, goals: list, timeout: float, should_stop) -> tuple:
        """Drive through ``goals`` (site goal names) as the bring-up's missions do; (outcome, reason)."""
        self.runner.missions = {"transport": {"goals": list(goals), "timeout": float(timeout)}}
        with self._lock:
            self.feedback = None
        try:
            result = self.runner.run("transport", should_stop, on_progress=self.say)
        except KeyError as err:
            return MissionOutcome.ABORTED, str(err)
        return result.outcome, result.reason

    def estop(self) -> int:
        """``/lrm/estop`` true: the safety monitor latches it and the chair brakes at once. Returns how many
        subscribers it reached (0: nobody heard it)."""
        self.estop_at = time.monotonic()
        self._pressed(True)
        msg = self._bool(data=True)
        for _ in range(3):  # reliable QoS; three so that a subscriber that joined late still has one
            self.estop_pub.publish(msg)
        return self.estop_pub.get_subscription_count()

    def reset(self, timeout: float = 3.0) -> tuple[bool, str]:
        """Release this console's own stop (``/lrm/estop`` false, only if it is the one that pressed it),
        then ``/lrm/estop/reset``: (cleared, the monitor's answer). A stop button still held keeps the
        monitor refusing, as it should."""
        if not self.reset_client.wait_for_service(timeout_sec=timeout):
            return False, "the safety monitor's /lrm/estop/reset is not there"
        ours = bool(self._pressed())
        deadline = time.monotonic() + timeout
        answer = "no answer"
        while time.monotonic() < deadline:
            if ours:
                self.estop_pub.publish(self._bool(data=False))
                time.sleep(0.1)  # the release ahead of the reset call
            future = self.reset_client.call_async(self._trigger.Request())
            end = time.monotonic() + timeout
            while not future.done() and time.monotonic() < end:
                time.sleep(0.02)
            response = future.result() if future.done() else None
            if response is not None and response.success:
                self.estop_at = -math.inf
                self._pressed(False)
                return True, response.message
            answer = response.message if response is not None else "no answer"
            if not ours:
                break
            time.sleep(0.2)
        return False, answer

    # A stop pressed here counts as latched for this long before the monitor's own word on it arrives (s).
    PRESSED_UNTIL_HEARD = 2.0

    def latched(self) -> bool:
        """The emergency stop is on: the monitor says estop, or this console has just pressed it."""
        heard = bool(self.safety and self.safety.get("state") == "estop")
        return heard or (time.monotonic() - self.estop_at < self.PRESSED_UNTIL_HEARD
                         and not (self.safety_at > self.estop_at + 0.5))

    # The monitor says its state on change and at 1 Hz: silent longer than this, the page says so.
    SAFETY_SILENT = 2.5  # s

    def _words(self) -> str:
        words = safety_words(self.safety)
        age = time.monotonic() - self.safety_at
        if self.safety is not None and age > self.SAFETY_SILENT:
            return f"no word from the safety monitor for {age:.0f} s (last: {words})"
        return words

    def live(self) -> dict:
        """What the page shows of the stack now (a copy)."""
        with self._lock:
            return {"pose": self.pose, "route": self.route, "plan": self.plan, "risk": self.risk,
                    "people": self.people, "safety": self.safety,
                    "safety_age_s": round(time.monotonic() - self.safety_at, 2) if self.safety else None,
                    "safety_words": self._words(), "mission_status": self.mission,
                    "feedback": self.feedback, "contacts": self.contacts, "estop": self.latched()}
