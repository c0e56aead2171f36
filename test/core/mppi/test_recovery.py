"""No progress is a state of its own: the controller says it is stalled and why, waits, backs up along its
own path, turns to the route, replans, and gives the goal up with a reason when nothing helps; a goal
beside a risky patch is reached rather than approached for ever."""


import numpy as np
from helpers.navigation_world import closed_loop, drive, fill, outline_hits_lethal, paper_settings, world_grid

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.mppi.controller import NavigationController, State
from lrm_nav.core.mppi.recovery import DrivenPath, ProgressChecker, RecoverySettings
from lrm_nav.core.mppi.stall import StallMonitor


def corridor():
    """A corridor along x, 1.8 m between its walls (y = +-0.9)."""
    mu = fill(world_grid(), -9, 21, 0.9, 1.5, 1.0)
    return fill(mu, -9, 21, -1.5, -0.9, 1.0)


def person_at(mu, x, y):
    """A standing person: a lethal 0.6 m square, as the dynamic layer marks one."""
    return fill(mu.copy(), x - 0.3, x + 0.3, y - 0.3, y + 0.3, 1.0)


def run(scene, goal, start=(0.0, 0.0, 0.0), seconds=90.0, settings=None, held=lambda t: False):
    """navigation_world's closed loop with the world ``scene(t)`` (or ``scene(t, pose)``) changing over
    time; while ``held(t)`` the chair does not move whatever it is commanded (a slope it cannot climb).
    Returns (poses, decisions, the controller)."""
    settings = settings or paper_settings()
    ctrl = NavigationController(settings)
    ctrl.set_goal(*goal)
    world = scene if scene.__code__.co_argcount == 2 else (lambda t, pose: scene(t))
    poses, decisions = closed_loop(ctrl, world, start, int(seconds / settings.mppi.dt), held)
    return poses, decisions, ctrl


def test_progress_checker_counts_movement_not_time():
    checker = ProgressChecker(RecoverySettings(stall_timeout=5.0, progress_distance=0.3))
    assert not checker.stalled((0.0, 0.0), 0.0)
    assert not checker.stalled((0.2, 0.0), 4.9)
    assert checker.stalled((0.25, 0.0), 5.0)  # 0.25 m in 5 s: no progress
    assert not checker.stalled((0.31, 0.0), 5.1)  # moved: the clock starts again here
    assert not checker.stalled((0.31, 0.0), 10.0) and checker.stalled((0.31, 0.0), 10.1)


def test_driven_path_gives_the_point_a_distance_back():
    path = DrivenPath()
    for x in np.arange(0.0, 2.01, 0.01):
        path.add(x, 0.0)
    gaps = np.diff([p[0] for p in path.points])
    assert (gaps >= 0.05 - 1e-9).all() and (gaps < 0.061).all()  # a point every 5 cm or so
    back = path.back_along(2.0, 0.0, 0.6)
    assert abs(back[0] - 1.4) < 0.061 and back[1] == 0.0
    assert path.back_along(2.0, 0.0, 50.0) == (0.0, 0.0)  # shorter than asked: its oldest point


def test_a_back_up_is_measured_in_a_straight_line_not_along_jitter():
    # The chair drove 2 m, then jittered back and forth 6 cm on the spot while stuck (as against a slope
    # it cannot climb): 0.6 m back along the points is still on the spot; 0.6 m away is back down the way.
    path = DrivenPath()
    for x in np.arange(0.0, 2.01, 0.01):
        path.add(x, 0.0)
    for _ in range(20):
        path.add(1.94, 0.0)
        path.add(2.0, 0.0)
    back = path.back_along(2.0, 0.0, 0.6)
    assert abs(back[0] - 1.4) < 0.061
    assert DrivenPath().back_along(0.0, 0.0, 0.6) is None
    tiny = DrivenPath()
    tiny.add(0.0, 0.0)
    tiny.add(0.06, 0.0)
    assert tiny.back_along(0.06, 0.0, 0.6) is None  # nothing more than 0.1 m back: no back-up


def test_after_a_back_up_the_path_ahead_of_the_chair_is_forgotten_and_the_rest_kept():
    path = DrivenPath()
    for x in np.arange(0.0, 2.01, 0.01):
        path.add(x, 0.0)
    path.truncate_at(1.4, 0.0)  # backed up from 2.0 to 1.4
    assert abs(path.points[-1][0] - 1.4) < 0.031 and abs(path.points[0][0]) < 1e-9
    back = path.back_along(1.4, 0.0, 0.6)
    assert abs(back[0] - 0.8) < 0.061  # the next back-up goes on down the way it came, not forward
    before = list(path.points)
    path.truncate_at(1.4, 0.0)  # a recovery that did not move the chair forgets nothing
    assert list(path.points) == before


