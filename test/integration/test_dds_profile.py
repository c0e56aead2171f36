"""A frame publisher with the camera-frames Fast DDS profile and a subscriber without it still talk (over
loopback, in the test's domain) and a whole 640 x 480 frame arrives."""

import os
import subprocess
import sys

from lrm_nav.orchestration.dds import frame_publisher_env

PUBLISH = """
import sys, time, numpy as np, rclpy
from sensor_msgs.msg import Image
from lrm_nav.io.camera_inputs import IMAGE_RELIABLE_QOS
from lrm_nav.io.image_msg import image_msg
rclpy.init()
node = rclpy.create_node("frames_out")
pub = node.create_publisher(Image, "/cam/color/image_raw", IMAGE_RELIABLE_QOS)
frame = image_msg(np.full((480, 640, 3), 7, np.uint8), "rgb8")
end = time.monotonic() + 20.0
while time.monotonic() < end:
    pub.publish(frame)
    rclpy.spin_once(node, timeout_sec=0.05)
"""


def test_a_publisher_with_the_profile_reaches_a_subscriber_without_it(ros, ros_domain):
    from sensor_msgs.msg import Image

    from lrm_nav.io.camera_inputs import IMAGE_RELIABLE_QOS
    from lrm_nav.orchestration.process import wait_for

    got = []
    ros.node.create_subscription(Image, "/cam/color/image_raw", got.append, IMAGE_RELIABLE_QOS)
    publisher = subprocess.Popen([sys.executable, "-c", PUBLISH], env=frame_publisher_env({**os.environ, "ROS_DOMAIN_ID": str(ros_domain),
                                                              "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}))
    try:
        assert wait_for(lambda: len(got) >= 3, 15.0), "no frame from the publisher with the profile"
    finally:
        publisher.kill()
        publisher.wait()
    assert got[-1].width == 640 and bytes(got[-1].data[:3]) == b"\x07\x07\x07"
