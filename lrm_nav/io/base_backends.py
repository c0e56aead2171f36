"""The real chair's backend for ``q500m_base``: the LUCI payload, driven by joystick-style commands.

A backend takes the wheel command of each cycle (already clamped to the envelope and rate-limited) and,
where it knows it, reports the chair's pose. The simulated chair (``fake``) is ``sim.fake_base``.
"""

from __future__ import annotations

from lrm_nav.core.q500m import Envelope, cmd_vel_to_joystick


class BackendError(RuntimeError):
    """A backend that cannot start; the text says why."""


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
