"""The cluster files in deploy/ stay in step with the study: the RayJob's entrypoint is a study command
whose sweeps name real parameters, and the image's and the cluster's Ray are the pinned one."""

import re
import shlex
from pathlib import Path

import yaml

from lrm_nav.study.sweep import check_setting, parse_sweep

ROOT = Path(__file__).resolve().parents[2]


def _pinned_ray() -> str:
    return re.search(r"^ray==(\S+)$", (ROOT / "requirements.txt").read_text(), re.M).group(1)


def test_the_rayjob_runs_a_valid_sweep_on_the_pinned_ray():
    job = yaml.safe_load((ROOT / "deploy" / "rayjob.yaml").read_text())
    assert job["kind"] == "RayJob"
    assert job["spec"]["rayClusterSpec"]["rayVersion"] == _pinned_ray()
    words = shlex.split(job["spec"]["entrypoint"])
    assert words[:3] == ["python", "-m", "lrm_nav.study"]
    assert words[words.index("--engine") + 1] == "ray" and words[words.index("--address") + 1] == "auto"
    sets = [words[i + 1] for i, w in enumerate(words) if w == "--set"]
    assert sets, "the example should show a sweep"
    grid = parse_sweep(sets)
    assert len(grid) > 1
    for setting in grid:
        check_setting(setting)  # raises for a key that is not a parameter of a node the study runs


def test_the_image_is_built_on_the_pinned_ray_from_the_repository_requirements():
    dockerfile = (ROOT / "deploy" / "Dockerfile").read_text()
    assert re.search(rf"^FROM rayproject/ray:{re.escape(_pinned_ray())}-py311$", dockerfile, re.M)
    assert "requirements/torch.txt" in dockerfile and "-r requirements.txt" in dockerfile
