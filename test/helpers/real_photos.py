"""Real photos for the semantic layer's tests (test/data/photos, test/data/SOURCES.md): the image, its
hand-drawn ground truth, and a depth image for it.

The photos have no depth, so each gets the depth a camera on the chair would measure if everything in view
were the ground plane (0.6 m up, pitched so that the photo's horizon row is level): every pixel below the
horizon lands where the ground behind it is, which is where the layer puts a class it cannot tell apart
from the ground. Pixels at or above the horizon have no return."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from lrm_nav.core.camera import R_BODY_OPTICAL, DepthCamera, Intrinsics, Pose3, rotation_rpy

PHOTOS = Path(__file__).resolve().parents[1] / "data" / "photos"
MODEL = Path(__file__).resolve().parents[1] / "data" / "models" / "ade20k_deeplabv3_mnv2" / "deeplabv3_mnv2_ade20k_150.onnx"
# name -> the row of the photo's horizon (where the ground meets the far background), read off the photo.
HORIZONS = {"milrem_trolley1": 60, "milrem_forest2": 300}
CAMERA_HEIGHT = 0.6  # m, the seat-rail cameras
HFOV_DEG = 70.0  # a phone camera's horizontal field of view, about

UNLABELLED, GROUND, OBSTACLE = 0, 1, 2


def photo(name: str) -> np.ndarray:
    """The photo as RGB (h, w, 3) uint8."""
    import cv2

    return cv2.imread(str(PHOTOS / f"{name}.jpg"), cv2.IMREAD_COLOR_RGB)


def hand_labels(name: str, shape) -> np.ndarray:
    """(h, w) int8: GROUND, OBSTACLE or UNLABELLED per pixel, from the photo's .labels.json (polygons drawn
    by hand; later ones win, "neither" clears)."""
    import cv2

    data = json.loads((PHOTOS / f"{name}.labels.json").read_text())
    out = np.zeros(shape[:2], np.int8)
    for key, code in (("ground", GROUND), ("obstacle", OBSTACLE), ("neither", UNLABELLED)):
        for polygon in data.get(key, []):
            cv2.fillPoly(out, [np.array(polygon, np.int32)], int(code))
    return out


def ground_camera(name: str, shape) -> tuple[DepthCamera, Intrinsics, np.ndarray]:
    """(camera on base_link, intrinsics, depth in metres with NaN at and above the horizon) for the photo."""
    h, w = shape[:2]
    intrinsics = Intrinsics.from_fov(w, h, math.radians(HFOV_DEG))
    pitch = math.atan((intrinsics.cy - HORIZONS[name]) / intrinsics.fy)
    camera = DepthCamera(Pose3.from_xyz_rpy((0.0, 0.0, CAMERA_HEIGHT), (0.0, pitch, 0.0)))
    v, u = np.mgrid[0:h, 0:w].astype(np.float64)
    rays = np.stack([(u - intrinsics.cx) / intrinsics.fx, (v - intrinsics.cy) / intrinsics.fy, np.ones_like(u)])
    down = -(rotation_rpy(0.0, pitch, 0.0) @ R_BODY_OPTICAL)[2] @ rays.reshape(3, -1)  # the ray's fall per unit depth
    with np.errstate(divide="ignore"):
        depth = np.where(down > 1e-6, CAMERA_HEIGHT / down, np.nan).reshape(h, w).astype(np.float32)
    return camera, intrinsics, depth


def cell_truth(camera, intrinsics, depth, truth, geometry, depth_range) -> tuple[np.ndarray, np.ndarray]:
    """Per cell of ``geometry`` (the chair at the origin): (ground, obstacle) masks of the cells that the
    hand labels call ground (90% of the cell's pixels, 20 at least) or obstacle (half of them); a cell on
    the edge of a drawn region (the rest unlabelled) is neither."""
    proj = camera.back_project(depth, intrinsics, Pose3.planar(0.0, 0.0, 0.0), depth_range)
    cells = proj.cells(geometry)
    codes = truth.reshape(-1)[proj.pixels]
    keep = cells >= 0
    n = geometry.width * geometry.height
    ground = np.bincount(cells[keep], codes[keep] == GROUND, n)
    obstacle = np.bincount(cells[keep], codes[keep] == OBSTACLE, n)
    total = np.bincount(cells[keep], minlength=n)
    with np.errstate(invalid="ignore", divide="ignore"):
        is_ground = (total >= 20) & (ground >= 0.9 * total)
        is_obstacle = (total >= 20) & (obstacle >= 0.5 * total)
    return is_ground.reshape(geometry.shape), is_obstacle.reshape(geometry.shape)
