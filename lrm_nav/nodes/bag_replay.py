"""``bag_replay``: publishes a rosbag2 (mcap or sqlite3) with its recorded timing, as ``ros2 bag play`` does.

``rate`` scales the playback speed, ``loop`` starts again at the end, ``topics`` filters (all when
empty), ``clock`` publishes the bag's time on ``/clock``. A missing, damaged or truncated bag, or one with
message types this install lacks, is one clear error: the node stops (exit code 1 before playing).
"""

from __future__ import annotations

import sys
import threading
import time

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from lrm_nav.io.bags import BagError, BagReplaySettings, message_class, open_bag, read_messages
from lrm_nav.io.lifecycle import ManagedNode
from lrm_nav.io.ros import ERROR, OK, NodeStartupError, run_node


def recorded_qos(connection) -> QoSProfile:
    """The QoS a topic was recorded with (a latched map is replayed latched); reliable keep-last 10 when
    the bag does not say."""
    offered = getattr(getattr(connection, "ext", None), "offered_qos_profiles", None) or []
    profile = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    if offered:
        if offered[0].durability.name == "TRANSIENT_LOCAL":
            profile.durability = DurabilityPolicy.TRANSIENT_LOCAL
            profile.depth = 1
        if offered[0].reliability.name == "BEST_EFFORT":
            profile.reliability = ReliabilityPolicy.BEST_EFFORT
    return profile


class BagReplayNode(ManagedNode):
    SETTINGS = BagReplaySettings

    def __init__(self):
        super().__init__("bag_replay")
        self.finished = threading.Event()
        self._stop = threading.Event()
        self._thread = None

    def configure(self, settings: BagReplaySettings) -> None:
        self.rate, self.loop = settings.rate, settings.loop
        self.topics = tuple(t for t in settings.topics if t)
        try:
            if not settings.bag:
                raise BagError("bag is not set")
            self.reader = open_bag(settings.bag)
            connections = [c for c in self.reader.connections if not self.topics or c.topic in self.topics]
            if not connections:
                raise BagError(f"nothing to play: the bag has no topic of {list(self.topics)}")
            # Publishers for every topic up front: unknown types fail here, before anything is played.
            self.pubs = {c.topic: self.publisher(message_class(c.msgtype), c.topic, recorded_qos(c))
                         for c in connections}
        except BagError as err:
            raise NodeStartupError(f"bag_replay: {err}") from None
        self.clock_pub = self.publisher(Clock, "/clock", 10) if settings.clock else None
        self.get_logger().info(f"playing {settings.bag} ({len(self.pubs)} topics, {self.reader.message_count} "
                               f"messages, {self.reader.duration * 1e-9:.1f} s) at x{self.rate}"
                               f"{' looping' if self.loop else ''}")

    def activate(self) -> None:
        self._stop.clear()
        self.finished.clear()
        self._thread = threading.Thread(target=self._play, daemon=True)
        self._thread.start()

    def deactivate(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)

    def cleanup(self) -> None:
        self.reader.close()

    def _play(self) -> None:
        try:
            while True:
                start_wall, start_bag = time.monotonic(), None
                count = 0
                for topic, stamp, msg in read_messages(self.reader, self.topics):
                    start_bag = stamp if start_bag is None else start_bag
                    due = start_wall + (stamp - start_bag) * 1e-9 / self.rate
                    delay = due - time.monotonic()
                    if delay > 0 and self._stop.wait(delay):
                        break
                    if self._stop.is_set():
                        break
                    if self.clock_pub is not None:
                        clock = Clock()
                        clock.clock.sec, clock.clock.nanosec = divmod(stamp, 1_000_000_000)
                        self.clock_pub.publish(clock)
                    self.pubs[topic].publish(msg)
                    count += 1
                self.status.report("bag", OK, f"played {count} messages")
                if not self.loop or self._stop.is_set():
                    break
        except BagError as err:
            self.status.report("bag", ERROR, str(err))
        except Exception as err:  # the context shutting down under a publish at exit
            if "context" not in str(err).lower():
                self.status.report("bag", ERROR, f"playback stopped: {err}")
        self.finished.set()
        self.get_logger().info("playback finished")


def main(args=None):
    sys.exit(run_node(BagReplayNode, args, BagReplaySettings))


if __name__ == "__main__":
    main()
