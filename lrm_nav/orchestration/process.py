"""Start and stop node processes by their console scripts: our small stand-in for ``ros2 launch``.

Used by the integration tests, the benchmarks and the bring-up. A node runs
as its own process, exactly as ``ros2 run lrm_nav <name>`` would run it, with
its output captured to a log file.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

from lrm_nav.orchestration.dds import frame_publisher_env, publishes_frames


def executable(name: str) -> str:
    """Path of console script ``name``: beside this interpreter (the venv's bin), else on PATH."""
    beside = Path(sys.executable).parent / name
    if beside.exists():
        return str(beside)
    found = shutil.which(name)
    if found is None:
        raise FileNotFoundError(f"console script '{name}' not found beside {sys.executable} or on PATH; "
                                "is lrm_nav installed (scripts/setup)?")
    return found


class NodeProcess:
    """One node process: ``name`` [--ros-args --params-file FILE ... -p k:=v ...], log captured to
    ``log_path``. ``params_file`` is one file or a list, given in order (later ones override)."""

    def __init__(self, name: str, params_file=None, params: dict | None = None, env: dict | None = None,
                 log_path=None, ros_args: list | None = None, stream_prefix: str | None = None, node_name=None):
        self.name = name
        self.stream_prefix = stream_prefix  # print the node's output live, each line behind this prefix
        args = [executable(name), "--ros-args"]
        files = [] if params_file is None else params_file if isinstance(params_file, (list, tuple)) else [params_file]
        for path in files:
            args += ["--params-file", str(path)]
        for key, value in (params or {}).items():
            args += ["-p", f"{key}:={_param_text(value)}"]
        if node_name:
            args += ["-r", f"__node:={node_name}"]
        self.node_name = node_name
        args += list(ros_args or [])
        self.args = args
        self.env = {**os.environ, "PYTHONUNBUFFERED": "1", **(env or {})}
        if publishes_frames(name):  # camera frames need a larger shared-memory segment (lrm_nav.orchestration.dds)
            self.env = frame_publisher_env(self.env)
        self.log_path = Path(log_path) if log_path else None
        self.proc: subprocess.Popen | None = None
        self._log_file = None
        self._interrupted = False

    def start(self, append: bool = False) -> NodeProcess:
        if self.log_path is not None:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            self._log_file = open(self.log_path, "ab" if append else "wb")
        out = subprocess.PIPE if self.stream_prefix is not None else self._log_file
        self.proc = subprocess.Popen(self.args, env=self.env, stdout=out, stderr=subprocess.STDOUT,
                                     start_new_session=True)
        if self.stream_prefix is not None:
            self._reader = threading.Thread(target=self._stream, daemon=True)
            self._reader.start()
        return self

    def _stream(self):
        for line in iter(self.proc.stdout.readline, b""):
            if self._log_file is not None:
                self._log_file.write(line)
                self._log_file.flush()
            sys.stdout.write(f"{self.stream_prefix}{line.decode(errors='replace')}")
            sys.stdout.flush()

    def restart(self) -> NodeProcess:
        """Start the node again (after it died), its log continued."""
        if self.alive():
            raise RuntimeError(f"{self.name} is still running")
        if self.stream_prefix is not None and getattr(self, "_reader", None) is not None:
            self._reader.join(timeout=2.0)
        if self._log_file is not None:
            self._log_file.close()
            self._log_file = None
        self._interrupted = False
        return self.start(append=True)

    def kill(self) -> None:
        """SIGKILL, as a crash would end it (the chaos run)."""
        if self.alive():
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()

    def alive(self) -> bool:
        return self.proc is not None and self.proc.poll() is None

    def returncode(self):
        return None if self.proc is None else self.proc.poll()

    def log(self) -> str:
        """Everything the node has printed so far (when started with a log path)."""
        if self.log_path is None or not self.log_path.exists():
            return ""
        return self.log_path.read_text(errors="replace")

    def interrupt(self) -> None:
        """Ask the node to shut down (SIGINT, once: a second one would interrupt its clean-up)."""
        if self.proc is not None and self.proc.poll() is None and not self._interrupted:
            self.proc.send_signal(signal.SIGINT)
            self._interrupted = True

    def stop(self, timeout: float = 5.0):
        """SIGINT (a clean rclpy shutdown), then SIGKILL after ``timeout``; returns the exit code."""
        if self.proc is None:
            return None
        if self.proc.poll() is None:
            self.interrupt()
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        if self.stream_prefix is not None:
            self._reader.join(timeout=2.0)
        if self._log_file is not None:
            self._log_file.close()
            self._log_file = None
        return self.proc.returncode

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()


def _param_text(value) -> str:
    """A Python value as the YAML text ``-p key:=value`` expects."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_param_text(v) for v in value) + "]"
    if isinstance(value, str):
        # A JSON string is a YAML double-quoted string: "[[0, 1]]" stays a string, not a list.
        return json.dumps(value)
    return str(value)


def interrupt_popen(*procs: subprocess.Popen, timeout: float = 20.0) -> None:
    """Stop plain ``subprocess.Popen`` children (a console, a whole bring-up): SIGINT to every one still
    running first, so that they shut down side by side, then wait for each and SIGKILL one that has not
    ended after ``timeout`` s."""
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    for proc in procs:
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def wait_for(predicate, timeout: float, interval: float = 0.02) -> bool:
    """Poll ``predicate`` until it is true or ``timeout`` seconds pass; returns its last value."""
    deadline = time.monotonic() + timeout
    while True:
        if predicate():
            return True
        if time.monotonic() >= deadline:
            return False
        time.sleep(interval)
