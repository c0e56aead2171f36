"""OccupancyGrid <-> arrays, and the validation that protects every node."""

import math

import numpy as np
import pytest
from nav_msgs.msg import OccupancyGrid, Odometry

from lrm_nav.core.grid import GridGeometry
from lrm_nav.io.grid_msg import GridMessageError, grid_from_msg, msg_from_grid
from lrm_nav.io.pose_msg import PoseMessageError, goal_from_msg, odometry_from_msg, pose_from_odometry


def test_round_trip_keeps_values_unknowns_and_geometry():
    g = GridGeometry(0.3, 3, 2, origin_x=-1.5, origin_y=2.1, origin_yaw=0.4)
    risk = np.array([[0.0, 50.0, np.nan], [100.0, 12.4, 12.6]], dtype=np.float32)
    msg = msg_from_grid(risk, g, "map")
    assert msg.header.frame_id == "map"
    assert list(msg.data) == [0, 50, -1, 100, 12, 13]  # row-major, cell (0,0) first
    back, g2 = grid_from_msg(msg)
    assert g2.shape == (2, 3)
    assert g2.resolution == pytest.approx(0.3)
    assert (g2.origin_x, g2.origin_y) == pytest.approx((-1.5, 2.1))
    assert g2.origin_yaw == pytest.approx(0.4)
    assert np.isnan(back[0, 2])
    assert back[1, 0] == 100.0


def make_msg(width=2, height=2, data=None, resolution=0.3):
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.info.resolution = resolution
    msg.info.width = width
    msg.info.height = height
    msg.info.origin.orientation.w = 1.0
    msg.data = [0] * (width * height) if data is None else data
    return msg


def test_wrong_data_length_is_rejected_with_the_reason():
    with pytest.raises(GridMessageError, match=r"grid data length wrong: 3 cells of data for 2 x 2"):
        grid_from_msg(make_msg(data=[0, 0, 0]))


@pytest.mark.parametrize("resolution", [0.0, -0.3, math.nan])
def test_non_positive_resolution_is_rejected(resolution):
    with pytest.raises(GridMessageError, match="grid resolution unusable"):
        grid_from_msg(make_msg(resolution=resolution))


def test_values_outside_the_range_are_rejected():
    with pytest.raises(GridMessageError, match="outside -1..100"):
        grid_from_msg(make_msg(data=[0, 101, 0, 0]))
    with pytest.raises(GridMessageError, match="outside -1..100"):
        grid_from_msg(make_msg(data=[0, -5, 0, 0]))


def test_tilted_grid_is_rejected():
    msg = make_msg()
    msg.info.origin.orientation.x = 0.3
    msg.info.origin.orientation.w = 0.95
    with pytest.raises(GridMessageError, match="roll or pitch"):
        grid_from_msg(msg)


@pytest.mark.parametrize("width,height", [(0, 0), (0, 34), (34, 0)])
def test_an_empty_grid_is_refused(width, height):
    # 0 == 0 * 0 once passed the length check: a 0 x 0 static grid then replaced the held static map.
    with pytest.raises(GridMessageError, match="empty grid") as err:
        grid_from_msg(make_msg(width=width, height=height, data=[]))
    assert err.value.cause == "empty grid"


def test_a_grid_far_finer_than_the_node_is_refused_before_it_is_read():
    # One cell at 1e-12 m used to be resampled with (34, 34, k, k) samples, k = 3e11: TiB.
    msg = make_msg(resolution=1e-12)
    with pytest.raises(GridMessageError, match="grid too fine"):
        grid_from_msg(msg, node_resolution=0.3)
    assert grid_from_msg(make_msg(resolution=0.0375), node_resolution=0.3)[0].shape == (2, 2)  # 0.3 / 8: fine
    big = make_msg(width=3000, height=2000, data=b"")
    with pytest.raises(GridMessageError, match="grid too large"):
        grid_from_msg(big)


def test_odometry_frame_and_values_are_checked():
    msg = Odometry()
    msg.header.frame_id = "map"
    msg.pose.pose.position.x = 1.0
    msg.pose.pose.orientation.z = math.sin(0.25)
    msg.pose.pose.orientation.w = math.cos(0.25)
    assert pose_from_odometry(msg, "map") == pytest.approx((1.0, 0.0, 0.5))
    msg.header.frame_id = "odom"
    with pytest.raises(PoseMessageError, match="frame 'odom', expected world_frame 'map'"):
        pose_from_odometry(msg, "map")
    msg.header.frame_id = "map"
    msg.pose.pose.position.y = math.nan
    with pytest.raises(PoseMessageError, match="NaN"):
        pose_from_odometry(msg, "map")


def test_grid_in_frame_refuses_another_frame_with_its_cause():
    from lrm_nav.io.grid_msg import grid_in_frame

    msg = make_msg()
    assert grid_in_frame(msg, "map")[0].shape == (2, 2)
    msg.header.frame_id = "odom"
    with pytest.raises(GridMessageError) as err:
        grid_in_frame(msg, "map")
    assert err.value.cause == "grid in the wrong frame" and "frame 'odom', expected world_frame 'map'" in str(err.value)


def test_odometry_faster_than_twice_the_envelope_is_refused():
    # A twist of 1e6 m/s was taken as MPPI's start speed.
    msg = Odometry()
    msg.header.frame_id = "map"
    msg.pose.pose.orientation.w = 1.0
    msg.twist.twist.linear.x = 1.2
    assert odometry_from_msg(msg, "map")[1] == (1.2, 0.0)
    msg.twist.twist.linear.x = 1e6
    with pytest.raises(PoseMessageError) as err:
        odometry_from_msg(msg, "map")
    assert err.value.cause == "odometry speed beyond the envelope"


@pytest.mark.parametrize("x,chair,cause", [(1e300, None, "goal too far"), (5000.0, (0.0, 0.0), "goal too far"),
                                           (math.inf, None, "goal not finite")])
def test_a_goal_too_far_to_plan_for_is_refused(x, chair, cause):
    # A goal 1e300 m away made every rollout's terminal cost NaN: zero commands while "tracking the route".
    from geometry_msgs.msg import PoseStamped

    msg = PoseStamped()
    msg.header.frame_id = "map"
    msg.pose.orientation.w = 1.0
    msg.pose.position.x = 900.0
    assert goal_from_msg(msg, "map", chair=(0.0, 0.0))[0] == 900.0
    msg.pose.position.x = x
    with pytest.raises(PoseMessageError) as err:
        goal_from_msg(msg, "map", chair=chair)
    assert err.value.cause == cause
