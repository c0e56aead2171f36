"""Small rclpy helpers every node shares: QoS profiles, status reporting, and ``main``."""

from __future__ import annotations

import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from lrm_nav.core.q500m import Verdict

# Precomputed whole maps (slope, static): latched like map_server, so a late subscriber still gets them.
LATCHED_QOS = QoSProfile(
    depth=1,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
# Live windows, commands and poses: only the newest matters.
LIVE_QOS = QoSProfile(
    depth=5,
    history=HistoryPolicy.KEEP_LAST,
    reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE


def verdict_level(verdict) -> bytes:
    """How loud ``/diagnostics`` reports what the command gate made of a command (core.q500m.Verdict)."""
    return {Verdict.ACCEPTED: OK, Verdict.CLAMPED: WARN, Verdict.REFUSED: ERROR}[verdict]


class StatusReporter:
    """Keeps one status per topic of concern, logs a line only when it changes, publishes ``/diagnostics``.

    A node calls ``report(key, level, message)`` as often as it likes; the log
    gets one line per change (not one per message), and ``/diagnostics`` gets
    the current statuses on every change and from ``publish()`` (call it at ~1 Hz).
    """

    MAX_REMEMBERED = 256  # log lines remembered for the quiet period

    def __init__(self, node, hardware_id: str = "lrm_nav", quiet_period: float = 10.0):
        self._node = node
        self._hardware_id = hardware_id
        self._quiet_period = quiet_period
        self._statuses: dict[str, tuple[bytes, str]] = {}
        self._last_logged: dict[tuple[str, bytes, str], float] = {}
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", 10)

    def report(self, key: str, level: bytes, message: str, detail: str = "") -> bool:
        """Set the status of ``key``; returns True when it changed.

        A change is logged unless the same line was logged within the quiet
        period, so an input that flaps between good and bad logs once, not per message.
        ``detail`` (numbers that differ from message to message) goes into the log line, not the status.
        """
        previous = self._statuses.get(key)
        if previous == (level, message):
            return False
        self._statuses[key] = (level, message)
        self.publish()
        # Recoveries are worth a line; a first OK is not.
        if level == OK and (previous is None or previous[0] == OK):
            return True
        now = time.monotonic()
        seen = self._last_logged.get((key, level, message))
        if seen is not None and now - seen < self._quiet_period:
            return True
        self._last_logged[(key, level, message)] = now
        if len(self._last_logged) > self.MAX_REMEMBERED:  # messages with numbers in them: forget the quiet ones
            self._last_logged = {k: t for k, t in self._last_logged.items() if now - t < self._quiet_period}
        logger = self._node.get_logger()
        text = f"{key}: {message}" + (f" ({detail})" if detail else "")
        if level == OK:
            logger.info(text)
        elif level == WARN:
            logger.warning(text)
        else:
            logger.error(text)
        return True

    def level(self, key: str) -> bytes | None:
        """The current level of ``key``, or None when never reported."""
        status = self._statuses.get(key)
        return None if status is None else status[0]

    def publish(self, values: dict | None = None) -> None:
        """Publish every status on ``/diagnostics`` (with optional key/values for the node's summary)."""
        msg = DiagnosticArray()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        name = self._node.get_fully_qualified_name()
        for key, (level, message) in sorted(self._statuses.items()):
            status = DiagnosticStatus(level=level, name=f"{name}: {key}", message=message,
                                      hardware_id=self._hardware_id)
            if values:
                status.values = [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
            msg.status.append(status)
        self._pub.publish(msg)


def help_text(executable: str, settings_cls) -> str:
    """What ``<executable> --help`` prints: how to give it parameters, and each parameter of its settings."""
    from lrm_nav.core.settings import describe, parameters

    lines = [f"usage: {executable} [--ros-args --params-file FILE ... -p NAME:=VALUE ...]", "",
             "parameters (default) [unit]; topics and more: docs/INTERFACES.md"]
    for p in parameters(settings_cls):
        default = list(p.default) if isinstance(p.default, tuple) else p.default
        lines.append(f"  {p.name} ({default}): {describe(p)}")
    return "\n".join(lines)


def _note_interrupts() -> list:
    """Record every SIGINT in the list returned, then let the handler before ours act (Python's raises
    KeyboardInterrupt). Installed before rclpy.init: rclpy's own handler calls the one it finds."""
    import signal
    import threading

    interrupted: list = []
    if threading.current_thread() is not threading.main_thread():
        return interrupted
    previous = signal.getsignal(signal.SIGINT)

    def on_interrupt(signum, frame):
        interrupted.append(signum)
        if callable(previous):
            previous(signum, frame)
        elif previous != signal.SIG_IGN:
            raise KeyboardInterrupt

    signal.signal(signal.SIGINT, on_interrupt)
    return interrupted


def run_node(node_factory, args=None, settings_cls=None) -> int:
    """``main()`` of every executable: init, spin until Ctrl-C or shutdown, clean up; exit code 0/1.

    A node that cannot start (missing file, bad parameter) raises a
    ``NodeStartupError``: one clear log line, exit code 1, no traceback. ``--help`` (before any
    ``--ros-args``) prints the executable's parameters.
    """
    import os
    import sys

    argv = sys.argv if args is None else args
    own = argv[1 : argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if settings_cls is not None and ("--help" in own or "-h" in own):
        print(help_text(os.path.basename(argv[0]), settings_cls))
        return 0
    interrupted = _note_interrupts()
    rclpy.init(args=args)
    node = None
    code = 0
    try:
        node = node_factory()
        if getattr(node, "autostart", False):
            # A managed node that configures and activates itself; one that cannot start says why once.
            from rclpy.lifecycle import TransitionCallbackReturn

            if node.trigger_configure() != TransitionCallbackReturn.SUCCESS:
                raise _AlreadyReported()  # configure said why, in one line
            node.trigger_activate()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        if rclpy.ok() and not interrupted:
            raise
        # Ctrl-C landed while rclpy was taking a message: the take then fails ("Unable to convert call
        # argument"), on the context the signal handler has shut down, or, the context not yet shut down,
        # on the KeyboardInterrupt raised inside pybind11's conversion. That is the shutdown asked for.
    except _AlreadyReported:
        code = 1
    except (NodeStartupError, ParameterException) as err:
        # A parameter of the wrong type in a params file is a user error too: one line, no traceback.
        logger = node.get_logger() if node is not None else rclpy.logging.get_logger("lrm_nav")
        logger.fatal(str(err) if isinstance(err, NodeStartupError) else f"invalid parameter: {err}")
        code = 1
    finally:
        # A process that cannot finish its clean-up (a DDS shutdown that never returns) must still end:
        # a launcher or the lifecycle manager waits for the exit to restart it or report it.
        _exit_if_stuck(CLEANUP_TIMEOUT, code)
        try:
            if node is not None:
                if getattr(node, "active", False) and rclpy.ok():
                    node.trigger_deactivate()  # a managed node stops cleanly: the controller zeroes /cmd_vel
                node.destroy_node()
            if rclpy.ok():
                rclpy.shutdown()
        except KeyboardInterrupt:  # a second Ctrl-C during clean-up: the process is ending anyway
            pass
        except Exception as err:  # e.g. a signal shut the context down under the deactivation
            # The process is ending either way; the base's command timeout stops a chair whose controller
            # could not zero /cmd_vel. One line, not a traceback.
            sys.stderr.write(f"clean-up cut short: {type(err).__name__}: {err}\n")
    return code


CLEANUP_TIMEOUT = 10.0  # s a node's clean-up may take before the process ends without it


def _exit_if_stuck(seconds: float, code: int) -> None:
    """End the process with ``code`` if it is still running ``seconds`` from now (a daemon timer: a
    process that finishes first never sees it)."""
    import os
    import sys
    import threading

    def give_up():
        sys.stderr.write(f"clean-up did not finish in {seconds:g} s: exiting\n")
        sys.stderr.flush()
        os._exit(code or 1)

    timer = threading.Timer(seconds, give_up)
    timer.daemon = True
    timer.start()


class NodeStartupError(RuntimeError):
    """A node cannot start; its text is the one line the user sees."""


class _AlreadyReported(Exception):
    """A start-up failure the node has already logged."""
