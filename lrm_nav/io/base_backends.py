"""What ``q500m_base`` drives: the simulated chair (``fake``) or the LUCI payload (``luci``), one interface.

A backend takes the wheel command of each cycle (already clamped to the envelope and rate-limited) and,
where it knows it, reports the chair's pose.
"""

from __future__ import annotations

from lrm_nav.core.q500m import Envelope, cmd_vel_to_joystick


def declare_envelope(node) -> None:
    """Declare the Q500M envelope's parameters (max_speed, ..., max_decel) with their defaults."""
    defaults = Envelope()
    for name, value in defaults.__dict__.items():
        node.declare_parameter(name, value)


def envelope_from_parameters(node) -> Envelope:
    """The envelope the node's parameters give; ValueError when one is unusable."""
    envelope = Envelope(**{n: float(node.get_parameter(n).value) for n in Envelope().__dict__})
    envelope.validate()
    return envelope


class BackendError(RuntimeError):
    """A backend that cannot start; the text says why."""


class FakeBackend:
    """The pymunk Q500M in a scenario (an empty world when none is given)."""

    provides_odometry = True

    def __init__(self, scenario_path: str, initial_pose, mass: float):
        from lrm_nav.sim.chair import SimulatedChair
        from lrm_nav.sim.scenario import ScenarioError, Scenario, load_scenario

        try:
            scenario = load_scenario(scenario_path) if scenario_path else Scenario()
        except ScenarioError as err:
            raise BackendError(str(err)) from None
        self.chair = SimulatedChair(scenario, initial_pose, mass=mass)

    def drive(self, v: float, w: float, dt: float) -> None:
        self.chair.step(v, w, dt)

    def state(self):
        """(x, y, yaw, v, w, z, quaternion) of the chair."""
        from lrm_nav.sim.chair import ground_quaternion

        x, y, yaw = self.chair.pose
        z, gx, gy = self.chair.scenario.ground(x, y)
        v, w = self.chair.velocity
        return x, y, yaw, v, w, z, ground_quaternion(yaw, gx, gy)

    @property
    def contacts(self) -> int:
        return self.chair.contacts


class LuciBackend:
    """The LUCI safety payload on the real Q500M: joystick-style commands on ``/luci/remote_joystick``.

    LUCI takes forward_back / left_right in -100..100 and must hear from us faster than 10 Hz; the pose
    comes from the chair's localisation (RTAB-Map), not from here.
    """

    provides_odometry = False

    def __init__(self, node, envelope: Envelope):
        try:
            from luci_messages.msg import LuciJoystick
        except ImportError:
            raise BackendError("backend 'luci' needs the luci_messages package (LUCI's ROS 2 SDK), which is not "
                               "installed; use backend 'fake' without the chair") from None
        self._msg_type = LuciJoystick
        self._envelope = envelope
        self._pub = node.create_publisher(LuciJoystick, "/luci/remote_joystick", 10)

    def drive(self, v: float, w: float, dt: float) -> None:
        forward_back, left_right = cmd_vel_to_joystick(v, w, self._envelope)
        msg = self._msg_type()
        msg.forward_back = forward_back
        msg.left_right = left_right
        self._pub.publish(msg)

    def state(self):
        return None

    contacts = 0
