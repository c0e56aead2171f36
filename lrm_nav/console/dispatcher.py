"""The console's dispatcher: takes the transports from the store one at a time (priority, then first come),
drives each as two legs (to the pickup, then, after the boarding time, to the destination) through a
``drive`` callable (the mission runner's ``navigate_to_pose`` goals in the console), and writes back how each
ended. A transport found active at start (the console crashed or was restarted mid-transport) goes on from
the leg it was on, once the console has heard the stack. An emergency stop pauses the transport under way:
its goal is cancelled (the leg's clock stops with it) and the leg is driven again from where the chair is
once the stop is reset. Nothing here publishes a velocity: the chair moves by goals alone."""

from __future__ import annotations

import threading
import time
from dataclasses import dataclass

from lrm_nav.console.site import Site
from lrm_nav.console.store import ABORTED, CANCELLED, REACHED, TransportStore
from lrm_nav.core.mission import MissionOutcome


@dataclass(frozen=True)
class DispatchSettings:
    board_s: float = 5.0  # s the chair waits at the pickup for the patient to board
    seconds_per_m: float = 7.0  # a leg's timeout: this per metre of its straight-line length ...
    timeout_base_s: float = 40.0  # ... plus this
    poll_s: float = 0.2  # how often the queue is looked at while the chair is idle


class Dispatcher:
    """Runs the queue in a thread of its own.

    ``drive(goals, timeout, should_stop) -> (MissionOutcome, reason)`` drives the chair through ``goals``
    (site goal names) and returns how it ended; ``where()`` is the chair's (x, y) or None; ``held()`` says
    why the chair may not be driven now (the emergency stop latched), or "" when it may; ``ready()`` whether
    the stack has been heard (a pose and the safety monitor's state), without which nothing starts."""

    def __init__(self, store: TransportStore, site: Site, drive, where, held=lambda: "", ready=lambda: True,
                 settings: DispatchSettings = DispatchSettings(), say=print):
        self.store, self.site, self.settings = store, site, settings
        self._drive, self._where, self._held, self._ready, self._say = drive, where, held, ready, say
        self._stop = threading.Event()
        self._cancelled: set[int] = set()
        self.current_goals: list = []  # the goals of the leg under way, then those of the legs after it
        self.boarding_until: float | None = None  # monotonic end of the boarding wait under way
        self._thread = threading.Thread(target=self._loop, name="dispatcher", daemon=True)

    def start(self) -> Dispatcher:
        self._thread.start()
        return self

    def close(self, timeout: float = 10.0) -> None:
        self._stop.set()
        self._thread.join(timeout)

    def cancel(self, transport_id: int) -> bool:
        """Cancel a queued or active transport (an active one's goal is cancelled: the chair stops)."""
        ended = self.store.finish(transport_id, CANCELLED, "cancelled by staff")
        if ended:
            self._cancelled.add(int(transport_id))
        return ended

    def _loop(self) -> None:
        while not self._stop.is_set():
            transport = None
            if self._ready() and not self._held():
                transport = self.store.active()
                if transport is None:
                    queue = self.store.queue()
                    if queue and self.store.start(queue[0].id):
                        transport = self.store.get(queue[0].id)
            if transport is None:
                self._stop.wait(self.settings.poll_s)
                continue
            try:
                self._run(transport)
            except Exception as err:  # noqa: BLE001: a transport's failure must not stop the queue
                self.store.finish(transport.id, ABORTED, f"the console failed: {err}")
                self._say(f"console: transport {transport.id} failed: {err!r}")
            self.current_goals, self.boarding_until = [], None
            self._cancelled.discard(transport.id)

    def _ended(self, transport_id: int) -> bool:
        return self._stop.is_set() or transport_id in self._cancelled

    def _run(self, transport) -> None:
        """The legs left of ``transport`` from the one it is on."""
        leg = transport.leg or "to pickup"
        self._say(f"console: transport {transport.id} {transport.origin} -> {transport.destination} ({leg})")
        if leg == "to pickup":
            if not self._leg(transport, transport.origin, then=self.site.goals_to(transport.destination)):
                return
            self.store.set_leg(transport.id, leg := "boarding")
        if leg == "boarding":
            self.current_goals = self.site.goals_to(transport.destination)
            self.boarding_until = time.monotonic() + self.settings.board_s
            while time.monotonic() < self.boarding_until and not self._ended(transport.id):
                time.sleep(0.05)
            self.boarding_until = None
            if self._ended(transport.id):
                return
            self.store.set_leg(transport.id, "to destination")
        if not self._leg(transport, transport.destination):
            return
        self.store.finish(transport.id, REACHED, f"reached {transport.destination}")
        self._say(f"console: transport {transport.id} reached {transport.destination}")

    def _leg(self, transport, place: str, then: list = ()) -> bool:
        """Drive to ``place``; True once there, else the transport has ended (or, when the console is
        stopping, is left active for the next start to go on with). An emergency stop cancels the goal and
        waits for the reset; the leg is then driven again from where the chair is, with its whole time."""
        while True:
            while (self._held() or not self._ready()) and not self._ended(transport.id):
                time.sleep(0.05)
            if self._ended(transport.id):
                return False
            here = self._where()
            goals = self.site.leg(here, place)
            self.current_goals = goals + list(then)
            if not goals:
                return True
            timeout = self.settings.timeout_base_s + self.settings.seconds_per_m * self.site.length(here, goals)
            outcome, reason = self._drive(goals, timeout,
                                          lambda: self._ended(transport.id) or bool(self._held()))
            if outcome is MissionOutcome.REACHED:
                return True
            if self._ended(transport.id):
                return False  # cancel() has written it, or the console is stopping: it stays active
            if outcome is MissionOutcome.STOPPED and self._held():
                self._say(f"console: transport {transport.id} paused: {self._held()}")
                continue
            words = {MissionOutcome.TIMEOUT: "timed out", MissionOutcome.MISSED: "missed the goal",
                     MissionOutcome.ABORTED: "aborted", MissionOutcome.STOPPED: "stopped"}[outcome]
            self.store.finish(transport.id, ABORTED, reason if reason.startswith(words) else f"{words}: {reason}")
            self._say(f"console: transport {transport.id} {words}: {reason}")
            return False
