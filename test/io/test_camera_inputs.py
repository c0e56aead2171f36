"""Pairing a camera's depth and colour images: the newest complete pair wins, a late colour image still
pairs, and what is never taken is counted as dropped."""

import numpy as np
from builtin_interfaces.msg import Time

from lrm_nav.core.bounds import InputBounds
from lrm_nav.core.camera import Intrinsics
from lrm_nav.io.camera_inputs import CameraInputs
from lrm_nav.io.image_msg import camera_info_msg, image_msg
from lrm_nav.io.inputs import InputGuard


class _Status:
    def report(self, *args):
        pass


class _Node:
    """Stands in for the node: keeps each subscription's callback by topic."""

    def __init__(self):
        self.callbacks = {}

    def create_subscription(self, msg_type, topic, callback, qos):
        self.callbacks[topic] = callback

    subscription = create_subscription


def _stamp(seconds):
    return Time(sec=int(seconds), nanosec=int(round((seconds % 1) * 1e9)))


def _inputs():
    node = _Node()
    guard = InputGuard(_Status(), InputBounds(), "map")
    inputs = CameraInputs(node, guard, ["cam"], "color", sync_slop=0.01, image_qos="reliable")
    intrinsics = Intrinsics(fx=50.0, fy=50.0, cx=8.0, cy=6.0, width=16, height=12)
    node.callbacks["cam/color/camera_info"](camera_info_msg(intrinsics))
    return node, inputs


def _depth(node, t):
    node.callbacks["cam/depth/image_raw"](image_msg(np.full((12, 16), 1500, np.uint16), "16UC1", stamp=_stamp(t)))


def _color(node, t, value=0):
    node.callbacks["cam/color/image_raw"](image_msg(np.full((12, 16, 3), value, np.uint8), "rgb8", stamp=_stamp(t)))


def test_a_colour_image_a_frame_late_still_pairs_with_its_depth_image():
    node, inputs = _inputs()
    _depth(node, 1.00)
    _depth(node, 1.05)  # the next depth image is here before the first colour image
    _color(node, 1.00, value=7)
    frames = inputs.take()
    assert [f.stamp for f in frames] == [1.0]
    assert frames[0].image[0, 0, 0] == 7
    _color(node, 1.05, value=9)
    frames = inputs.take()
    assert [round(f.stamp, 3) for f in frames] == [1.05]
    assert frames[0].image[0, 0, 0] == 9
    assert inputs.take() == []  # each frame is handed out once
    assert inputs.dropped == 0


def test_the_newest_pair_wins_and_older_depth_images_count_as_dropped():
    node, inputs = _inputs()
    for t in (1.00, 1.05, 1.10):
        _depth(node, t)
        _color(node, t)
    frames = inputs.take()
    assert [round(f.stamp, 3) for f in frames] == [1.1]
    assert inputs.dropped == 2
    assert inputs.take() == []


def test_a_depth_image_with_no_partner_waits_and_then_falls_out_counted():
    node, inputs = _inputs()
    _depth(node, 1.00)
    assert inputs.take() == []
    _color(node, 2.00)  # no colour image within sync_slop of the depth image
    assert inputs.take() == []
    for t in (1.05, 1.10, 1.15):
        _depth(node, t)
    assert inputs.dropped == 1  # the queue keeps the newest three
    _color(node, 1.15)
    assert [round(f.stamp, 3) for f in inputs.take()] == [1.15]
    assert inputs.dropped == 3
