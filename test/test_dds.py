"""The Fast DDS profile for camera-frame publishers: who gets it, that a user's own profile wins, what
it sets (test/integration/test_dds_profile.py: that it talks to a process without it)."""

import os
import xml.etree.ElementTree as ET

from lrm_nav.orchestration.dds import PROFILE_VARIABLES, frame_publisher_env, publishes_frames
from lrm_nav.orchestration.process import NodeProcess


def test_the_frame_publishers_get_the_profile_and_the_layers_do_not():
    assert publishes_frames("field_sim") and publishes_frames("bag_replay")
    assert not any(publishes_frames(n) for n in ("terrain_layer", "dynamic_layer", "risk_fusion", "mppi_controller"))
    sim = NodeProcess("field_sim").env
    layer = NodeProcess("terrain_layer").env
    profile = sim["FASTRTPS_DEFAULT_PROFILES_FILE"]
    assert profile.endswith("fastdds_camera_frames.xml") and os.path.isfile(profile)
    assert all(layer.get(v) == os.environ.get(v) for v in PROFILE_VARIABLES)


def test_a_profile_the_user_set_is_kept():
    env = frame_publisher_env({"FASTDDS_DEFAULT_PROFILES_FILE": "/etc/mine.xml"})
    assert env["FASTDDS_DEFAULT_PROFILES_FILE"] == "/etc/mine.xml"
    assert "FASTRTPS_DEFAULT_PROFILES_FILE" not in env


def test_the_profile_keeps_udp_on_loopback_and_sets_a_segment_a_frame_fits_in():
    root = ET.parse(frame_publisher_env({})["FASTRTPS_DEFAULT_PROFILES_FILE"]).getroot()
    ns = {"f": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    segment = int(root.find(".//f:transport_descriptor[f:type='SHM']/f:segment_size", ns).text)
    assert segment >= 4 * 640 * 480 * 3  # a few 640 x 480 rgb8 frames in flight per publisher
    whitelist = [a.text for a in root.findall(".//f:transport_descriptor[f:type='UDPv4']//f:address", ns)]
    assert whitelist == ["127.0.0.1"]
    assert root.find(".//f:participant/f:rtps/f:useBuiltinTransports", ns).text == "false"
