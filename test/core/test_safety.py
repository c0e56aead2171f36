"""The safety monitor's rules on depth frames of a wall ahead (INTERFACES.md, "Safety")."""

import math

import numpy as np
import pytest

from lrm_nav.core.camera import Intrinsics
from lrm_nav.core.safety import (SafetyMonitor, SafetySettings, SafetyState, in_frame, outline_distance,
                                 poses_along)
from lrm_nav.core.settings import CameraMount, CameraRig

INTRINSICS = Intrinsics.from_fov(64, 48, math.radians(90.0))
# A level camera 0.3 m ahead of the axle: a wall at x = X in front is depth X - 0.3 at every pixel.
RIG = CameraRig(cameras=("camera",), mounts={"camera": CameraMount((0.3, 0.0, 0.6), (0.0, 0.0, 0.0))})
FRONT = 0.55  # the Q500M outline's front edge on base_link


def monitor(**kwargs) -> SafetyMonitor:
    m = SafetyMonitor(SafetySettings(rig=RIG), **kwargs)
    m.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0)
    return m


def wall(x: float) -> np.ndarray:
    return np.full((INTRINSICS.height, INTRINSICS.width), x - 0.3, np.float32)


def test_no_depth_is_never_a_clear_way():
    m = monitor()
    verdict = m.check(0.5, 0.0, 0.0)
    assert (verdict.v, verdict.w, verdict.state) == (0.0, 0.0, SafetyState.STALE)
    m.add_depth("camera", wall(5.0), INTRINSICS, 0.0)
    assert m.check(0.5, 0.0, 0.1).state is SafetyState.CLEAR
    m.set_odometry(0.7, (0.0, 0.0, 0.0), 0.0)
    assert m.check(0.5, 0.0, 0.7).state is SafetyState.STALE  # the camera fell silent
    # A frame with no return anywhere (blinded, or something nearer than min_range) is no clear way either.
    m.add_depth("camera", np.full_like(wall(5.0), np.nan), INTRINSICS, 0.7)
    assert m.check(0.5, 0.0, 0.7).state is SafetyState.STALE
    m.add_depth("camera", np.zeros_like(wall(5.0)), INTRINSICS, 0.7)
    assert m.check(0.5, 0.0, 0.7).v == 0.0


def test_zones_scale_the_command_down_as_the_wall_comes_nearer():
    m = monitor()
    m.add_depth("camera", wall(6.0), INTRINSICS, 0.0)
    assert m.check(0.8, 0.0, 0.0).nearest_m == math.inf  # beyond watch_distance: not kept
    m.add_depth("camera", wall(3.0), INTRINSICS, 0.0)
    far = m.check(0.8, 0.2, 0.0)
    assert (far.state, far.v, far.w) == (SafetyState.CLEAR, 0.8, 0.2)
    assert far.nearest_m == pytest.approx(3.0 - FRONT, abs=0.02)

    m.add_depth("camera", wall(2.0), INTRINSICS, 0.0)  # 1.45 m ahead: 0.8 m/s would reach it in 1.8 s
    near = m.check(0.8, 0.0, 0.0)
    assert near.state is SafetyState.CLEAR
    m.add_depth("camera", wall(1.5), INTRINSICS, 0.0)  # 0.95 m: 0.8 m/s reaches it in 1.2 s
    approach = m.check(0.8, 0.0, 0.0)
    assert approach.state is SafetyState.APPROACH
    # Slowed until the outline, moving at the new speed, meets the wall no sooner than time_to_collision.
    assert approach.v * 1.5 <= 0.95 + 0.05 and approach.v > 0.4
    assert approach.scale == pytest.approx(approach.v / 0.8)

    m.add_depth("camera", wall(1.2), INTRINSICS, 0.0)  # 0.65 m: inside the slowdown zone
    slow = m.check(0.25, 0.0, 0.0)
    assert slow.state is SafetyState.SLOWDOWN and slow.v == 0.25
    assert m.check(0.8, 0.0, 0.0).v <= 0.3 + 1e-9

    m.add_depth("camera", wall(0.65), INTRINSICS, 0.0)  # 0.10 m: the stop zone
    stop = m.check(0.5, 0.5, 0.0)
    assert (stop.state, stop.v, stop.w) == (SafetyState.STOP, 0.0, 0.0)  # turning swings a corner nearer


