"""Property-based tests (hypothesis): whatever a message holds, each parser either refuses it cleanly (its
InputRefused, with a cause) or gives a result that is finite and in range; and the core entry points they
feed keep their results finite and in range and never lose an obstacle (a lethal cell in, a lethal cell
out). Examples are bounded and drawn from a fixed seed in CI (test/conftest.py)."""

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from nav_msgs.msg import OccupancyGrid, Odometry
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import CameraInfo, Image, PointCloud2, PointField

from lrm_nav.core.bounds import InputBounds
from lrm_nav.core.grid import LETHAL, GridGeometry, resample

BOUNDS = InputBounds()
# Floats as a broken driver might send them: ordinary, tiny, huge, and not numbers at all.
WILD = st.one_of(st.floats(-100.0, 100.0), st.floats(allow_nan=True, allow_infinity=True, width=32),
                 st.sampled_from([0.0, -0.0, 1e-12, -1e-12, 1e30, -1e30, 1e300]))
SMALL = st.integers(0, 40)


def set_float(target, name, value, width=64):
    """Assign where rosidl allows it (float32 fields refuse values beyond float32)."""
    try:
        setattr(target, name, float(value))
    except (AssertionError, ValueError, TypeError):
        assume(False)


# Grids ---------------------------------------------------------------------------------------------------
@given(width=SMALL, height=SMALL, resolution=WILD, ox=WILD, oy=WILD, qz=WILD, qw=WILD, extra=st.integers(-3, 3),
       values=st.lists(st.integers(-128, 127), max_size=8), frame=st.sampled_from(["map", "odom", ""]))
