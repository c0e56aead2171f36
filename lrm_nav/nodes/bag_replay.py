"""``bag_replay``: publishes a rosbag2 (mcap or sqlite3) with its recorded timing, as ``ros2 bag play`` does.

``rate`` scales the playback speed, ``loop`` starts again at the end, ``topics`` filters (all when
empty), ``clock`` publishes the bag's time on ``/clock``. A missing, damaged or truncated bag, or one with
message types this install lacks, is one clear error: the node stops (exit code 1 before playing).
"""

from __future__ import annotations

import sys
import threading
import time

from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from lrm_nav.core.settings import SettingsError
from lrm_nav.io.bags import BagError, BagReplaySettings, message_class, open_bag, read_messages
from lrm_nav.io.ros import ERROR, OK, NodeStartupError, StatusReporter, run_node
from lrm_nav.io.ros_params import declare_settings


class BagReplayNode(Node):
    def __init__(self):
        super().__init__("bag_replay")
        self.status = StatusReporter(self)
        try:
            settings = declare_settings(self, BagReplaySettings)
            self.rate, self.loop = settings.rate, settings.loop
            self.topics = tuple(t for t in settings.topics if t)
            if not settings.bag:
                raise BagError("bag is not set")
            self.reader = open_bag(settings.bag)
            connections = [c for c in self.reader.connections if not self.topics or c.topic in self.topics]
            if not connections:
                raise BagError(f"nothing to play: the bag has no topic of {list(self.topics)}")
            # Publishers for every topic up front: unknown types fail here, before anything is played.
            self.pubs = {c.topic: self.create_publisher(message_class(c.msgtype), c.topic, 10)
                         for c in connections}
        except (SettingsError, BagError) as err:
            raise NodeStartupError(f"bag_replay: {err}") from None
        self.clock_pub = self.create_publisher(Clock, "/clock", 10) if settings.clock else None
        self.finished = threading.Event()
        self._thread = threading.Thread(target=self._play, daemon=True)
        self._thread.start()
        self.create_timer(1.0, self.status.publish)
        self.get_logger().info(f"playing {settings.bag} ({len(self.pubs)} topics, {self.reader.message_count} messages, "
                               f"{self.reader.duration * 1e-9:.1f} s) at x{self.rate}{' looping' if self.loop else ''}")

    def _play(self) -> None:
        try:
            while True:
                start_wall, start_bag = time.monotonic(), None
                count = 0
                for topic, stamp, msg in read_messages(self.reader, self.topics):
                    start_bag = stamp if start_bag is None else start_bag
                    due = start_wall + (stamp - start_bag) * 1e-9 / self.rate
                    delay = due - time.monotonic()
                    if delay > 0:
                        time.sleep(delay)
                    if self.clock_pub is not None:
                        clock = Clock()
                        clock.clock.sec, clock.clock.nanosec = divmod(stamp, 1_000_000_000)
                        self.clock_pub.publish(clock)
                    self.pubs[topic].publish(msg)
                    count += 1
                self.status.report("bag", OK, f"played {count} messages")
                if not self.loop:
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