def test_a_chair_that_does_not_move_as_commanded_says_so():
    # Open ground, the goal 6 m ahead; from 2 s on the chair stays where it is whatever it is told (a
    # slope too steep for its motors): the stall is put down to that, not to the map.
    poses, decisions, ctrl = run(lambda t: corridor(), (6.0, 0.0), start=(-3.5, 0.0, 0.0), seconds=20.0,
                                 held=lambda t: t >= 2.0)
    stalled = [d for d in decisions if d.state is State.STALLED]
    assert stalled, "no stall while the chair stood still"
    assert stalled[0].reason.startswith(f"stalled ({StallMonitor.NOT_MOVING}): recovery 1")
    # Free, it gets there (at the safety monitor's slowdown speed between the corridor's walls: 0.6 m off).
    free = run(lambda t: corridor(), (6.0, 0.0), start=(-3.5, 0.0, 0.0), seconds=45.0)[1]
    assert free[-1].state is State.REACHED and not any(d.state is State.STALLED for d in free)


def test_a_chair_the_safety_monitor_holds_is_put_down_to_the_monitor_not_to_the_planner():
    # As the last test, but the monitor says why it holds the chair (its tilt rule): the stall names it.
    settings = paper_settings()
    ctrl = NavigationController(settings)
    ctrl.set_goal(6.0, 0.0)

    def scene(t, pose):
        ctrl.note_safety("tilt" if t >= 2.0 else "clear", "leaning over max_tilt_deg 8.0: no forward speed"
                         if t >= 2.0 else "clear")
        return corridor()

    decisions = closed_loop(ctrl, scene, (-3.5, 0.0, 0.0), 200, held=lambda t: t >= 2.0)[1]
    stalled = [d for d in decisions if d.state is State.STALLED]
    assert stalled and stalled[0].reason.startswith(
        "stalled (held by the safety monitor (tilt: leaning over max_tilt_deg 8.0: no forward speed)): recovery 1")


def test_a_stall_is_diagnosed_from_the_route_risk_ahead_route_flips_or_no_headway():
    # What a stall on open tracking cycles is put down to, from the route and the fused map ahead.
    banded = fill(corridor(), 1.0, 2.5, -0.9, 0.9, 0.95)  # risky, not lethal: the route crosses it
    ctrl = NavigationController(paper_settings())
    ctrl.set_goal(6.0, 0.0)
    pose = (0.0, 0.0, 0.0)
    closed_loop(ctrl, lambda t, p: banded, pose, 1)  # one cycle: a route is planned through the band
    ctrl.stall.causes.clear()
    ctrl.stall.causes.extend([ctrl.stall.TRACKING] * 10)  # cycles that were neither blocked, crowded nor held
    assert ctrl._stall_cause(pose).startswith("the route ahead is high risk (mu 0.95 within 3 m)")
    far = (4.0, 0.0, 0.0)  # past the band: nothing risky within 3 m on the way to the goal
    assert ctrl._stall_cause(far).startswith("no headway along the route's cost-to-go in 8 s")
    for bearing in (0.0, 1.4, -1.4, 1.4):  # each new route led off the other way round
        ctrl.stall.route_bearings.append(bearing)
    assert ctrl._stall_cause(far).startswith("the route switched between ways round 3 times")


def test_a_person_who_never_moves_is_a_stall_with_its_reason_then_an_abort():
    # The chair drives down the corridor; 3.5 s in, a person stands in it and never moves.
    clear, standing = corridor(), person_at(corridor(), 3.0, 0.0)
    poses, decisions, ctrl = run(lambda t: clear if t < 3.5 else standing, (6.0, 0.0), start=(-3.5, 0.0, 0.0))
    assert decisions[-1].state is State.ABORTED
    assert "stalled (no route past lethal cells)" in decisions[-1].reason
    assert "3 recoveries did not get the chair nearer the goal" in decisions[-1].reason
    stalled = [d for d in decisions if d.state is State.STALLED]
    steps = {d.reason.split(": ", 2)[-1].split(" (")[0] for d in stalled}
    assert {"waiting", "backing up"} <= steps, steps
    assert any("no route to turn to" in d.reason for d in stalled)  # with no route, no turn
    assert ctrl.recoveries == 3
    # While stalled the status never says it is tracking the route, and it is never silent about it.
    assert all(d.reason.startswith("stalled (") for d in stalled)
    # It backed up (reversing, slowly) along its own path, and never touched the person or a wall.
    backing = [d.command for d in stalled if d.command[0] < 0.0]
    assert backing and all(-0.16 < v < 0.0 for v, _ in backing)
    first = next(i for i, d in enumerate(decisions) if d.state is State.STALLED)
    assert poses[first:, 0].min() < poses[first, 0] - 0.4
    assert not any(outline_hits_lethal(standing, p) for p in poses)