def test_points_follow_the_chair_between_frames():
    m = monitor()
    m.add_depth("camera", wall(2.0), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    m.set_odometry(0.2, (1.35, 0.0, 0.0), 0.0)  # the chair drove 1.35 m on: the wall is 0.10 m ahead now
    verdict = m.check(0.3, 0.0, 0.2)
    assert verdict.state is SafetyState.STOP
    assert verdict.nearest_m == pytest.approx(2.0 - 1.35 - FRONT, abs=0.01)


def test_emergency_stop_latches_until_reset():
    m = monitor()
    m.add_depth("camera", wall(6.0), INTRINSICS, 0.0)
    assert m.set_estop(True) is True
    assert m.check(0.5, 0.0, 0.0).state is SafetyState.ESTOP
    ok, why = m.reset_estop()
    assert not ok and "still true" in why  # the button is still pressed
    m.set_estop(False)
    verdict = m.check(0.5, 0.0, 0.0)
    assert (verdict.state, verdict.v) == (SafetyState.ESTOP, 0.0)  # released: still latched
    assert m.reset_estop()[0]
    assert m.check(0.5, 0.0, 0.0).state is SafetyState.CLEAR


def test_lost_localisation_and_tilt():
    m = monitor(use_imu=True)
    m.add_depth("camera", wall(6.0), INTRINSICS, 0.0)
    assert m.check(0.5, 0.0, 0.0).state is SafetyState.STALE  # an IMU is configured but silent
    m.set_tilt(0.0, 0.0, math.radians(6.0))
    slow = m.check(0.6, 0.0, 0.0)
    assert slow.state is SafetyState.SLOWDOWN and slow.v == pytest.approx(0.3)
    m.set_tilt(0.0, math.radians(-9.0), 0.0)
    tilt = m.check(0.6, 0.0, 0.0)
    assert (tilt.state, tilt.v) == (SafetyState.TILT, 0.0)
    m.set_tilt(0.0, 0.0, 0.0)
    m.set_odometry(0.0, (0.0, 0.0, 0.0), 2.5)
    assert m.check(0.5, 0.0, 0.0).state is SafetyState.LOST  # the pose is too uncertain
    m.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0)
    assert m.check(0.5, 0.0, 0.0).state is SafetyState.CLEAR
    assert m.check(0.5, 0.0, 0.6).state in (SafetyState.LOST, SafetyState.STALE)  # everything went quiet


def test_reversing_is_slow_and_a_bad_command_is_zero():
    m = monitor()
    m.add_depth("camera", wall(6.0), INTRINSICS, 0.0)
    back = m.check(-0.3, 0.0, 0.0)
    assert back.state is SafetyState.SLOWDOWN and back.v == pytest.approx(-0.3)
    assert m.check(float("nan"), 0.0, 0.0).v == 0.0


def test_outline_distance_and_arcs():
    outline = (1.1, 0.62, 0.0)
    points = np.array([[0.55, 0.0], [1.55, 0.0], [0.0, 0.81], [0.85, 0.71], [0.0, 0.0]])
    assert outline_distance(points, outline) == pytest.approx([0.0, 1.0, 0.5, 0.5, 0.0])
    quarter = poses_along(1.0, 1.0, np.array([math.pi / 2]))[0]
    assert quarter == pytest.approx([1.0, 1.0, math.pi / 2])


