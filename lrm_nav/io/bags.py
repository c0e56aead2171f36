"""rosbag2 bags (mcap or sqlite3) through the ``rosbags`` library, with rclpy's own CDR serialisation,
so what we write ``ros2 bag`` reads, and any ``common_interfaces`` message in a bag replays."""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from pathlib import Path

from lrm_nav.core.settings import nested, setting
from lrm_nav.core.stack import LifecycleSettings


@dataclass(frozen=True)
class BagReplaySettings:
    """``bag_replay``: which bag, how fast, which topics."""

    lifecycle: LifecycleSettings = nested(LifecycleSettings)
    bag: str = setting("", "a rosbag2 folder (mcap or sqlite3) or its .mcap / .db3 file")
    rate: float = setting(1.0, "playback speed factor")
    loop: bool = setting(False, "start again at the end")
    topics: tuple[str, ...] = setting((), "topics to play; empty: all")
    clock: bool = setting(False, "publish the bag's time on /clock")

    def validate(self) -> None:
        if not self.rate > 0.0:
            raise ValueError(f"rate must be positive, got {self.rate}")


class BagError(RuntimeError):
    """A bag that cannot be read or written; the text says why."""


def message_class(msgtype: str):
    """The rclpy class of ``pkg/msg/Name``; BagError for a type this install does not have."""
    parts = msgtype.split("/")
    if len(parts) != 3 or parts[1] != "msg":
        raise BagError(f"unknown message type '{msgtype}' (expected pkg/msg/Name)")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.msg"), parts[2])
    except (ImportError, AttributeError):
        raise BagError(f"unknown message type '{msgtype}': no such message in this ROS install") from None


def open_bag(path):
    """An opened rosbags Reader of the bag folder (or its .mcap/.db3 file); BagError when unusable."""
    from rosbags.rosbag2 import Reader

    path = Path(path)
    if path.is_file():
        path = path.parent
    if not path.exists():
        raise BagError(f"bag not found: {path}")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as err:  # rosbags raises its own errors and plain ones for damaged files
        raise BagError(f"cannot open bag {path}: {err}") from None
    return reader


def read_messages(reader, topics=()):
    """(topic, timestamp ns, rclpy message) of the bag in time order, for ``topics`` (all when empty).

    Raises BagError for unknown types (before the first message) and for a truncated bag (where it breaks).
    """
    from rclpy.serialization import deserialize_message

    connections = [c for c in reader.connections if not topics or c.topic in topics]
    if topics and not connections:
        raise BagError(f"none of the topics {list(topics)} is in the bag (it has "
                       f"{', '.join(sorted({c.topic for c in reader.connections}))})")
    classes = {c.id: message_class(c.msgtype) for c in connections}
    try:
        for connection, timestamp, raw in reader.messages(connections=connections):
            yield connection.topic, timestamp, deserialize_message(bytes(raw), classes[connection.id])
    except BagError:
        raise
    except Exception as err:
        raise BagError(f"bag is damaged or truncated: {err}") from None