def test_the_turn_faces_the_route_when_its_sweep_is_clear_and_not_otherwise():
    from lrm_nav.core.mppi.costmap import FootprintCostMap
    from lrm_nav.core.mppi.recovery import Recovery, Step

    settings = RecoverySettings(recovery_wait=0.0)
    footprint = paper_settings().footprint_model()
    window = GridGeometry.rolling_window(0.0, 0.0, 10.0, 0.3)
    open_map = FootprintCostMap(np.zeros(window.shape, np.float32), window, footprint)
    recovery = Recovery(settings, "test", 1, 0.0)
    # No driven path: no back-up; then a turn towards a route that leaves at +1.5 rad.
    v, w = recovery.command((0.0, 0.0, 0.0), 0.0, open_map, DrivenPath(), 1.5, 0.1, -1.0, 0)
    assert recovery.step is Step.SPIN and (v, w) == (0.0, settings.spin_yaw_rate)
    assert recovery.skipped == ["no driven path to back along"]
    # A post beside the chair's front corner: turning left would sweep into it.
    mu = np.zeros(window.shape, np.float32)
    mu[17:19, 18] = 1.0  # x in [0.3, 0.6], y in [0, 0.6]
    posts = FootprintCostMap(mu, window, footprint)
    recovery = Recovery(settings, "test", 1, 0.0)
    recovery.command((0.0, 0.0, 0.0), 0.0, posts, DrivenPath(), 1.5, 0.1, -1.0, 0)
    assert "the turn's sweep is not clear" in recovery.skipped and recovery.step is not Step.SPIN


def test_a_person_who_steps_aside_during_the_wait_lets_the_chair_go_on():
    blocked, open_corridor = person_at(corridor(), 3.0, 0.0), corridor()
    # They stand for 12 s: longer than the stall timeout (8 s), shorter than it and the wait.
    poses, decisions, ctrl = run(lambda t: blocked if t < 12.0 else open_corridor, (6.0, 0.0))
    assert decisions[-1].state is State.REACHED, decisions[-1].reason
    assert ctrl.recoveries == 1 and any(d.state is State.STALLED for d in decisions)


def test_a_stall_is_not_counted_while_an_input_is_missing():
    ctrl = NavigationController(paper_settings())
    window = GridGeometry.rolling_window(0.0, 0.0, 10.0, 0.3)
    ctrl.set_fused(np.zeros(window.shape, np.float32), window)
    ctrl.set_goal(4.0, 0.0)
    for i in range(200):  # 20 s with the map stale: held, not stalled
        assert ctrl.watchdog(i * 0.1, i * 0.1, map_at=-10.0).state is State.PAUSED
    assert ctrl.step((0.0, 0.0, 0.0), (0.0, 0.0), 20.0).state is State.ACTIVE
    assert ctrl.recovery is None and ctrl.recoveries == 0


def test_no_back_up_into_what_is_now_behind_the_chair():
    # The chair comes down the corridor and a person stands in it ahead; once it has stopped, a second
    # person stands right behind it: the way back is not clear, so it does not back up.
    ahead = person_at(corridor(), 3.0, 0.0)
    late = {}

    def scene(t, pose):
        if t < 2.0:
            return corridor()
        if t < 10.0:  # down the corridor at the slowdown speed (its walls are 0.6 m off), stopped short of the person
            return ahead
        if "both" not in late:
            late["both"] = person_at(ahead, pose[0] - 1.1, 0.0)
        return late["both"]

    poses, decisions, _ = run(scene, (6.0, 0.0), start=(-3.5, 0.0, 0.0), seconds=45)
    stalled = [d for d in decisions if d.state is State.STALLED]
    assert stalled and any("the way back is not clear" in d.reason for d in stalled)
    assert not any(d.command[0] < 0.0 for d in stalled)
    assert not any(outline_hits_lethal(late["both"], p) for p in poses[110:])


def test_a_goal_beside_a_risky_patch_is_reached_not_approached_for_ever():
    # The study's rho 2.0 run 29: the goal on the edge of a risk-0.5 patch; arriving puts the front of the
    # chair on it. Rollouts that arrived and stood on it paid the patch for the rest of their horizon, so
    # MPPI settled 0.7 m short and crept, "tracking the route", until the run was stuck.
    mu = fill(world_grid(), 5.15, 8.0, -1.5, 1.5, 0.5)
    poses, decisions = drive(mu, (5.0, 0.0), steps=300)
    assert decisions[-1].state is State.REACHED, (decisions[-1].reason, poses[-1])
    assert len(decisions) < 150


