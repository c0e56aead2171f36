"""The Q500M envelope, footprint circles and the LUCI joystick conversion."""

import numpy as np
import pytest

from lrm_nav.core.q500m import Envelope, Footprint, cmd_vel_to_joystick


def test_clamp_and_rate_limit():
    e = Envelope(max_speed=0.8, max_reverse_speed=0.3, max_yaw_rate=0.8, max_accel=0.5, max_yaw_accel=1.0,
                 max_decel=1.0)
    assert e.clamp(2.0, -3.0) == (0.8, -0.8)
    assert e.clamp(-1.0, 0.1) == (-0.3, 0.1)
    assert e.step_towards((0.0, 0.0), (0.8, 0.8), 0.1) == pytest.approx((0.05, 0.1))
    assert e.step_towards((0.6, 0.0), (0.0, 0.0), 0.1) == pytest.approx((0.5, 0.0))  # braking: max_decel
    with pytest.raises(ValueError):
        Envelope(max_speed=-1.0).validate()


def test_footprint_circles_cover_the_padded_outline():
    fp = Footprint(length=1.10, width=0.62, x_offset=0.0, padding=0.05)
    offsets, radius = fp.circles()
    assert len(offsets) == 3 and radius == pytest.approx(0.41, abs=0.005)
    # Every point of the padded rectangle lies inside some circle.
    u, v = np.meshgrid(np.linspace(-0.6, 0.6, 61), np.linspace(-0.36, 0.36, 37))
    covered = np.zeros(u.shape, bool)
    for o in offsets:
        covered |= (u - o) ** 2 + v ** 2 <= radius ** 2 + 1e-12
    assert covered.all()


def test_joystick_conversion():
    e = Envelope(max_speed=0.8, max_reverse_speed=0.4, max_yaw_rate=0.8)
    assert cmd_vel_to_joystick(0.8, 0.0, e) == (100, 0)
    assert cmd_vel_to_joystick(0.4, 0.4, e) == (50, -50)  # turning left is the stick pushed left
    assert cmd_vel_to_joystick(-0.2, -0.8, e) == (-50, 100)
    assert cmd_vel_to_joystick(5.0, 9.0, e) == (100, -100)  # clamped to the envelope first


def test_command_gate_watchdog_and_bad_commands():
    from lrm_nav.core.q500m import CommandGate, DriveSettings, Verdict

    gate = CommandGate(DriveSettings(Envelope(max_speed=0.8, max_accel=0.5, max_decel=1.0, max_jerk=2.0),
                                     cmd_timeout=0.5))
    assert gate.wheels(0.0, 0.1) == (0.0, 0.0)  # nothing yet: stay still
    assert gate.accept(2.0, 0.0, now=0.0) is Verdict.CLAMPED
    assert gate.wheels(0.1, 0.1) == pytest.approx((0.02, 0.0))  # the jerk limit: 0.2 m/s^2 after 0.1 s
    gate.wheels(0.2, 0.1)
    moving = gate.current[0]
    assert gate.accept(float("nan"), 0.0, now=0.2) is Verdict.REFUSED
    # The NaN is no command: the chair brakes now, not after cmd_timeout of driving on the one before.
    assert gate.wanted == (0.0, 0.0) and gate.timed_out(0.2)
    assert gate.wheels(0.3, 0.1)[0] < moving
    for i in range(20):
        gate.wheels(0.3 + 0.1 * i, 0.1)
    assert gate.current[0] == pytest.approx(0.0)


def _profile(gate, target, seconds, dt=0.02, start=0.0):
    """The forward speeds the gate gives every dt for ``seconds`` while ``target`` is commanded."""
    speeds = []
    for i in range(int(round(seconds / dt))):
        t = start + i * dt
        gate.accept(target, 0.0, t)
        speeds.append(gate.wheels(t, dt)[0])
    return np.array(speeds)


def test_ride_comfort_limits_hold_and_the_speed_settles_without_overshoot():
    from lrm_nav.core.q500m import CommandGate, DriveSettings

    envelope = Envelope(max_speed=0.8, max_accel=0.5, max_decel=1.0, max_jerk=2.0)
    gate = CommandGate(DriveSettings(envelope))
    dt = 0.02
    up = _profile(gate, 0.8, 3.0, dt)
    down = _profile(gate, 0.0, 2.0, dt, start=3.0)
    speeds = np.concatenate([[0.0], up, down])
    accel = np.diff(speeds) / dt
    jerk = np.diff(accel) / dt
    assert up[-1] == pytest.approx(0.8) and down[-1] == 0.0
    assert speeds.max() <= 0.8 + 1e-9 and speeds.min() >= 0.0  # no overshoot either way
    assert accel.max() <= 0.5 + 1e-9 and accel.min() >= -1.0 - 1e-9
    assert np.abs(jerk).max() <= 2.0 + 1e-6
    assert accel.min() < -0.9  # braking does use max_decel


