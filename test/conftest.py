"""Every test keeps DDS on loopback and, by default, in a ROS domain of its own run."""

import os

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 200 + 1))
