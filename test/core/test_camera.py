"""Back-projection through intrinsics, the mount and the chair's pose, by hand."""

import math

import numpy as np
import pytest

from lrm_nav.core.camera import (DepthCamera, DepthRange, Intrinsics, Pose3, cell_index, max_into_grid, rotation_quaternion,
                                 rotation_rpy)
from lrm_nav.core.grid import GridGeometry

K = Intrinsics(fx=100.0, fy=100.0, cx=2.0, cy=1.0, width=5, height=3)
RANGE = DepthRange(min_range=0.3, max_range=8.0)


def test_forward_camera_points_by_hand():
    camera = DepthCamera(Pose3.from_xyz_rpy([0.2, 0.0, 0.5], [0.0, 0.0, 0.0]))
    depth = np.full((3, 5), 2.0, dtype=np.float32)
    proj = camera.back_project(depth, K, Pose3.planar(0.0, 0.0, 0.0), RANGE)
    assert proj.mask.all()
    by_pixel = np.stack([proj.x, proj.y, proj.height], axis=1).reshape(3, 5, 3)
    # The principal point looks straight ahead: 2 m in front of the camera.
    np.testing.assert_allclose(by_pixel[1, 2], [2.2, 0.0, 0.5], atol=1e-6)
    # One pixel right of centre is to the chair's right (-y); one pixel down is lower (-z).
    np.testing.assert_allclose(by_pixel[1, 3], [2.2, -0.02, 0.5], atol=1e-6)
    np.testing.assert_allclose(by_pixel[2, 2], [2.2, 0.0, 0.48], atol=1e-6)
    np.testing.assert_allclose(proj.origin, [0.2, 0.0, 0.5])


def test_chair_pose_and_mount_yaw_compose():
    camera = DepthCamera(Pose3.from_xyz_rpy([0.0, 0.3, 0.5], [0.0, 0.0, math.pi / 2]))  # looking left
    depth = np.zeros((3, 5), dtype=np.float32)
    depth[1, 2] = 1.0
    chair = Pose3.planar(10.0, 5.0, math.pi / 2)  # the chair faces +y
    proj = camera.back_project(depth, K, chair, RANGE)
    assert proj.mask.sum() == 1
    # The chair's left is world -x: camera at (10 - 0.3, 5), seeing 1 m further along -x.
    np.testing.assert_allclose([proj.x[0], proj.y[0]], [8.7, 5.0], atol=1e-5)
    assert proj.height[0] == pytest.approx(0.5)


def test_pitched_down_camera_hits_the_ground():
    pitch = math.atan2(0.5, 2.0)  # aims at the ground 2 m ahead from 0.5 m up
    camera = DepthCamera(Pose3.from_xyz_rpy([0.0, 0.0, 0.5], [0.0, pitch, 0.0]))
    depth = np.zeros((3, 5), dtype=np.float32)
    depth[1, 2] = math.hypot(2.0, 0.5)
    proj = camera.back_project(depth, K, Pose3.planar(0.0, 0.0, 0.0), RANGE)
    np.testing.assert_allclose([proj.x[0], proj.y[0]], [2.0, 0.0], atol=1e-5)
    assert proj.height[0] == pytest.approx(0.0, abs=1e-5)


def test_invalid_depth_is_dropped():
    camera = DepthCamera(Pose3.from_xyz_rpy([0, 0, 0.5], [0, 0, 0]))
    depth = np.array([[0.0, np.nan, np.inf, 0.2, 0.3], [8.0, 8.01, 1.0, -1.0, 5.0], [1, 1, 1, 1, 1]],
                     dtype=np.float32)
    proj = camera.back_project(depth, K, Pose3.planar(0, 0, 0), RANGE)
    assert proj.mask[0].tolist() == [False, False, False, False, True]
    assert proj.mask[1].tolist() == [True, False, True, False, True]
    assert len(proj.x) == proj.mask.sum()
    with pytest.raises(ValueError, match="does not match camera_info"):
        camera.back_project(np.ones((4, 5), np.float32), K, Pose3.planar(0, 0, 0), RANGE)


def test_rotations():
    np.testing.assert_allclose(rotation_rpy(0, 0, math.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(rotation_rpy(0, math.pi / 2, 0) @ [1, 0, 0], [0, 0, -1], atol=1e-12)
    q = (0.0, 0.0, math.sin(0.3), math.cos(0.3))
    np.testing.assert_allclose(rotation_quaternion(*q), rotation_rpy(0, 0, 0.6), atol=1e-12)


def test_cell_index_and_max_into_grid():
    g = GridGeometry(1.0, 3, 2)
    cells = cell_index(g, np.array([0.5, 0.6, 2.5, 9.0, -0.1], np.float32), np.array([0.5, 0.4, 1.5, 0.5, 0.5], np.float32))
    assert cells.tolist() == [0, 0, 5, -1, -1]
    out = max_into_grid(g, cells, np.array([10.0, 40.0, 5.0, 100.0, 100.0]))
    assert out[0, 0] == 40.0 and out[1, 2] == 5.0
    assert np.isnan(out).sum() == 4  # the point at x = 9 is off the grid