def test_emergency_stop_brakes_hardest_without_the_jerk_limit():
    from lrm_nav.core.q500m import CommandGate, DriveSettings

    envelope = Envelope(max_speed=0.8, max_accel=0.5, max_decel=1.0, max_jerk=2.0, emergency_decel=2.0)
    gate = CommandGate(DriveSettings(envelope))
    _profile(gate, 0.8, 3.0)
    gate.emergency_stop(True)
    speeds = [gate.wheels(3.0 + 0.02 * i, 0.02)[0] for i in range(25)]
    assert speeds[0] == pytest.approx(0.8 - 0.04)  # full deceleration from the first step
    assert speeds[19] == 0.0  # 0.8 m/s at 2 m/s^2: stopped in 0.4 s
    gate.accept(0.8, 0.0, 3.5)
    assert gate.wheels(3.5, 0.02)[0] == 0.0  # held while engaged, whatever comes
    gate.emergency_stop(False)
    after = _profile(gate, 0.1, 1.0, start=3.6)
    assert after.min() >= 0.0 and after[-1] == pytest.approx(0.1)  # eases in from rest: never backwards
    with pytest.raises(ValueError):
        Envelope(max_decel=1.0, emergency_decel=0.5).validate()


def test_ride_comfort_of_a_speed_profile():
    from lrm_nav.core.q500m import ride_comfort

    # 0.1 s steps: speeding up at 0.5 m/s^2 for 1 s, one step at 0.5 m/s, then braking at 2 m/s^2 at once.
    speeds = np.concatenate([np.arange(11) * 0.05, [0.5, 0.3, 0.1, 0.0]])
    comfort = ride_comfort(speeds, 0.1)
    assert comfort["accel_peak"] == pytest.approx(2.0)
    assert comfort["jerk_peak"] == pytest.approx(20.0)  # from 0 to -2.0 m/s^2 within one step
    assert comfort["accel_p95"] <= comfort["accel_peak"] and comfort["jerk_p95"] <= comfort["jerk_peak"]
    assert ride_comfort(np.zeros(1), 0.1) == {"accel_peak": 0.0, "accel_p95": 0.0, "jerk_peak": 0.0,
                                              "jerk_p95": 0.0}


def test_the_jerk_away_from_protective_stops_leaves_out_the_braking_and_nothing_else():
    from lrm_nav.core.q500m import STOP_MARGIN_S, near_stops, ride_comfort

    dt = 0.1
    # A gentle ride (0.05 m/s^3 at most), then from t = 2.0 s a protective stop braking from 1 m/s at 2 m/s^2,
    # then the gentle ride again from t = 3.5 s.
    gentle = 1.0 + 0.05 * np.sin(np.arange(20) * dt)
    braking = np.maximum(gentle[-1] - 2.0 * dt * np.arange(1, 11), 0.0)
    speeds = np.concatenate([gentle, braking[:5], np.zeros(10), 0.05 * np.sin(np.arange(20) * dt)])
    comfort = ride_comfort(speeds, dt, stops=[(2.0, 3.5)])
    assert comfort["jerk_peak"] >= 19.0 and comfort["jerk_p95"] > 2.0  # the braking is in the overall figures
    assert comfort["jerk_p95_away"] < 0.1  # and in none of the ride away from it
    # The ride's start in the stops' clock: the same stop an hour later is not near this ride.
    assert ride_comfort(speeds, dt, stops=[(3602.0, 3603.5)])["jerk_p95_away"] == comfort["jerk_p95"]
    assert ride_comfort(speeds, dt, stops=[(3602.0, 3603.5)], t0=3600.0)["jerk_p95_away"] < 0.1
    # No stop: away is the whole ride; a ride that is all stop has no figure away from it; none asked, none given.
    assert ride_comfort(speeds, dt, stops=[])["jerk_p95_away"] == comfort["jerk_p95"]
    assert ride_comfort(speeds, dt, stops=[(-1.0, 100.0)])["jerk_p95_away"] is None
    assert "jerk_p95_away" not in ride_comfort(speeds, dt)
    near = near_stops(np.array([4.4, 4.6, 8.4, 8.6]), [(5.0, 8.0)])
    assert near.tolist() == [False, True, True, False] and STOP_MARGIN_S == 0.5


def test_near_stops_agrees_with_looking_at_every_stop_and_keeps_to_the_samples_size():
    from lrm_nav.core.q500m import near_stops

    rng = np.random.default_rng(3)
    begins = rng.uniform(0.0, 3600.0, 2000)
    stops = np.stack([begins, begins + rng.uniform(0.0, 5.0, begins.size)], axis=1)
    times = np.arange(0.0, 3600.0, 0.1)
    fast = near_stops(times, stops)
    chunk = times[:3000, None]  # the direct way on a part of the hour (it needs samples x stops of memory)
    direct = ((chunk >= stops[:, 0] - 0.5) & (chunk <= stops[:, 1] + 0.5)).any(axis=1)
    assert fast.shape == times.shape and (fast[:3000] == direct).all() and 0 < fast.sum() < fast.size
