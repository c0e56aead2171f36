"""The Fast DDS profile a process that publishes camera frames runs with (``config/fastdds_camera_frames.xml``).

Fast DDS hands a message to a subscriber on the same machine through the publisher's shared-memory
segment, 0.5 MB by default; a 640 x 480 colour image is 0.9 MB. With the default, ``terrain_layer``
received about two thirds of a 20 Hz colour stream while it ran inference; with the profile's 16 MB
segment, every frame (``scripts/bench_layers``). The segment is the publisher's, so the profile goes to
the frame publishers (camera drivers, ``field_sim``, ``bag_replay``), not to the layers.
"""

from __future__ import annotations

from collections.abc import Mapping

from lrm_nav.io.paths import config_path

PROFILE_NAME = "fastdds_camera_frames.xml"
# Fast DDS 2 (ROS 2 Jazzy) reads the first, Fast DDS 3 the second.
PROFILE_VARIABLES = ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE")


def publishes_frames(executable: str) -> bool:
    """Whether ``executable`` publishes camera images, or may (bag_replay: whatever its bag holds), by its
    topics in ``lrm_nav.executables``."""
    from lrm_nav.executables import TOPICS

    return any(t.direction == "out" and t.type in ("sensor_msgs/msg/Image", "<its type>")
               for t in TOPICS.get(executable, ()))


def frame_publisher_env(env: Mapping[str, str]) -> dict[str, str]:
    """``env`` with the camera-frames profile, unless it names a Fast DDS profile of its own already."""
    env = dict(env)
    if not any(env.get(name) for name in PROFILE_VARIABLES):
        profile = str(config_path(PROFILE_NAME))
        env.update({name: profile for name in PROFILE_VARIABLES})
    return env
