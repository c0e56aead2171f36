"""The chaos run: a random layer node (or the safety monitor) killed every few seconds, as a crash would."""

from __future__ import annotations

import threading


class Chaos:
    """Kills a random layer node (or the safety monitor) every ``period`` (min, max) seconds, as a crash
    would; the lifecycle manager must stop the chair, restart the node and drive on. Without the monitor
    nothing publishes /cmd_vel, so the base's watchdog stops the chair even before the manager acts."""

    LAYERS = ("slope_layer", "static_layer", "terrain_layer", "dynamic_layer", "safety_monitor")

    def __init__(self, manager, period, random_seed: int, say=print):
        import random

        self.manager = manager
        self.period = period
        self.rng = random.Random(random_seed)
        self.say = say
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while not self._stop.wait(self.rng.uniform(*self.period)):
            if self.manager.holding:
                continue  # one outage at a time: each stop is then one kill's
            layers = [n for n, p in self.manager.procs.items() if p.name in self.LAYERS and p.alive()]
            if not layers:
                continue
            name = self.rng.choice(layers)
            self.say(f"chaos: killing {name}")
            self.manager.procs[name].kill()