def test_a_chair_too_fast_to_stop_short_of_an_obstacle_is_stopped_hard():
    # A wall 0.4 m ahead of the outline, outside the stop zone: slow enough, a creeping command passes ...
    m = monitor()
    m.add_depth("camera", wall(FRONT + 0.4), INTRINSICS, 0.0)
    m.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0, velocity=(0.1, 0.0))
    assert m.check(0.1, 0.0, 0.0).state is not SafetyState.STOP
    # ... but at 0.8 m/s the chair runs 0.12 m in the reaction time and 0.16 m more braking at 2 m/s^2,
    # to 0.12 m from the wall: into the stop zone (0.15 m), whatever it is told now. A protective stop
    # (the base brakes at emergency_decel).
    m.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0, velocity=(0.8, 0.0))
    verdict = m.check(0.2, 0.0, 0.0)
    assert (verdict.state, verdict.v, verdict.protective) == (SafetyState.STOP, 0.0, True)
    assert "cannot stop short" in verdict.reason


def test_points_out_of_every_cameras_view_are_remembered_for_a_while():
    m = monitor()
    m.add_depth("camera", wall(1.2), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    # The chair turns 90 degrees left: the wall is now on its right, where the camera does not look, and
    # the new frame sees open space ahead.
    m.set_odometry(0.1, (0.0, 0.0, math.pi / 2), 0.0)
    m.add_depth("camera", wall(3.0), INTRINSICS, 0.1, pose=(0.0, 0.0, math.pi / 2))
    def old_wall(points):  # world x = 1.2, now on the chair's right: y about -1.2 (the new wall is at x 3)
        return (points[:, 0] < 2.0) & (points[:, 1] < -0.5)

    assert old_wall(m.points()[0]).sum() > 10  # out of view on the right: kept
    m.set_odometry(1.3, (0.0, 0.0, math.pi / 2), 0.0)
    m.add_depth("camera", wall(3.0), INTRINSICS, 1.3, pose=(0.0, 0.0, math.pi / 2))
    assert not old_wall(m.points()[0]).any()  # after memory (1 s) they are gone
    # Points the camera sees again are its newest frame's, not remembered ones.
    m.set_odometry(1.4, (0.0, 0.0, 0.0), 0.0)
    m.add_depth("camera", wall(3.0), INTRINSICS, 1.4, pose=(0.0, 0.0, 0.0))
    m.add_depth("camera", wall(2.5), INTRINSICS, 1.5, pose=(0.0, 0.0, 0.0))
    ahead = m.points()[0]
    ahead = ahead[np.abs(ahead[:, 1]) < 1.0]
    assert len(ahead) and ahead[:, 0].max() < 2.6  # the wall at 3 m, in view and gone now, is not remembered


def test_a_point_under_the_cameras_view_is_remembered_not_forgotten():
    # The level camera's lowest row dips 36.9 degrees: from 0.6 m up it reaches the band's foot (0.1 m)
    # 0.67 m out. A wall seen 0.9 m ahead, then the chair 0.4 m on: the wall's foot is 0.5 m from the
    # camera, under its view, so the new frame (open space) cannot say it is gone.
    m = monitor()
    m.add_depth("camera", wall(1.2), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    m.set_odometry(0.1, (0.4, 0.0, 0.0), 0.0)
    m.add_depth("camera", wall(5.0), INTRINSICS, 0.1, pose=(0.4, 0.0, 0.0))
    xy, _ = m.points()
    assert ((xy[:, 0] > 0.7) & (xy[:, 0] < 0.9)).sum() > 10  # the old wall, 0.8 m ahead of the axle: kept
    verdict = m.check(0.3, 0.0, 0.1)
    assert verdict.state is SafetyState.APPROACH and verdict.v < 0.3  # 0.25 m from the front: slowed for it
    # Far enough out, the camera does see the foot of the band: there the newer frame wins.
    m = monitor()
    m.add_depth("camera", wall(2.0), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    m.set_odometry(0.1, (0.2, 0.0, 0.0), 0.0)
    m.add_depth("camera", wall(5.0), INTRINSICS, 0.1, pose=(0.2, 0.0, 0.0))
    xy = m.points()[0]
    assert not ((xy[:, 0] < 2.5) & (np.abs(xy[:, 1]) < 1.0)).any()  # (its ends, now out of the side of view, stay)


def _monitor_with_points(points):
    """A monitor whose one camera's newest frame holds ``points`` (base_link), five returns each."""
    m = monitor()
    m.add_depth("camera", wall(6.0), INTRINSICS, 0.0)  # fresh, then its points replaced by the test's
    m.scans["camera"].xy = np.asarray(points, float)
    m.scans["camera"].counts = np.full(len(points), 5)
    return m


from hypothesis import example, given, settings as hypothesis_settings, strategies as st  # noqa: E402


@hypothesis_settings(max_examples=150, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-0.7, 0.7)), min_size=1, max_size=6),
       st.floats(-0.3, 0.8), st.floats(-0.8, 0.8))
