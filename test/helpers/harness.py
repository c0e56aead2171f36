"""Helpers for tests that drive a base from the test's own node."""


# The test's own node may drive a base it starts with these parameters (who may drive: INTERFACES.md).
HARNESS_DRIVES = {"allowed_cmd_publishers": ["lrm_test_harness"]}


def relay_commands(ros):
    """Pass mppi_controller's /cmd_vel_nav straight on to /cmd_vel from the test's node, in place of the
    safety monitor, for tests of the controller and the base alone (the base started with HARNESS_DRIVES)."""
    from geometry_msgs.msg import Twist

    from lrm_nav.io.ros import LIVE_QOS

    pub = ros.node.create_publisher(Twist, "/cmd_vel", LIVE_QOS)
    ros.node.create_subscription(Twist, "/cmd_vel_nav", pub.publish, LIVE_QOS)
    return pub
