"""The lifecycle manager of ``lrm_nav_bringup`` (Nav2's lifecycle_manager, for our node processes).

It brings the managed nodes up in order (the layers, then fusion, the controller, the base: the chair
moves last), then watches each one: its process alive, and ``<node>/get_state`` answering ``active``.
When a node dies or fails a transition it deactivates ``mppi_controller`` first, so the chair stops
(the controller sends a zero command as it deactivates), and says which node and why; it restarts a
dead node and brings it back up, and once every node is active again it reactivates the controller.
Each outage (what, why, how long the chair was held) is kept for the summary.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from dataclasses import dataclass

from lrm_nav.executables import BRINGUP_ORDER

CONTROLLER = "mppi_controller"


@dataclass
class Outage:
    node: str
    why: str
    since: float  # monotonic s
    restored: float | None = None  # when every node was active again and the controller back

    @property
    def held(self) -> float | None:
        return None if self.restored is None else self.restored - self.since


class LifecycleManager:
    """Manages ``procs`` (NodeProcess, started with autostart false) through a node of ``harness``."""

    POLL = 0.25  # s between process checks
    STATE_PERIOD = 1.0  # s between get_state rounds
    TIMEOUT = 20.0  # s a transition or a service may take (a node's start imports numpy, rclpy, numba)
    # A node that dies more often than this within RESTART_WINDOW seconds is given up on.
    MAX_RESTARTS = 5
    RESTART_WINDOW = 60.0
    KEEP_OUTAGES = 1000

    def __init__(self, harness, procs, say=print):
        self.node = harness.node
        self.procs = {p.node_name or p.name: p for p in procs}
        started = time.monotonic()
        self.say = lambda text: say(f"[{time.monotonic() - started:6.1f} s] {text}")
        # The latest outages (a day of chaos holds thousands: older ones are dropped, outage_count counts all).
        self.outages: deque[Outage] = deque(maxlen=self.KEEP_OUTAGES)
        self.outage_count = 0
        self.restart_count = dict.fromkeys(self.procs, 0)
        self.failed = None  # why the manager gave up, if it did
        self.restarts = {name: [] for name in self.procs}  # monotonic s of each restart
        self._clients: dict = {}
        self._down: dict[str, Outage] = {}
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread = None

    # Services -----------------------------------------------------------------------------------------
    def _client(self, name: str, kind: str):
        from lifecycle_msgs.srv import ChangeState, GetState

        key = (name, kind)
        if key not in self._clients:
            srv = ChangeState if kind == "change_state" else GetState
            self._clients[key] = self.node.create_client(srv, f"/{name}/{kind}")
        return self._clients[key]

    def _call(self, name: str, kind: str, request, timeout: float):
        client = self._client(name, kind)
        if not client.wait_for_service(timeout_sec=timeout):
            return None
        future = client.call_async(request)
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline and not self._stop.is_set():
            time.sleep(0.02)
        if not future.done():
            client.remove_pending_request(future)  # else rclpy keeps every unanswered request for good
            return None
        return future.result()

    def state(self, name: str, timeout: float = 2.0) -> str | None:
        """The node's lifecycle state, asked again every second until ``timeout``: a killed process's
        services linger in DDS discovery until their lease runs out (20 s), and a request that only that
        ghost received is never answered."""
        from lifecycle_msgs.srv import GetState

        deadline = time.monotonic() + timeout
        while not self._stop.is_set():
            response = self._call(name, "get_state", GetState.Request(), min(1.0, max(deadline - time.monotonic(), 0.05)))
            if response is not None:
                return response.current_state.label
            if time.monotonic() >= deadline:
                return None
        return None

    def transition(self, name: str, label: str, timeout: float | None = None) -> bool:
        """Ask ``name`` for the transition ``label`` (configure, activate, deactivate, cleanup)."""
        from lifecycle_msgs.msg import Transition
        from lifecycle_msgs.srv import ChangeState

        ids = {"configure": Transition.TRANSITION_CONFIGURE, "activate": Transition.TRANSITION_ACTIVATE,
               "deactivate": Transition.TRANSITION_DEACTIVATE, "cleanup": Transition.TRANSITION_CLEANUP}
        request = ChangeState.Request()
        request.transition.id = ids[label]
        response = self._call(name, "change_state", request, self.TIMEOUT if timeout is None else timeout)
        return bool(response and response.success)

    def bring_to(self, name: str, goal: str) -> str | None:
        """Configure (and, for ``goal`` "active", activate) ``name`` from whatever state it is in; None, or
        why it failed."""
        state = self.state(name, self.TIMEOUT)
        if state is None:
            return "does not answer get_state"
        if state == "unconfigured" and not self.transition(name, "configure"):
            return "failed to configure (its log says why)"
        if goal == "active" and state in ("unconfigured", "inactive") and not self.transition(name, "activate"):
            return "failed to activate"
        return None

    # Bring-up and watching ---------------------------------------------------------------------------------
    def bring_up(self) -> bool:
        """Every node active, in order; False (and ``failed`` says why) when one cannot be."""
        for name in sorted(self.procs, key=lambda n: BRINGUP_ORDER.get(self.procs[n].name, 9)):
            why = self.bring_to(name, "active")
            if why is not None:
                self.failed = f"{name} {why}"
                self.say(f"bringup: {self.failed}: the chair stays still")
                return False
            self.say(f"bringup: {name} active")
        return True

    def start_watching(self) -> None:
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def stop_watching(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=10.0)

    @property
    def holding(self) -> bool:
        """Whether the chair is held now (a node is down)."""
        with self._lock:
            return bool(self._down)

    def _watch(self) -> None:
        next_states = time.monotonic() + self.STATE_PERIOD
        while not self._stop.wait(self.POLL):
            for name, proc in self.procs.items():
                if not proc.alive() and name not in self._down:
                    code = proc.returncode()
                    self._lost(name, f"died ({'killed by signal ' + str(-code) if code < 0 else f'exit code {code}'})")
            if time.monotonic() >= next_states:
                next_states = time.monotonic() + self.STATE_PERIOD
                for name, proc in self.procs.items():
                    # While the chair is held the controller is inactive by our own hand.
                    if proc.alive() and name not in self._down and not (name == CONTROLLER and self.holding):
                        state = self.state(name)
                        if state is not None and state != "active":
                            self._lost(name, f"is {state}")
            for name in list(self._down):
                self._recover(name)
                if self._stop.is_set():
                    return

    def _lost(self, name: str, why: str) -> None:
        outage = Outage(name, why, time.monotonic())
        with self._lock:
            held_already = bool(self._down)
            self._down[name] = outage
        self.outages.append(outage)
        self.outage_count += 1
        if name != CONTROLLER and not held_already and self.procs[CONTROLLER].alive():
            self.transition(CONTROLLER, "deactivate", timeout=2.0)
            self.say(f"bringup: {name} {why}: {CONTROLLER} deactivated, the chair stops")
        else:
            self.say(f"bringup: {name} {why}: the chair is held")

    def _recover(self, name: str) -> None:
        proc = self.procs[name]
        if not proc.alive():
            now = time.monotonic()
            recent = [t for t in self.restarts[name] if now - t < self.RESTART_WINDOW]
            if len(recent) >= self.MAX_RESTARTS:
                if self.failed is None:
                    self.failed = f"{name} died {len(recent) + 1} times within {self.RESTART_WINDOW:.0f} s"
                    self.say(f"bringup: {self.failed}: giving up, the chair stays still")
                return
            self.restarts[name] = recent + [now]
            self.restart_count[name] += 1
            self.say(f"bringup: restarting {name}")
            proc.restart()
        with self._lock:
            others = [n for n in self._down if n != name]
        # A restarted controller waits, configured, until the rest is back.
        if self.bring_to(name, "inactive" if name == CONTROLLER and others else "active") is not None:
            return  # tried again next round
        with self._lock:
            outage = self._down.pop(name)
            others = list(self._down)
        if others:
            self.say(f"bringup: {name} is back; still holding for {', '.join(others)}")
            return
        if name == CONTROLLER or self.bring_to(CONTROLLER, "active") is None:
            now = time.monotonic()
            for held in self.outages:
                if held.restored is None:
                    held.restored = now
            self.say(f"bringup: {name} is back and active after {now - outage.since:.1f} s: {CONTROLLER} "
                     "active, the chair may drive")
        else:
            with self._lock:
                self._down[CONTROLLER] = Outage(CONTROLLER, "failed to activate", time.monotonic())
