"""Every test keeps DDS on loopback and, by default, in a ROS domain of its own run."""

import os

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 200 + 1))

# Property-based tests: a bounded number of examples from a fixed seed (derandomize), the same in CI and
# here; HYPOTHESIS_PROFILE=explore searches further.
from hypothesis import HealthCheck, settings  # noqa: E402

settings.register_profile("ci", max_examples=60, derandomize=True, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.register_profile("explore", max_examples=2000, deadline=None,
                          suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def pytest_collection_modifyitems(config, items):
    """Tests under test/integration/ start node processes over DDS: marked ``integration`` so that
    ``-m "not integration and not slow"`` runs the fast ones (core, io, sim, study) alone."""
    import pytest

    for item in items:
        if "integration" in item.path.parts:
            item.add_marker(pytest.mark.integration)