def test_any_occupancy_grid_is_refused_or_sound(width, height, resolution, ox, oy, qz, qw, extra, values, frame):
    from lrm_nav.io.grid_msg import GridMessageError, grid_in_frame

    msg = OccupancyGrid()
    msg.header.frame_id = frame
    msg.info.width, msg.info.height = width, height
    set_float(msg.info, "resolution", resolution)
    set_float(msg.info.origin.position, "x", ox)
    set_float(msg.info.origin.position, "y", oy)
    set_float(msg.info.origin.orientation, "z", qz)
    set_float(msg.info.origin.orientation, "w", qw)
    n = max(0, width * height + extra)
    data = (values * (n // max(len(values), 1) + 1))[:n] if values else [0] * n
    msg.data = data
    try:
        risk, geometry = grid_in_frame(msg, "map", BOUNDS, 0.3)
    except GridMessageError as err:
        assert err.cause  # a fixed cause, for the one log line
        return
    assert frame == "map" and risk.shape == (height, width) == geometry.shape
    assert math.isfinite(geometry.origin_x) and geometry.resolution >= 0.3 * BOUNDS.min_resolution_ratio
    known = risk[np.isfinite(risk)]
    assert ((known >= 0) & (known <= 100)).all()
    # No obstacle lost: every lethal cell of the message is lethal in the array.
    assert int((np.asarray(data) == 100).sum()) == int((risk == LETHAL).sum())


@st.composite
def grids(draw, max_cells=20):
    rows, cols = draw(st.integers(1, max_cells)), draw(st.integers(1, max_cells))
    res = draw(st.sampled_from([0.05, 0.1, 0.15, 0.3, 0.45, 0.6, 1.0]))
    ox, oy = draw(st.floats(-5, 5)), draw(st.floats(-5, 5))
    cells = draw(st.lists(st.sampled_from([np.nan, 0.0, 20.0, 50.0, 80.0, 100.0]), min_size=rows * cols,
                          max_size=rows * cols))
    return np.array(cells, np.float32).reshape(rows, cols), GridGeometry(res, cols, rows, ox, oy)


@given(src=grids(), x=st.floats(-3, 3), y=st.floats(-3, 3), yaw=st.sampled_from([0.0, 0.0, 0.7]))
def test_resampling_keeps_values_in_range_and_every_obstacle(src, x, y, yaw):
    risk, geometry = src
    if yaw:
        geometry = GridGeometry(geometry.resolution, geometry.width, geometry.height, geometry.origin_x,
                                geometry.origin_y, yaw)
    window = GridGeometry.rolling_window(x, y, 6.0, 0.3)
    out = resample(risk, geometry, window)
    known = out[np.isfinite(out)]
    assert ((known >= 0) & (known <= 100)).all()
    # Every lethal source cell that lies wholly inside the window leaves a lethal cell where it is.
    rows, cols = np.nonzero(risk >= LETHAL)
    for r, c in zip(rows, cols):
        corners = np.array([[c, r], [c + 1, r], [c, r + 1], [c + 1, r + 1]], float) * geometry.resolution
        cy, sy = math.cos(geometry.origin_yaw), math.sin(geometry.origin_yaw)
        wx = geometry.origin_x + cy * corners[:, 0] - sy * corners[:, 1]
        wy = geometry.origin_y + sy * corners[:, 0] + cy * corners[:, 1]
        wc, wr = window.world_to_grid(wx, wy)
        if wc.min() < 0 or wr.min() < 0 or wc.max() > window.width or wr.max() > window.height:
            continue
        cells = out[int(math.floor(wr.min())): int(math.ceil(wr.max())), int(math.floor(wc.min())): int(math.ceil(wc.max()))]
        assert (cells >= LETHAL).any(), (r, c)


def test_resampling_a_grid_far_finer_than_its_window_is_refused_not_allocated():
    fine = GridGeometry(1e-6, 3, 3, 0.0, 0.0)
    with pytest.raises(ValueError, match="limit"):
        resample(np.full(fine.shape, 100.0, np.float32), fine, GridGeometry.rolling_window(0, 0, 10.0, 0.3))


@given(layers=st.lists(st.lists(st.sampled_from([np.nan, 0.0, 5.0, 35.0, 50.0, 80.0, 99.0, 100.0]), min_size=6,
                                max_size=6), min_size=1, max_size=5),
       method=st.sampled_from(["noisy_or", "max", "log_odds", "none"]), unknown=st.floats(0.0, 1.0),
       lethal=st.lists(st.booleans(), min_size=5, max_size=5))
def test_fusion_stays_in_range_and_keeps_obstacles_lethal(layers, method, unknown, lethal):
    from lrm_nav.core.fusion import FusionRule, fuse

    stack = np.array(layers, np.float32).reshape(len(layers), 2, 3)
    flags = lethal[: len(layers)]
    mu = fuse(stack, FusionRule(method, unknown_risk=unknown), lethal_layers=flags)
    assert np.isfinite(mu).all() and (mu >= 0).all() and (mu <= 1).all()
    for i, flag in enumerate(flags):
        if flag:
            assert (mu[stack[i] >= LETHAL] == 1.0).all()


# Poses, goals, commands ----------------------------------------------------------------------------------
@given(values=st.lists(WILD, min_size=9, max_size=9), frame=st.sampled_from(["map", "odom"]))
def test_any_odometry_is_refused_or_finite_and_within_the_bounds(values, frame):
    from lrm_nav.io.pose_msg import PoseMessageError, odometry_from_msg

    msg = Odometry()
    msg.header.frame_id = frame
    p, q, t = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    for target, name, value in zip((p, p, p, q, q, q, q, t.linear, t.angular), "xyzxyzwxz", values):
        set_float(target, name, value)
    try:
        (x, y, yaw), (v, w), pose3 = odometry_from_msg(msg, "map", BOUNDS)
    except PoseMessageError as err:
        assert err.cause
        return
    assert all(math.isfinite(a) for a in (x, y, yaw, v, w)) and np.isfinite(pose3.rotation).all()
    assert math.hypot(x, y) <= BOUNDS.max_coordinate and abs(v) <= BOUNDS.max_odom_speed
    assert abs(w) <= BOUNDS.max_odom_yaw_rate


@given(values=st.lists(WILD, min_size=4, max_size=4), chair=st.one_of(st.none(), st.tuples(st.floats(-50, 50),
                                                                                          st.floats(-50, 50))))
def test_any_goal_is_refused_or_near_enough(values, chair):
    from lrm_nav.io.pose_msg import PoseMessageError, goal_from_msg

    msg = PoseStamped()
    msg.header.frame_id = "map"
    set_float(msg.pose.position, "x", values[0])
    set_float(msg.pose.position, "y", values[1])
    set_float(msg.pose.orientation, "z", values[2])
    set_float(msg.pose.orientation, "w", values[3])
    try:
        x, y, yaw = goal_from_msg(msg, "map", BOUNDS, chair)
    except PoseMessageError:
        return
    assert math.isfinite(x) and math.isfinite(y) and math.isfinite(yaw)
    if chair is not None:
        assert math.hypot(x - chair[0], y - chair[1]) <= BOUNDS.max_goal_distance


@given(commands=st.lists(st.tuples(WILD, WILD), min_size=1, max_size=30))
def test_any_twist_stream_gives_wheel_commands_within_the_envelope(commands):
    from lrm_nav.core.q500m import CommandGate, DriveSettings

    gate = CommandGate(DriveSettings())
    e = gate.envelope
    for i, (v, w) in enumerate(commands):
        gate.accept(v, w, now=0.02 * i)
        wv, ww = gate.wheels(0.02 * i, 0.02)
        assert math.isfinite(wv) and math.isfinite(ww)
        assert -e.max_reverse_speed - 1e-9 <= wv <= e.max_speed + 1e-9 and abs(ww) <= e.max_yaw_rate + 1e-9


# Images, camera_info, clouds -------------------------------------------------------------------------------
ENCODINGS = ["16UC1", "32FC1", "mono8", "mono16", "8UC1", "rgb8", "bgr8", "bgra8", "yuv422", "", "16SC1"]


@given(encoding=st.sampled_from(ENCODINGS), width=st.integers(0, 24), height=st.integers(0, 24),
       step_extra=st.integers(-4, 8), data_extra=st.integers(-16, 16), big=st.booleans(),
       payload=st.binary(min_size=0, max_size=64), kind=st.sampled_from(["depth", "color", "labels"]))
def test_any_image_is_refused_or_decoded_in_range(encoding, width, height, step_extra, data_extra, big, payload, kind):
    from lrm_nav.io.image_msg import ImageMessageError, color_from_msg, depth_from_msg, labels_from_msg

    msg = Image()
    msg.encoding, msg.width, msg.height = encoding, width, height
    msg.is_bigendian = int(big)
    bytes_per = {"16UC1": 2, "mono16": 2, "32FC1": 4, "rgb8": 3, "bgr8": 3}.get(encoding, 1)
    msg.step = max(0, width * bytes_per + step_extra)
    n = max(0, msg.step * height + data_extra)
    msg.data = (payload * (n // max(len(payload), 1) + 1))[:n] if payload else bytes(n)
    parse = {"depth": depth_from_msg, "color": color_from_msg, "labels": labels_from_msg}[kind]
    try:
        image = parse(msg, BOUNDS)
    except ImageMessageError as err:
        assert err.cause
        return
    assert image.shape[:2] == (height, width)
    if kind == "depth":
        known = image[np.isfinite(image)]
        assert (known > 0).all() and not np.isinf(image).any()
    elif kind == "labels":
        assert (image >= 0).all()
    else:
        assert image.shape[2] == 3 and image.dtype == np.uint8


@given(k=st.lists(WILD, min_size=9, max_size=9), width=st.integers(0, 5000), height=st.integers(0, 5000))
def test_any_camera_info_is_refused_or_usable(k, width, height):
    from lrm_nav.io.image_msg import ImageMessageError, intrinsics_from_msg

    msg = CameraInfo()
    msg.width, msg.height = width, height
    try:
        msg.k = [float(v) for v in k]
    except (AssertionError, ValueError):
        assume(False)
    try:
        intrinsics = intrinsics_from_msg(msg, BOUNDS)
    except ImageMessageError:
        return
    assert intrinsics.fx > 0 and intrinsics.fy > 0 and math.isfinite(intrinsics.cx) and math.isfinite(intrinsics.cy)
    assert 0 < width * height <= BOUNDS.max_image_pixels


@given(names=st.lists(st.sampled_from(["x", "y", "z", "rgb", "intensity"]), min_size=0, max_size=5, unique=True),
       offsets=st.lists(st.integers(0, 40), min_size=5, max_size=5),
       types=st.lists(st.sampled_from([PointField.FLOAT32, PointField.FLOAT64, PointField.INT16, PointField.UINT8]),
                      min_size=5, max_size=5),
       point_step=st.integers(0, 48), width=st.integers(0, 12), height=st.integers(0, 3), row_extra=st.integers(-8, 8),
       data_extra=st.integers(-24, 24), payload=st.binary(min_size=1, max_size=48), big=st.booleans())
def test_any_point_cloud_is_refused_or_finite(names, offsets, types, point_step, width, height, row_extra, data_extra,
                                              payload, big):
    from lrm_nav.io.cloud_msg import CloudMessageError, points_from_cloud

    msg = PointCloud2()
    msg.header.frame_id = "map"
    msg.fields = [PointField(name=n, offset=o, datatype=t, count=1) for n, o, t in zip(names, offsets, types)]
    msg.point_step, msg.width, msg.height = point_step, width, height
    msg.row_step = max(0, width * point_step + row_extra)
    msg.is_bigendian = big
    n = max(0, msg.row_step * height + data_extra)
    msg.data = (payload * (n // len(payload) + 1))[:n]
    try:
        points = points_from_cloud(msg, BOUNDS)
    except CloudMessageError as err:
        assert err.cause
        return
    assert points.ndim == 2 and points.shape[1] == 3 and len(points) <= width * height
    assert np.isfinite(points).all()


# Mappers, the route, the controller ---------------------------------------------------------------------------
@st.composite
def depth_frames(draw):
    from lrm_nav.core.camera import Intrinsics

    w, h = draw(st.integers(2, 12)), draw(st.integers(2, 10))
    k = Intrinsics(draw(st.floats(1.0, 50.0)), draw(st.floats(1.0, 50.0)), draw(st.floats(-5, 15)),
                   draw(st.floats(-5, 15)), w, h)
    depth = np.array(draw(st.lists(st.sampled_from([np.nan, 0.0, -1.0, np.inf, 0.2, 0.5, 1.0, 2.5, 7.9, 9.0, 1e9]),
                                   min_size=w * h, max_size=w * h)), np.float32).reshape(h, w)
    labels = np.array(draw(st.lists(st.integers(0, 70000), min_size=w * h, max_size=w * h)), np.int32).reshape(h, w)
    pose = (draw(st.floats(-20, 20)), draw(st.floats(-20, 20)), draw(st.floats(-4, 4)))
    return k, depth, labels, pose


@given(frame=depth_frames(), pitch=st.floats(-1.6, 1.6))
def test_the_camera_layers_keep_their_values_whatever_the_frame(frame, pitch):
    from lrm_nav.core.camera import DepthCamera, Pose3
    from lrm_nav.core.grid import WindowSettings
    from lrm_nav.core.layers.dynamic import DynamicMapper, DynamicSettings
    from lrm_nav.core.layers.terrain import TerrainMapper, TerrainSettings
    from lrm_nav.io.config import load_cost_table

    k, depth, labels, (x, y, yaw) = frame
    camera = DepthCamera(Pose3.from_xyz_rpy([0.3, 0.0, 0.6], [0.0, pitch, 0.0]))
    base = Pose3.planar(x, y, yaw)
    table = load_cost_table()
    terrain = TerrainMapper(table, WindowSettings(), TerrainSettings())
    terrain.add_frame(camera, labels, depth, k, base, 0.0)
    risk, _ = terrain.window(x, y, 0.0)
    costs = set(np.unique(table.costs[np.isfinite(table.costs)]).tolist())
    assert set(np.unique(risk[np.isfinite(risk)]).tolist()) <= costs
    dynamic = DynamicMapper(WindowSettings(), DynamicSettings(min_points=1))
    dynamic.add_frame(camera, depth, k, base, 0.0)
    hazards, _ = dynamic.window(x, y, 0.0)
    assert set(np.unique(hazards[np.isfinite(hazards)]).tolist()) <= {0.0, 100.0}


@given(cells=st.lists(st.sampled_from([np.nan, 0.0, 0.2, 0.5, 0.8, 1.0]), min_size=12 * 10, max_size=12 * 10),
       start=st.tuples(st.floats(0.0, 3.6), st.floats(0.0, 3.0)), goal=st.tuples(st.floats(0.0, 3.6), st.floats(0.0, 3.0)))
def test_a_route_never_enters_the_inflation_of_an_obstacle(cells, start, goal):
    from lrm_nav.core.mppi.route import RouteSettings, blocked_cells, plan

    geometry = GridGeometry(0.3, 12, 10, 0.0, 0.0)
    mu = np.array(cells, np.float32).reshape(10, 12)
    route, cost_to_go = plan(mu, geometry, start, goal, 0.3, RouteSettings(), 1.0)
    if route is None:
        return
    blocked = blocked_cells(mu, geometry.resolution, 0.3)
    col, row = geometry.world_to_cell(route[:, 0], route[:, 1])
    assert not blocked[row, col].any()
    assert np.isfinite(cost_to_go.value).all()


@given(cells=st.lists(st.sampled_from([np.nan, 0.0, 0.3, 0.8, 1.0]), min_size=34 * 34, max_size=34 * 34),
       pose=st.tuples(st.floats(-4, 4), st.floats(-4, 4), st.floats(-4, 4)),
       velocity=st.tuples(st.floats(0.0, 0.8), st.floats(-0.8, 0.8)),
       goal=st.tuples(st.floats(-20, 20), st.floats(-20, 20)))
def test_the_controller_commands_within_its_limits_whatever_the_map(cells, pose, velocity, goal):
    from lrm_nav.core.mppi.controller import ControllerSettings, NavigationController, State
    from lrm_nav.core.mppi.optimizer import MPPISettings

    settings = ControllerSettings(mppi=MPPISettings(samples=64, horizon=12, noise_bank=0))
    controller = NavigationController(settings)
    window = GridGeometry.rolling_window(0.0, 0.0, 10.0, 0.3)
    controller.set_fused(np.array(cells, np.float32).reshape(34, 34), window)
    controller.set_goal(*goal)
    decision = controller.step(pose, velocity, 0.0)
    v, w = decision.command
    m = settings.mppi
    assert math.isfinite(v) and math.isfinite(w) and m.v_min <= v <= m.v_max and abs(w) <= m.w_max
    if decision.state is not State.ACTIVE:
        assert (v, w) == (0.0, 0.0)
