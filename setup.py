import os
import sys
from glob import glob

from setuptools import find_packages, setup

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from lrm_nav.executables import console_scripts  # noqa: E402

package_name = "lrm_nav"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*"]),
    package_data={"lrm_nav.console": ["static/*"]},  # the console's page
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml") + glob("config/*.rviz") + glob("config/*.xml")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,  # numba caches its compiled loops beside the modules
    maintainer="lrm_nav team",
    maintainer_email="lrm-nav@example.org",
    description="Layered risk mapping and risk-aware MPPI navigation for an autonomous powered wheelchair",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        # One per executable, from the registry (lrm_nav/executables.py: stdlib only, safe to import here).
        "console_scripts": console_scripts(),
    },
)
