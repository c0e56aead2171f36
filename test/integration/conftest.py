"""Fixtures for tests that start node processes and talk to them over DDS as a user would."""

import itertools
import os

import pytest

from lrm_nav.io.spin import BackgroundNode
from lrm_nav.orchestration.process import NodeProcess

_domains = itertools.count()


@pytest.fixture
def ros_domain():
    """A ROS_DOMAIN_ID for this test alone, so node processes from other tests are never heard."""
    base = int(os.environ.get("ROS_DOMAIN_ID", "1"))
    return (base + 37 * next(_domains)) % 200 + 1


@pytest.fixture
def ros(ros_domain):
    """A test-side node in the test's domain, spun in the background."""
    harness = BackgroundNode("lrm_test_harness", domain_id=ros_domain)
    yield harness
    harness.close()


@pytest.fixture
def launch(ros_domain, tmp_path):
    """Start node processes by console script in the test's domain; all are stopped at teardown."""
    started = []

    def start(name, params_file=None, params=None):
        proc = NodeProcess(name, params_file=params_file, params=params,
                           env={"ROS_DOMAIN_ID": str(ros_domain), "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"},
                           log_path=tmp_path / f"{name}-{len(started)}.log")
        started.append(proc.start())
        return proc

    yield start
    for proc in started:
        proc.stop()
        print(f"---- {proc.name} log ----\n{proc.log()}")


