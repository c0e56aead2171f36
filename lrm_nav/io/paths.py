"""Where the package's installed files (config/) are, whether installed by colcon, pip or editable."""

from __future__ import annotations

import copy
import functools
import sys
from pathlib import Path

import yaml


def config_path(name: str) -> Path:
    """``config/<name>`` of lrm_nav: the ament share folder, else the venv's share, else the source tree."""
    candidates = []
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

        try:
            candidates.append(Path(get_package_share_directory("lrm_nav")) / "config" / name)
        except (PackageNotFoundError, LookupError, ValueError, OSError):  # OSError: no AMENT_PREFIX_PATH
            pass
    except ImportError:
        pass
    candidates.append(Path(sys.prefix) / "share" / "lrm_nav" / "config" / name)
    candidates.append(Path(__file__).resolve().parents[2] / "config" / name)
    for path in candidates:
        if path.is_file():
            return path
    return candidates[-1]


def read_config(name: str):
    """``config/<name>`` parsed as YAML (a fresh copy each call; parsed once per process)."""
    return copy.deepcopy(_parsed(config_path(name)))


@functools.lru_cache(maxsize=16)
def _parsed(path: Path):
    return yaml.load(path.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
