"""A node process that cannot finish its clean-up still ends, with its exit code, so that whoever
started it (a launcher, the lifecycle manager) can report or restart it."""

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
