"""What ``q500m_base`` drives with ``backend: fake``: the pymunk Q500M in a scenario file's world."""

from __future__ import annotations

from lrm_nav.sim.chair import SimulatedChair, ground_quaternion
from lrm_nav.sim.scenario import Scenario, load_scenario


class FakeBackend:
    """The simulated chair in the scenario at ``scenario_path`` (an empty world when none is given);
    ScenarioError when the file cannot be used."""

    provides_odometry = True

    def __init__(self, scenario_path: str, initial_pose, mass: float):
        scenario = load_scenario(scenario_path) if scenario_path else Scenario()
        self.chair = SimulatedChair(scenario, initial_pose, mass=mass)

    def drive(self, v: float, w: float, dt: float) -> None:
        self.chair.step(v, w, dt)

    def state(self):
        """(x, y, yaw, v, w, z, quaternion) of the chair."""
        x, y, yaw = self.chair.pose
        z, gx, gy = self.chair.scenario.ground(x, y)
        v, w = self.chair.velocity
        return x, y, yaw, v, w, z, ground_quaternion(yaw, gx, gy)

    @property
    def contacts(self) -> int:
        return self.chair.contacts
