"""A node process that cannot finish its clean-up still ends, with its exit code, so that whoever
started it (a launcher, the lifecycle manager) can report or restart it; one whose clean-up fails says
so in one line."""

import subprocess
import sys
import time

HANGING_CLEANUP = """
import threading, time
from lrm_nav.io.ros import _exit_if_stuck
_exit_if_stuck(0.5, 3)
threading.Event().wait(30)   # clean-up that never returns
"""

QUICK_CLEANUP = """
from lrm_nav.io.ros import _exit_if_stuck
_exit_if_stuck(0.5, 3)
"""


def test_a_clean_up_that_hangs_ends_the_process_with_its_code():
    start = time.monotonic()
    proc = subprocess.run([sys.executable, "-c", HANGING_CLEANUP], capture_output=True, text=True, timeout=20)
    assert proc.returncode == 3
    assert time.monotonic() - start < 10.0
    assert "clean-up did not finish in 0.5 s" in proc.stderr


def test_a_clean_up_that_finishes_is_not_cut_short():
    proc = subprocess.run([sys.executable, "-c", QUICK_CLEANUP], capture_output=True, text=True, timeout=20)
    assert proc.returncode == 0 and proc.stderr == ""


FAILING_DEACTIVATE = """
import sys
from rclpy.node import Node
from rclpy._rclpy_pybind11 import RCLError
from lrm_nav.io.ros import run_node

class Managed(Node):
    active = True
    def __init__(self):
        super().__init__("failing_deactivate")
        self.create_timer(0.01, self.interrupt)
    def interrupt(self):
        raise KeyboardInterrupt  # Ctrl-C while spinning
    def trigger_deactivate(self):
        # What a second signal during clean-up gave dynamic_layer once in the demo.
        raise RCLError("Could not publish transition: publisher's context is invalid")

sys.exit(run_node(Managed, ["failing_deactivate"]))
"""


def test_a_clean_up_that_fails_is_one_line_and_the_exit_code_stands():
    proc = subprocess.run([sys.executable, "-c", FAILING_DEACTIVATE], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0
    assert "Traceback" not in proc.stderr
    assert "clean-up cut short: RCLError: Could not publish transition" in proc.stderr


# What CI's mppi_controller printed once as the bring-up stopped it: SIGINT arrived while rclpy's take
# converted its arguments, the KeyboardInterrupt became pybind11's RuntimeError, and the context was not
# shut down yet, so the node took it for a real failure and ended with a traceback.
TAKE_INTERRUPTED = """
import signal, sys
import rclpy
from rclpy.node import Node
from lrm_nav.io.ros import run_node

def spin(node):
    try:
        signal.raise_signal(signal.SIGINT)
    except KeyboardInterrupt:
        pass
    raise RuntimeError("Unable to convert call argument '0' to Python object")

rclpy.spin = spin
sys.exit(run_node(lambda: Node("take_interrupted"), ["take_interrupted"]))
"""

TAKE_FAILED = TAKE_INTERRUPTED.replace("signal.raise_signal(signal.SIGINT)", "pass")


def test_ctrl_c_during_a_take_is_the_shutdown_asked_for_and_a_take_failing_otherwise_is_not():
    proc = subprocess.run([sys.executable, "-c", TAKE_INTERRUPTED], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0 and "Traceback" not in proc.stderr, proc.stderr
    proc = subprocess.run([sys.executable, "-c", TAKE_FAILED], capture_output=True, text=True, timeout=30)
    assert proc.returncode != 0 and "Unable to convert call argument" in proc.stderr