def _bag_qos(profile):
    """A rclpy QoSProfile as rosbags' offered QoS (what ``ros2 bag play`` republishes with)."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime

    zero = QosTime(0, 0)
    reliability = (QosReliability.RELIABLE if profile.reliability == ReliabilityPolicy.RELIABLE
                   else QosReliability.BEST_EFFORT)
    durability = (QosDurability.TRANSIENT_LOCAL if profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
                  else QosDurability.VOLATILE)
    return Qos(QosHistory.KEEP_LAST, int(profile.depth), reliability, durability, zero, zero,
               QosLiveliness.AUTOMATIC, zero, False)


class BagWriter:
    """Writes rclpy messages to a new rosbag2 (mcap by default), one connection per topic."""

    def __init__(self, path, storage: str = "mcap"):
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore

        plugin = {"mcap": StoragePlugin.MCAP, "sqlite3": StoragePlugin.SQLITE3}.get(storage)
        if plugin is None:
            raise BagError(f"storage must be mcap or sqlite3, got {storage!r}")
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(Path(path), version=9, storage_plugin=plugin)
        self._writer.open()
        self._connections: dict = {}

    def write(self, topic: str, msg, timestamp_ns: int, qos=None, data: bytes | None = None) -> int:
        """Write ``msg`` on ``topic`` (``data``: its CDR bytes, when the caller has them already); ``qos``
        (a rclpy QoSProfile) is recorded as the topic's offered QoS with its first message (a latched map is
        then replayed latched). Returns the bytes written."""
        from rclpy.serialization import serialize_message

        if topic not in self._connections:
            module, name = type(msg).__module__.split(".")[0], type(msg).__name__
            offered = [_bag_qos(qos)] if qos is not None else []
            self._connections[topic] = self._writer.add_connection(topic, f"{module}/msg/{name}",
                                                                   typestore=self._typestore,
                                                                   offered_qos_profiles=offered)
        data = serialize_message(msg) if data is None else data
        self._writer.write(self._connections[topic], int(timestamp_ns), data)
        return len(data)

    def close(self) -> None:
        self._writer.close()


@dataclass(frozen=True)
class Recorded:
    """A topic to record: its message type, the QoS to subscribe with, and every how many messages to keep
    (1: all; a camera at 5 Hz with 5 keeps one a second)."""

    msg_type: object
    qos: object
    every: int = 1


class TopicRecorder:
    """Records ``topics`` ({name: Recorded}) heard by ``node`` into a BagWriter, stamped on arrival.

    ``max_mb`` bounds the disk it takes. Without ``rotate`` it stops recording there (said once); with
    ``rotate`` it writes splits of ``max_mb / 2`` (``<path>``, ``<path>_1``, ``<path>_2``, ...) and deletes
    all but the two newest, so a run of any length keeps its last ``max_mb`` or so. Each split starts with
    the latest message of every latched topic (the slope and static maps), so each one replays whole."""

    def __init__(self, node, path, topics: dict, storage: str = "mcap", max_mb: float | None = None,
                 rotate: bool = False, say=None):
        import threading

        from rclpy.qos import DurabilityPolicy

        self.path = Path(path)
        self.storage = storage
        self.writer = BagWriter(self.path, storage)
        self.splits = [self.path]  # on disk, oldest first: at most two
        self._split_index = 0
        self.counts = dict.fromkeys(topics, 0)
        self.max_bytes = None if max_mb is None else float(max_mb) * 1e6
        self.rotate = rotate
        self._bytes = 0  # serialised bytes in the current split
        self._say = say or (lambda text: node.get_logger().warning(text))
        self._latched = {t for t, spec in topics.items() if spec.qos.durability == DurabilityPolicy.TRANSIENT_LOCAL}
        self._last_latched: dict = {}
        self._seen = dict.fromkeys(topics, 0)
        self._node = node
        self._lock = threading.Lock()
        self._topics = topics
        for topic, spec in topics.items():
            node.create_subscription(spec.msg_type, topic, lambda m, t=topic: self._on(t, m), spec.qos)

    def _on(self, topic, msg) -> None:
        from rclpy.serialization import serialize_message

        with self._lock:
            spec = self._topics[topic]
            self._seen[topic] += 1
            if topic in self._latched:
                self._last_latched[topic] = msg
            if self.writer is None or (self._seen[topic] - 1) % spec.every != 0:
                return
            data = serialize_message(msg)  # once: measured here, written as it is
            if self.max_bytes is not None and self._bytes + len(data) > (self.max_bytes / 2 if self.rotate
                                                                          else self.max_bytes):
                if not self.rotate:
                    self.writer.close()
                    self.writer = None
                    self._say(f"recording stopped at its size limit of {self.max_bytes / 1e6:.0f} MB: {self.path}")
                    return
                self._next_split()
            self._bytes += self.writer.write(topic, msg, self._node.get_clock().now().nanoseconds, spec.qos, data)
            self.counts[topic] += 1

    def _next_split(self) -> None:
        import shutil

        self.writer.close()
        self._split_index += 1
        self.splits.append(self.path.with_name(f"{self.path.name}_{self._split_index}"))
        if len(self.splits) > 2:
            shutil.rmtree(self.splits.pop(0), ignore_errors=True)
        self.writer = BagWriter(self.splits[-1], self.storage)
        self._bytes = 0
        stamp = self._node.get_clock().now().nanoseconds
        for topic, msg in self._last_latched.items():
            self._bytes += self.writer.write(topic, msg, stamp, self._topics[topic].qos)

    def close(self) -> None:
        with self._lock:
            if self.writer is not None:
                self.writer.close()
                self.writer = None