def test_a_point_in_the_stop_zone_never_lets_a_command_bring_the_outline_nearer(points, v, w):
    # Points around the outline; the property holds whenever one of them lies in the stop zone.
    points = np.array(points)
    near = outline_distance(points, (1.1, 0.62, 0.0)) <= 0.15
    m = _monitor_with_points(points)
    verdict = m.check(v, w, 0.0)
    if not near.any():
        return
    assert verdict.state is SafetyState.STOP and abs(verdict.v) <= 0.3 + 1e-9  # slowly, if at all
    # What it lets through (backing or turning away) brings no part of the outline nearer those points.
    before = outline_distance(points[near], (1.1, 0.62, 0.0))
    for t in (0.05, 0.1, 0.2, 0.3):
        after = outline_distance(in_frame(points[near], poses_along(verdict.v, verdict.w, np.array([t]))),
                                 (1.1, 0.62, 0.0))[0]
        assert (after >= before - 1e-3).all()


def test_a_person_pressed_against_the_front_lets_the_chair_back_away_slowly_but_not_drive_on():
    # The soak run's deadlock: a person who does not see the chair stands pressed against its front at a
    # door; the stop zone held every command, the recovery's back-up included, so neither could ever move.
    person = [(0.58, y) for y in (-0.1, 0.0, 0.1)]  # 3 cm ahead of the front
    m = _monitor_with_points(person)
    forward = m.check(0.3, 0.0, 0.0)
    assert forward.state is SafetyState.STOP and (forward.v, forward.w) == (0.0, 0.0) and forward.protective
    back = m.check(-0.5, 0.0, 0.0)
    assert back.state is SafetyState.STOP and back.v == -0.3 and "backing away" in back.reason
    assert not back.protective  # not braked: the back-up must happen
    # With someone right behind too (seen a moment ago, remembered), backing away is no way out either.
    boxed = _monitor_with_points(person + [(-0.58, 0.0), (-0.58, 0.1), (-0.58, -0.1)])
    assert boxed.check(-0.3, 0.0, 0.0).v == 0.0


def test_something_coming_at_the_chair_is_given_the_room_it_closes_while_the_chair_stops():
    # The chair creeps at 0.3 m/s; a wall 0.45 m ahead would be no reason to stop, but this one comes at the
    # chair at 1.3 m/s more than the chair's own speed explains (a person walking at it): stop now.
    still = monitor()
    still.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0, velocity=(0.3, 0.0))
    still.add_depth("camera", wall(FRONT + 0.45), INTRINSICS, 0.0)
    assert still.check(0.3, 0.0, 0.0).state is not SafetyState.STOP
    coming = monitor()
    for i, gap in enumerate((0.89, 0.73, 0.57, 0.41)):  # 0.16 m nearer a tenth of a second: 1.6 m/s
        t = 0.1 * i
        coming.set_odometry(t, (0.0, 0.0, 0.0), 0.0, velocity=(0.3, 0.0))
        coming.add_depth("camera", wall(FRONT + gap), INTRINSICS, t)
        verdict = coming.check(0.3, 0.0, t)
    assert coming.closing == pytest.approx(1.3, abs=0.05)
    assert verdict.state is SafetyState.STOP and verdict.protective and "cannot stop short" in verdict.reason


