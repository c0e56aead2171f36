"""PLY files (ascii and binary, as RTAB-Map exports) and PointCloud2 messages."""

import numpy as np
import pytest

from lrm_nav.io.cloud_msg import CloudMessageError, cloud_from_points, points_from_cloud
from lrm_nav.io.ply import PlyError, read_ply_points, write_ply_points

POINTS = np.array([[0.5, 1.5, 0.2], [-3.25, 2.0, 1.0], [10.0, -4.0, 0.0]])


@pytest.mark.parametrize("binary", [True, False])
def test_ply_round_trip(tmp_path, binary):
    path = write_ply_points(tmp_path / "map.ply", POINTS, binary=binary)
    np.testing.assert_allclose(read_ply_points(path), POINTS, atol=1e-6)


def test_rtabmap_style_ply_with_colours_normals_and_faces(tmp_path):
    # Vertices carry colour and normals (doubles, big-endian), followed by a face list.
    dtype = np.dtype([("x", ">f8"), ("y", ">f8"), ("z", ">f8"), ("nx", ">f4"), ("ny", ">f4"), ("nz", ">f4"),
                      ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    table = np.zeros(3, dtype)
    table["x"], table["y"], table["z"] = POINTS.T
    table["red"] = 255
    header = ("ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
              "property double z\nproperty float nx\nproperty float ny\nproperty float nz\nproperty uchar red\n"
              "property uchar green\nproperty uchar blue\nelement face 1\nproperty list uchar int vertex_indices\n"
              "end_header\n").encode()
    face = bytes([3]) + np.array([0, 1, 2], ">i4").tobytes()
    path = tmp_path / "rtabmap.ply"
    path.write_bytes(header + table.tobytes() + face)
    np.testing.assert_allclose(read_ply_points(path), POINTS)


def test_bad_ply_files(tmp_path):
    with pytest.raises(PlyError, match="not found"):
        read_ply_points(tmp_path / "none.ply")
    (tmp_path / "junk.ply").write_bytes(b"hello")
    with pytest.raises(PlyError, match="not a PLY"):
        read_ply_points(tmp_path / "junk.ply")
    path = write_ply_points(tmp_path / "cut.ply", POINTS)
    path.write_bytes(path.read_bytes()[:-5])
    with pytest.raises(PlyError, match="truncated"):
        read_ply_points(path)


def test_cloud_round_trip_and_nan_points():
    points = np.vstack([POINTS, [[np.nan, 0, 0]]])
    msg = cloud_from_points(points, "map")
    np.testing.assert_allclose(points_from_cloud(msg), POINTS, atol=1e-6)


def test_bad_clouds():
    msg = cloud_from_points(POINTS, "map")
    msg.fields = msg.fields[:2]
    with pytest.raises(CloudMessageError, match="no field"):
        points_from_cloud(msg)
    msg = cloud_from_points(POINTS, "map")
    msg.data = msg.data[:-4]
    with pytest.raises(CloudMessageError, match="cloud data length wrong"):
        points_from_cloud(msg)
