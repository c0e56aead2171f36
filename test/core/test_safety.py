"""The safety monitor's rules on depth frames of a wall ahead (INTERFACES.md, "Safety")."""

import math

import numpy as np
import pytest

from lrm_nav.core.camera import Intrinsics
from lrm_nav.core.safety import (ObstacleBand, SafetyMonitor, SafetySettings, SafetyState, in_frame,
                                 outline_distance, poses_along)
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
    m.add_depth("camera", wall(1.0), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    drive(m, 0.4, (0.35, 0.0, 0.0))  # the chair drives 0.35 m on: the wall is 0.10 m ahead now
    verdict = m.check(0.3, 0.0, 0.4)
    assert verdict.state is SafetyState.STOP
    assert verdict.nearest_m == pytest.approx(1.0 - 0.35 - FRONT, abs=0.01)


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


def drive(m: SafetyMonitor, t: float, pose, steps: int = 20) -> None:
    """Odometry from the monitor's newest pose to ``pose`` by time ``t``, in even steps (a chair that moves,
    not one that jumps)."""
    t0, start = m.odometry[0], np.array(m.pose)
    for i in range(1, steps + 1):
        assert m.set_odometry(t0 + (t - t0) * i / steps, tuple(start + (np.array(pose) - start) * i / steps), 0.0)


def test_points_out_of_every_cameras_view_are_remembered_for_a_while():
    m = SafetyMonitor(SafetySettings(rig=RIG, band=ObstacleBand(memory=2.0)))
    m.set_odometry(0.0, (0.0, 0.0, 0.0), 0.0)
    m.add_depth("camera", wall(1.2), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    # The chair turns 90 degrees left: the wall is now on its right, where the camera does not look, and
    # the new frame sees open space ahead.
    drive(m, 1.0, (0.0, 0.0, math.pi / 2))
    m.add_depth("camera", wall(3.0), INTRINSICS, 1.0, pose=(0.0, 0.0, math.pi / 2))
    def old_wall(points):  # world x = 1.2, now on the chair's right: y about -1.2 (the new wall is at x 3)
        return (points[:, 0] < 2.0) & (points[:, 1] < -0.5)

    assert old_wall(m.points()[0]).sum() > 10  # out of view on the right: kept
    drive(m, 2.1, (0.0, 0.0, math.pi / 2))
    m.add_depth("camera", wall(3.0), INTRINSICS, 2.1, pose=(0.0, 0.0, math.pi / 2))
    assert not old_wall(m.points()[0]).any()  # after memory (2 s here) they are gone
    # Points the camera sees again are its newest frame's, not remembered ones.
    drive(m, 3.1, (0.0, 0.0, 0.0))
    m.add_depth("camera", wall(3.0), INTRINSICS, 3.1, pose=(0.0, 0.0, 0.0))
    m.add_depth("camera", wall(2.5), INTRINSICS, 3.2, pose=(0.0, 0.0, 0.0))
    ahead = m.points()[0]
    ahead = ahead[np.abs(ahead[:, 1]) < 1.0]
    assert len(ahead) and ahead[:, 0].max() < 2.6  # the wall at 3 m, in view and gone now, is not remembered


def test_a_point_under_the_cameras_view_is_remembered_not_forgotten():
    # The level camera's lowest row dips 36.9 degrees: from 0.6 m up it reaches the band's foot (0.1 m)
    # 0.67 m out. A wall seen 0.9 m ahead, then the chair 0.4 m on: the wall's foot is 0.5 m from the
    # camera, under its view, so the new frame (open space) cannot say it is gone.
    m = monitor()
    m.add_depth("camera", wall(1.2), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    drive(m, 0.4, (0.4, 0.0, 0.0))
    m.add_depth("camera", wall(5.0), INTRINSICS, 0.4, pose=(0.4, 0.0, 0.0))
    xy, _ = m.points()
    assert ((xy[:, 0] > 0.7) & (xy[:, 0] < 0.9)).sum() > 10  # the old wall, 0.8 m ahead of the axle: kept
    verdict = m.check(0.3, 0.0, 0.4)
    assert verdict.state is SafetyState.APPROACH and verdict.v < 0.3  # 0.25 m from the front: slowed for it
    # Far enough out, the camera does see the foot of the band: there the newer frame wins.
    m = monitor()
    m.add_depth("camera", wall(2.0), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    drive(m, 0.2, (0.2, 0.0, 0.0))
    m.add_depth("camera", wall(5.0), INTRINSICS, 0.2, pose=(0.2, 0.0, 0.0))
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


@pytest.mark.parametrize("walking", [1.3, 1.6])
def test_a_person_walking_at_the_chair_is_measured_from_the_frames_that_show_them(walking):
    # As the stack runs: the chair at 0.3 m/s with its odometry, the camera at 5 Hz, the monitor checking
    # every command at 10 Hz. The first frame that moves the person gives a rate, the next agrees: by the
    # third frame (0.4 s after the first sight) the room they close is kept.
    m = monitor()
    chair_speed, person_at = 0.3, 3.0  # the person's front, world x, at t = 0
    for i in range(5):
        t = 0.1 * i
        x = chair_speed * t
        m.set_odometry(t, (x, 0.0, 0.0), 0.0, velocity=(chair_speed, 0.0))
        if i % 2 == 0:  # a frame every 0.2 s
            m.add_depth("camera", wall(person_at - walking * t - x), INTRINSICS, t, pose=(x, 0.0, 0.0))
        m.check(chair_speed, 0.0, t)
    assert m.closing == pytest.approx(walking, abs=0.1)


def test_a_clock_that_goes_back_starts_the_closing_estimate_again_and_never_raises():
    m = monitor()
    for t, gap in ((0.0, 0.9), (0.1, 0.75), (0.2, 0.6)):
        m.set_odometry(t, (0.0, 0.0, 0.0), 0.0)
        m.add_depth("camera", wall(FRONT + gap), INTRINSICS, t)
        m.check(0.0, 0.0, t)
    for t in (-1.0, -2000.0, 0.5):  # a replay started again, a /clock reset
        m.check(0.0, 0.0, t)
        assert 0.0 <= m.closing <= m.MAX_CLOSING


@pytest.mark.parametrize("revealed", [0.5, 0.25])
def test_a_nearer_wall_that_comes_into_view_is_not_taken_for_someone_walking_at_the_chair(revealed):
    # At a door the chair turns and a jamb comes into a camera's view nearer than what it saw before: one
    # jump of the nearest distance (here 0.5 or 0.25 m in a tenth of a second), which the closing estimate
    # read as a person at 1.6 m/s, stopping the chair 0.4 m from a wall it could stop short of at 0.3 m/s.
    # A wall that does not move is no one coming: the chair drives on.
    m = monitor()
    for i, gap in enumerate((0.40 + revealed, 0.40, 0.40, 0.40)):
        t = 0.1 * i
        m.set_odometry(t, (0.0, 0.0, 0.0), 0.0, velocity=(0.3, 0.0))
        m.add_depth("camera", wall(FRONT + gap), INTRINSICS, t)
        verdict = m.check(0.3, 0.0, t)
        assert verdict.state is not SafetyState.STOP, (t, verdict)
    assert m.closing == 0.0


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
    stop = settings.reaction_time + max(abs(v) / settings.envelope.emergency_decel, abs(w) / yaw_brake)
    times = np.linspace(0.0, stop, 200)[1:]
    braking = np.clip(times - settings.reaction_time, 0.0, None)

    def run(rate, brake):
        held = np.minimum(times, settings.reaction_time) * abs(rate)
        slowing = np.minimum(braking, abs(rate) / brake)
        return math.copysign(1.0, rate) * (held + abs(rate) * slowing - 0.5 * brake * slowing ** 2)

    x, yaw = run(v, settings.envelope.emergency_decel), run(w, yaw_brake)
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


# Issue 33: the holes found from outside, with their exact inputs. ----------------------------------------

STOP_ZONE_WALL = FRONT + 0.10  # a wall 0.10 m ahead of the outline: inside the stop zone (0.15 m)


def test_a_camera_whose_points_are_all_nan_is_blind_whatever_its_depth_readings_say():
    # A focal length of 1e-300 is finite and positive, but 0 in float32: every back-projected point is NaN
    # while every depth reading is valid. The monitor used to count the readings and take it for open floor.
    m = monitor()
    m.add_depth("camera", wall(STOP_ZONE_WALL), INTRINSICS, 0.0)
    assert m.check(0.3, 0.0, 0.0).state is SafetyState.STOP
    blinding = Intrinsics(1e-300, 1e-300, INTRINSICS.cx, INTRINSICS.cy, INTRINSICS.width, INTRINSICS.height)
    m.add_depth("camera", wall(STOP_ZONE_WALL), blinding, 0.05)
    verdict = m.check(0.3, 0.0, 0.05)
    assert (verdict.state, verdict.v) == (SafetyState.STALE, 0.0) and "blind" in verdict.reason


def test_the_blinding_camera_info_is_refused_as_malformed():
    from lrm_nav.io.image_msg import ImageMessageError, camera_info_msg, intrinsics_from_msg

    for fx, fy, cx, cy in ((1e-300, 1e-300, 31.5, 23.5), (1e300, 1e300, 31.5, 23.5), (0.5, 0.5, 31.5, 23.5),
                           (32.0, 32.0, 1e300, 23.5), (32.0, 32.0, -5.0, 23.5), (32.0, 32.0, 31.5, 49.0),
                           (32.0, 3200.0, 31.5, 23.5)):
        msg = camera_info_msg(INTRINSICS)
        msg.k = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
        with pytest.raises(ImageMessageError, match="camera_info intrinsics"):
            intrinsics_from_msg(msg)
    # What real depth cameras have passes: 45 to 120 degrees, principal points off centre.
    for hfov_deg in (45.0, 90.0, 120.0):
        msg = camera_info_msg(Intrinsics.from_fov(640, 480, math.radians(hfov_deg)))
        msg.k[2] = 300.0
        assert intrinsics_from_msg(msg).cx == 300.0


@pytest.mark.parametrize("v, w", [(1e6, 0.0), (1e308, 0.0), (1e308, -1e308), (0.1, 1e6)])
def test_commands_beyond_the_envelope_are_clamped_before_the_rules(v, w):
    from lrm_nav.core.q500m import Envelope

    envelope = Envelope()
    m = monitor()
    m.add_depth("camera", wall(6.0), INTRINSICS, 0.0)  # open ahead, as far as the monitor keeps points
    verdict = m.check(v, w, 0.0)
    assert abs(verdict.v) <= envelope.max_speed and abs(verdict.w) <= envelope.max_yaw_rate
    assert (verdict.v, verdict.w) == envelope.clamp(v, w)
    assert "clamped to the envelope" in verdict.reason
    # With a wall in the stop zone, nothing forward passes however large the command.
    m.add_depth("camera", wall(STOP_ZONE_WALL), INTRINSICS, 0.0)
    blocked = m.check(v, w, 0.0)
    assert blocked.state is SafetyState.STOP and blocked.v <= 0.0


def test_twenty_metres_a_second_at_a_wall_is_judged_as_the_chair_will_drive_it():
    # A wall 2.6 m ahead of the axle: sampled every 0.1 s, 20 m/s jumped over it. Clamped to 0.8 m/s, the
    # outline reaches it (2.05 m from the front) in 2.6 s, beyond time_to_collision: passed at 0.8.
    m = monitor()
    m.add_depth("camera", wall(2.6), INTRINSICS, 0.0)
    verdict = m.check(20.0, 0.0, 0.0)
    assert verdict.v == pytest.approx(0.8) and verdict.state is SafetyState.CLEAR
    # Nearer, where 0.8 m/s would meet it within time_to_collision: slowed, as for 0.8 asked.
    m.add_depth("camera", wall(1.5), INTRINSICS, 0.0)
    assert m.check(20.0, 0.0, 0.0).v == pytest.approx(m.check(0.8, 0.0, 0.0).v)
    assert m.check(20.0, 0.0, 0.0).state is SafetyState.APPROACH


def test_no_sample_of_the_approach_sweep_jumps_farther_than_the_stop_distance():
    m = monitor()
    length, width, x_offset = m.settings.zones.outline
    reach = math.hypot(length / 2.0 + abs(x_offset), width / 2.0)
    for v, w in ((0.8, 0.0), (0.8, 0.8), (-0.3, -0.8), (0.0, 0.8)):
        step = m._approach_step(v, w)
        assert (abs(v) + abs(w) * reach) * step <= m.settings.zones.stop_distance + 1e-12
    # A faster envelope than the shipped one is sampled finer, not farther.
    from lrm_nav.core.q500m import Envelope

    fast = SafetyMonitor(SafetySettings(rig=RIG, envelope=Envelope(max_speed=2.8)))
    assert fast._approach_step(2.8, 0.0) * 2.8 <= fast.settings.zones.stop_distance + 1e-12


def test_an_odometry_jump_does_not_carry_the_wall_out_of_the_stop_zone():
    m = monitor()
    m.add_depth("camera", wall(STOP_ZONE_WALL), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    # 10 m backwards in 10 ms, then a flood of 1 cm steps backwards (each small, 10 m/s together).
    assert not m.set_odometry(0.01, (-10.0, 0.0, 0.0), 0.0)
    verdict = m.check(0.3, 0.0, 0.01)
    assert (verdict.state, verdict.v) == (SafetyState.STOP, 0.0)
    jumps = [m.set_odometry(0.01 + 0.001 * i, (-10.0 - 0.01 * i, 0.0, 0.0), 0.0) for i in range(1, 21)]
    assert not all(jumps)  # the allowance ran out: the flood is a jump
    # Carried no faster than twice the envelope (1.6 m/s: 4.8 cm in the 30 ms since the frame), the wall
    # is still in the zone.
    assert -1.6 * 0.03 - 1e-9 <= m.pose[0] < 0.0
    assert m.check(0.3, 0.0, 0.03).state is SafetyState.STOP
    # A spin of 3 rad in 10 ms likewise.
    assert not m.set_odometry(0.04, (-10.2, 0.0, 3.0), 0.0)
    assert m.check(0.3, 0.0, 0.04).v == 0.0


@pytest.mark.parametrize("variance", [float("nan"), -1e300, -0.5, 1e300])
def test_a_pose_variance_that_is_no_variance_is_lost_localisation(variance):
    m = monitor()
    m.add_depth("camera", wall(6.0), INTRINSICS, 0.0)
    m.set_odometry(0.0, (0.0, 0.0, 0.0), variance)
    assert m.check(0.3, 0.0, 0.0).state is SafetyState.LOST


def test_the_variance_of_an_odometry_message_is_unknown_when_negative_or_not_finite():
    from nav_msgs.msg import Odometry

    from lrm_nav.io.pose_msg import pose_variance

    msg = Odometry()
    for xx, yy in ((-1e300, -1e300), (float("nan"), 0.0), (1e308, 1e308), (-0.1, 0.2)):
        msg.pose.covariance[0], msg.pose.covariance[7] = xx, yy
        assert pose_variance(msg) == math.inf
    msg.pose.covariance[0], msg.pose.covariance[7] = 0.01, 0.02
    assert pose_variance(msg) == pytest.approx(0.03)


def test_an_imu_or_pose_quaternion_that_is_no_rotation_is_refused():
    from lrm_nav.io.pose_msg import PoseMessageError, imu_msg, tilt_from_imu

    # (1e300, 0, 0, 1e300) is a 90 degree roll scaled: normalised naively it overflowed to no lean at all.
    for q in ((1e300, 0.0, 0.0, 1e300), (0.0, 0.0, 0.0, 2.0), (0.0, 0.0, 0.0, 1e-7), (0.0, 0.0, 0.0, 0.0),
              (float("nan"), 0.0, 0.0, 1.0)):
        with pytest.raises(PoseMessageError):
            tilt_from_imu(imu_msg(None, "base_link", q))
    roll, pitch = tilt_from_imu(imu_msg(None, "base_link", (math.sin(0.1), 0.0, 0.0, math.cos(0.1))))
    assert roll == pytest.approx(0.2) and pitch == pytest.approx(0.0)


ABSURD = st.floats(allow_nan=False, allow_infinity=False)


@hypothesis_settings(max_examples=120, deadline=None)
@given(st.lists(st.one_of(
    st.tuples(st.just("intrinsics"), ABSURD, ABSURD, ABSURD, ABSURD),
    st.tuples(st.just("odometry"), ABSURD, ABSURD, ABSURD, ABSURD),
    st.tuples(st.just("imu"), ABSURD, ABSURD, ABSURD, ABSURD),
    st.tuples(st.just("depth"), ABSURD, ABSURD, ABSURD, ABSURD),
    st.tuples(st.just("command"), ABSURD, ABSURD, ABSURD, ABSURD)), min_size=1, max_size=8))
def test_no_finite_but_absurd_input_lets_a_forward_command_through_with_a_wall_in_the_stop_zone(inputs):
    """Each input as its message would reach the monitor, through the node's own checks (refused ones
    never reach it); between them, the wall stays where it is and the planner asks for forward speed."""
    from lrm_nav.core.bounds import InputBounds, InputRefused
    from lrm_nav.io.image_msg import camera_info_msg, intrinsics_from_msg
    from lrm_nav.io.pose_msg import imu_msg, tilt_from_imu

    bounds = InputBounds()
    m = monitor(use_imu=True)
    m.set_tilt(0.0, 0.0, 0.0)
    m.add_depth("camera", wall(STOP_ZONE_WALL), INTRINSICS, 0.0, pose=(0.0, 0.0, 0.0))
    intrinsics = INTRINSICS
    t = 0.0
    for kind, a, b, c, d in inputs:
        t += 0.01
        try:
            if kind == "intrinsics":
                msg = camera_info_msg(INTRINSICS)
                msg.k = [a, 0.0, c, 0.0, b, d, 0.0, 0.0, 1.0]
                intrinsics = intrinsics_from_msg(msg, bounds)
                m.add_depth("camera", wall(STOP_ZONE_WALL), intrinsics, t)
            elif kind == "odometry":  # a jump: at least 1 m or 0.5 rad from where the chair stands
                if math.hypot(a, b) < 1.0 and abs(c) < 0.5:
                    a = math.copysign(1.0 + abs(a), a)
                bounds.check_position((a, b, c), "odometry pose")
                bounds.check_odometry_speed(d, 0.0)
                m.set_odometry(t, (a, b, c), abs(d), velocity=(d, 0.0))
            elif kind == "imu":
                m.set_tilt(t, *tilt_from_imu(imu_msg(None, "base_link", (a, b, c, d))))
            elif kind == "depth":  # a wall frame with absurd values in part of it
                depth = wall(STOP_ZONE_WALL)
                depth[: INTRINSICS.height // 2] = np.float32(a)
                m.add_depth("camera", depth, intrinsics, t)
            else:
                m.check(a, b, t)
        except InputRefused:
            pass
        verdict = m.check(0.5, 0.0, t)
        assert verdict.v <= 0.0, (kind, a, b, c, d, verdict)


def test_a_frame_taken_after_a_jump_is_placed_in_the_monitors_own_frame():
    m = monitor()
    assert not m.set_odometry(0.01, (5.0, 0.0, math.pi / 2), 0.0)  # the odometry jumped; the monitor did not
    assert m.pose == (0.0, 0.0, 0.0)
    # A frame taken where the odometry now says the chair is, and 0.1 m on along its new heading.
    assert m.in_own_frame((5.0, 0.0, math.pi / 2)) == pytest.approx((0.0, 0.0, 0.0))
    assert m.in_own_frame((5.0, 0.1, math.pi / 2)) == pytest.approx((0.1, 0.0, 0.0))
    m.add_depth("camera", wall(STOP_ZONE_WALL), INTRINSICS, 0.02, m.in_own_frame((5.0, 0.0, math.pi / 2)))
    assert m.check(0.3, 0.0, 0.02).state is SafetyState.STOP
