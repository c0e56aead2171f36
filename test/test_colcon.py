"""colcon builds the package (ament_python) into the layout that `ros2 run` and `ros2 launch` use on a
Jazzy install, and an executable runs from there."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

from lrm_nav.executables import EXECUTABLES
from lrm_nav.orchestration.process import wait_for

ROOT = Path(__file__).resolve().parents[1]
COLCON = Path(sys.executable).parent / "colcon"


def source_tree(dst: Path) -> None:
    """The package's tracked files (a clone's content) at ``dst``."""
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for name in files:
        target = dst / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, target)


def test_colcon_build_gives_the_ros_install_layout_and_the_executables_run(tmp_path):
    source_tree(tmp_path / "src" / "lrm_nav")
    build = subprocess.run([str(COLCON), "build", "--packages-select", "lrm_nav"], cwd=tmp_path,
                           capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    install = tmp_path / "install" / "lrm_nav"
    for name in (*EXECUTABLES, "lrm_nav_bringup"):
        assert os.access(install / "lib" / "lrm_nav" / name, os.X_OK), name
    share = install / "share" / "lrm_nav"
    assert (share / "package.xml").is_file()
    assert (install / "share" / "ament_index" / "resource_index" / "packages" / "lrm_nav").is_file()
    assert {p.name for p in (ROOT / "config").glob("*.yaml")} <= {p.name for p in (share / "config").iterdir()}
    assert (share / "launch" / "lrm_nav.launch.py").is_file()
    assert (share / "config" / "lrm_nav.rviz").is_file()
    assert (share / "config" / "fastdds_camera_frames.xml").is_file()  # the frame publishers' DDS profile

    # As `source install/setup.bash` would set them: the installed package, not this source tree.
    site = next((install / "lib").glob("python3*/site-packages"))
    env = {**os.environ, "PYTHONPATH": str(site), "AMENT_PREFIX_PATH": str(install),
           "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    where = subprocess.run([sys.executable, "-c", "import lrm_nav.io.paths as p; print(p.__file__); "
                            "print(p.config_path('risk_fusion.yaml'))"], env=env, capture_output=True, text=True,
                           cwd=tmp_path)
    assert where.stdout.split() == [str(site / "lrm_nav" / "io" / "paths.py"), str(share / "config" / "risk_fusion.yaml")]
    helped = subprocess.run([str(install / "lib" / "lrm_nav" / "risk_fusion"), "--help"], env=env,
                            capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert helped.returncode == 0 and "stale_timeout" in helped.stdout, helped.stderr
    # A node from the installed path, with its installed params file.
    log = tmp_path / "node.log"
    with log.open("w") as out:
        node = subprocess.Popen([str(install / "lib" / "lrm_nav" / "risk_fusion"), "--ros-args", "--params-file",
                                 str(share / "config" / "risk_fusion.yaml")], env=env, stdout=out,
                                stderr=subprocess.STDOUT, cwd=tmp_path)
        try:
            assert wait_for(lambda: "fusing slope" in log.read_text(), 30.0), log.read_text()
        finally:
            node.terminate()
            node.wait(10)
