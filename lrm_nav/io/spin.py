"""A node in a context of its own, spun in a background thread: for tests, benchmarks and tools.

The caller's thread stays free to publish and to wait on what arrives.
"""

from __future__ import annotations

import threading

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


class BackgroundNode:
    """``rclpy`` node ``name`` in its own context (optionally its own ROS domain), spinning in a thread."""

    def __init__(self, name: str, domain_id: int | None = None, args: list | None = None):
        self.context = rclpy.Context()
        if domain_id is None:
            rclpy.init(args=args, context=self.context)
        else:
            rclpy.init(args=args, context=self.context, domain_id=domain_id)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        try:
            self.executor.spin()
        except ExternalShutdownException:
            pass
        except RuntimeError:
            # close() shut the context down while the executor was building its wait set (more likely with
            # an action client's waitables): that is the shutdown asked for, not a failure.
            if self.context.ok():
                raise

    def collect(self, msg_type, topic: str, qos=10) -> list:
        """Subscribe and return the list every message on ``topic`` is appended to."""
        received: list = []
        self.node.create_subscription(msg_type, topic, received.append, qos)
        return received

    def every(self, period: float, callback):
        """Call ``callback`` every ``period`` seconds from the spin thread; returns the timer."""
        return self.node.create_timer(period, callback)

    def close(self) -> None:
        # Shut the context down first so that spin() returns in its own thread, then join it.
        rclpy.shutdown(context=self.context)
        self._thread.join(timeout=5.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
