"""The README's commands: setup is idempotent, the demo writes its picture and shows the compounding risk."""

import os
import subprocess
from pathlib import Path

import cv2

from lrm_nav.demo import fusion_demo as demo

ROOT = Path(__file__).resolve().parents[1]


def test_demo_writes_the_panel_and_noisy_or_compounds(tmp_path, capsys):
    assert demo.main(["--out", str(tmp_path)]) == 0
    image = cv2.imread(str(tmp_path / "fusion_demo.png"))
    assert image is not None and image.shape[0] > 400 and image.shape[1] > 1000
    lines = {line.split()[0]: line.split() for line in capsys.readouterr().out.splitlines() if line}
    # Mud (55) on the ramp (50): 1 - 0.45 * 0.5 = 0.775 -> 78 under Noisy-OR, 55 under max.
    assert lines["noisy_or"][2] == "78"
    assert lines["max"][2] == "55"
    assert lines["none"][2] == "0"


def test_setup_twice_is_a_no_op():
    env = {**os.environ, "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    out = subprocess.run([str(ROOT / "scripts" / "setup")], capture_output=True, text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr
    again = subprocess.run([str(ROOT / "scripts" / "setup")], capture_output=True, text=True, env=env, timeout=60)
    assert again.returncode == 0, again.stderr
    assert "setup: .venv is up to date" in again.stdout