def test_a_stop_that_lets_a_turn_through_is_not_braked_and_a_wall_beside_is_no_emergency():
    from lrm_nav.core.safety import SafetyVerdict

    assert SafetyVerdict(0.0, 0.0, SafetyState.STOP, "stopped", 0.1, 0.0).protective
    assert not SafetyVerdict(0.0, 0.5, SafetyState.STOP, "turning in place away", 0.1, 0.0).protective
    assert not SafetyVerdict(0.0, 0.0, SafetyState.SLOWDOWN, "slow", 0.5, 0.0).protective
    # Cruising at 0.7 m/s past a wall 0.5 m to the side (nothing ahead): slowed, not braked hard.
    m = _monitor_with_points([(x, -0.81) for x in np.linspace(-0.5, 1.5, 9)])
    m.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0, velocity=(0.7, 0.0))
    beside = m.check(0.7, 0.0, 0.0)
    assert beside.state is SafetyState.SLOWDOWN and beside.v == pytest.approx(0.3)
    # The same wall across the way ahead at 0.5 m: a protective stop.
    m = _monitor_with_points([(1.05, y) for y in np.linspace(-0.8, 0.8, 9)])
    m.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0, velocity=(0.7, 0.0))
    assert m.check(0.7, 0.0, 0.0).protective


def _coast(v: float, w: float, settings: SafetySettings) -> np.ndarray:
    """Poses (n, 3) the chair passes through after (v, w) is cut off: on at that speed for the reaction time,
    then braking, its speed at emergency_decel and its yaw rate at the envelope's max_yaw_accel (the gate's
    braking on a protective stop)."""
    from lrm_nav.core.q500m import Envelope

    yaw_brake = Envelope().max_yaw_accel
    stop = settings.reaction_time + max(abs(v) / settings.emergency_decel, abs(w) / yaw_brake)
    times = np.linspace(0.0, stop, 200)[1:]
    braking = np.clip(times - settings.reaction_time, 0.0, None)

    def run(rate, brake):
        held = np.minimum(times, settings.reaction_time) * abs(rate)
        slowing = np.minimum(braking, abs(rate) / brake)
        return math.copysign(1.0, rate) * (held + abs(rate) * slowing - 0.5 * brake * slowing ** 2)

    x, yaw = run(v, settings.emergency_decel), run(w, yaw_brake)
    if abs(w) < 1e-9:
        return np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    # The arc of the command, run to the distance and angle the coast reaches (a bound: both stop together).
    share = yaw / w
    return np.stack([poses_along(v, w, np.array([s]))[0] for s in share])


@hypothesis_settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.floats(-1.0, 1.0), st.floats(-0.7, 0.7)), min_size=1, max_size=6),
       st.floats(-0.3, 0.8), st.floats(-0.8, 0.8))
# A point 3.6 cm off the left side, 0.15 rad ahead of square: turning right at 0.8 rad/s takes it past its
# nearest within 0.3 rad, and the 0.44 rad the turn coasts once cut brings it 1.1 cm nearer than it was.
@example(points=[(0.052, 0.346)], v=0.0, w=-0.8)
def test_what_the_stop_zone_lets_through_can_stop_before_it_brings_the_outline_nearer(points, v, w):
    # A turn or back-off let through in the stop zone must stay safe however its command ends: the next
    # frame may stop it, and the chair then coasts on through the reaction time and its braking.
    points = np.array(points)
    outline = (1.1, 0.62, 0.0)
    near = outline_distance(points, outline) <= 0.15
    if not near.any():
        return
    m = _monitor_with_points(points)
    verdict = m.check(v, w, 0.0)
    before = outline_distance(points[near], outline)
    after = outline_distance(in_frame(points[near], _coast(verdict.v, verdict.w, m.settings)), outline)
    assert (after >= before[None, :] - 1e-3).all(), (verdict, after.min(axis=0), before)