def test_a_chair_boxed_in_a_doorway_eases_away_from_the_jamb_on_the_side_that_is_free():
    """Issue 38's doorway: the chair stands in a 1.6 m door, its front-left corner at a jamb (inside the
    footprint's clearance), someone right behind it (no way back), and the route's heading across the
    jamb (no turn towards it). Waiting, backing up and turning are each refused; the ease-away finds the
    slow motion that takes the footprint out of the jamb's clearance and takes no part of the outline
    into a lethal cell, where before the chair would have waited where it stood."""
    from helpers.navigation_world import WORLD

    from lrm_nav.core.mppi.costmap import IN_CLEARANCE, FootprintCostMap
    from lrm_nav.core.mppi.recovery import EASE_MOTIONS, Recovery, Step
    from lrm_nav.core.mppi.models import rollout

    # A wall across y = 1.0 (0.15 thick) with a door x in [-0.8, 0.8]; the chair leaving through it, facing
    # south-west, its front-left corner a hand's breadth off the door's right jamb; a person behind it.
    mu = fill(world_grid(), -9.0, -0.8, 0.95, 1.1, 1.0)
    mu = fill(mu, 0.8, 21.0, 0.95, 1.1, 1.0)
    mu = person_at(mu, 0.1, 1.95)
    costmap = FootprintCostMap(mu, WORLD, paper_settings().footprint_model())
    pose = (0.45, 0.9, -1.9)
    _, depth, hits = costmap.pose_state(*pose)
    assert depth >= 0.0 and hits == 0  # in the jamb's clearance, not in it
    recovery = Recovery(RecoverySettings(recovery_wait=0.0), "held by the safety monitor", 1, 0.0)
    path = DrivenPath()
    for y in np.arange(2.2, 1.0, -0.05):  # it came down through the door from the north
        path.add(0.42, y)
    route_heading = 0.3  # the route turns back east across the jamb
    command = recovery.command(pose, 0.0, costmap, path, route_heading, 0.1, depth, hits)
    assert recovery.step is Step.EASE, recovery.skipped
    assert "the way back is not clear" in recovery.skipped and "the turn's sweep is not clear" in recovery.skipped
    assert command in EASE_MOTIONS and abs(command[0]) <= 0.1 and abs(command[1]) <= 0.25
    # Held for a second, the motion it chose takes the footprint out of the clearance, no outline point into
    # a lethal cell on the way.
    steps = 10
    after = rollout(pose, np.full((steps, 1), command[0], np.float32), np.full((steps, 1), command[1], np.float32), 0.1)
    assert not costmap.collisions(after, depth, hits)[0]
    end = costmap.footprint_values(after.x[-1:], after.y[-1:], after.yaw[-1:], after.cos[-1:], after.sin[-1:])[0, 0]
    assert end < IN_CLEARANCE or end - IN_CLEARANCE < depth - 0.02
    # A chair clear of every clearance has nothing to ease away from: the step passes, and it is not moved.
    open_ground = FootprintCostMap(world_grid(), WORLD, paper_settings().footprint_model())
    _, depth, hits = open_ground.pose_state(0.0, 0.0, 0.0)
    assert depth < 0.0
    recovery = Recovery(RecoverySettings(recovery_wait=0.0), "no headway", 1, 0.0)
    recovery.steps = [Step.EASE, Step.REPLAN]
    assert recovery.command((0.0, 0.0, 0.0), 0.0, open_ground, path, None, 0.1, depth, hits) == (0.0, 0.0)
    assert recovery.done() and not recovery.skipped


def test_a_goal_needing_more_than_goal_tolerance_because_of_the_pose_sigma_is_still_reached():
    """The soak's doorstep and the crossing test: a localised pose of sigma 0.07 m shrinks the reach to
    0.3 - 2 x 0.07 = 0.16 m. The rollouts counted as arrived at goal_tolerance (0.3 m), so none gained by
    going nearer: from 0.15-0.29 m off the goal, three of these five starts stood 0.19-0.26 m off it for
    the 30 s, the other two took 18 s. Each is reached within the reach now."""
    for start in [(2.0, 0.29, 0.0), (2.0, 0.29, 1.57), (1.75, 0.15, 0.5), (2.25, 0.2, 0.0), (1.8, -0.22, -0.8)]:
        ctrl = NavigationController(paper_settings())
        ctrl.set_goal(2.0, 0.0)
        ctrl.set_pose_sigma(0.07)
        assert abs(ctrl.reach_tolerance() - 0.16) < 1e-9
        poses, decisions = closed_loop(ctrl, lambda t, pose: world_grid(), start, 300)
        assert decisions[-1].state is State.REACHED, (start, decisions[-1].reason, poses[-1])
        assert np.hypot(poses[-1][0] - 2.0, poses[-1][1]) <= 0.16 + 0.01
