"""MPPI within the safety monitor's zones (Issue 38): driven closed-loop through a tent's door, what the
controller commands is what the monitor's own rules (core.safety, on the lethal cells as obstacle points)
pass unchanged; with the zones off, the monitor would have to act."""

import math
from dataclasses import replace

import numpy as np
from helpers.navigation_world import WORLD, drive, fill, paper_settings, world_grid

from lrm_nav.core.mppi.controller import State
from lrm_nav.core.mppi.costmap import FootprintCostMap
from lrm_nav.core.mppi.zones import ZoneField, allowed_speed
from lrm_nav.core.q500m import Footprint, ZoneLimits
from lrm_nav.core.safety import SafetyMonitor, SafetySettings, outline_distance


def door_world():
    """A tent wall across the way at x = 4.5 .. 4.8 with a 1.6 m door (y in -0.8 .. 0.8), open ground beyond."""
    mu = world_grid()
    fill(mu, 4.5, 4.8, -10.0, -0.8, 1.0)
    fill(mu, 4.5, 4.8, 0.8, 10.0, 1.0)
    return mu


def lethal_points(mu):
    """Points every 0.05 m over the lethal cells (what a depth camera would return of a wall), world frame."""
    rows, cols = np.nonzero(mu >= 1.0)
    r = WORLD.resolution
    u = np.arange(0.0, r + 1e-9, 0.05)
    du, dv = np.meshgrid(u, u)
    x = WORLD.origin_x + cols[:, None] * r + du.reshape(1, -1)
    y = WORLD.origin_y + rows[:, None] * r + dv.reshape(1, -1)
    return np.stack([x.reshape(-1), y.reshape(-1)], axis=1)


def monitor_changes(poses, decisions, points, settings=SafetySettings()):
    """How many of the controller's commands the monitor's slowdown and approach rules would change, judged
    on ``points`` (each standing for min_points returns) near the chair."""
    monitor = SafetyMonitor(settings)
    zones = settings.zones
    changed = []
    for pose, decision in zip(poses, decisions):
        v, w = decision.command
        if decision.state is not State.ACTIVE or v <= 0.0:
            continue
        c, s = math.cos(pose[2]), math.sin(pose[2])
        d = points - np.array(pose[:2])
        local = np.stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]], axis=1)
        local = local[np.hypot(local[:, 0], local[:, 1]) < 4.0]
        counts = np.full(len(local), float(zones.min_points))
        near = outline_distance(local, zones.outline)
        slowed = (near <= zones.slowdown_distance).any() and v > zones.slowdown_speed + 1e-6
        factor = monitor._approach_factor(local, counts, v, w)
        if slowed or factor < 1.0:
            changed.append((tuple(round(p, 2) for p in pose), round(v, 3), round(float(near.min()), 2), factor))
    return changed


def test_through_a_door_the_monitor_passes_every_command_and_would_not_without_the_zones():
    mu = door_world()
    settings = paper_settings()
    poses, decisions = drive(mu, (8.0, 0.0, 0.0), settings, steps=300)
    assert any(d.state is State.REACHED for d in decisions)
    points = lethal_points(mu)
    assert monitor_changes(poses, decisions, points) == []
    # Without the zones MPPI drives at the door at full speed: the monitor has to slow it.
    bare = replace(settings, zone_governor=False,
                   critics=replace(settings.critics, critics=tuple(c for c in settings.critics.critics if c != "zones")))
    poses, decisions = drive(mu, (8.0, 0.0, 0.0), bare, steps=300)
    assert len(monitor_changes(poses, decisions, points)) > 5


def test_the_clearance_is_the_outlines_distance_to_the_wall():
    mu = world_grid()
    fill(mu, 3.0, 3.3, -10.0, 10.0, 1.0)  # cells from x = 3.0 (the grid's 0.3 m lattice from -9.0)
    window = WORLD  # the controller's window would be a part of it: the field does not care
    costmap = FootprintCostMap(mu, window, Footprint.q500m(), 1.0)
    field = ZoneField(costmap)
    footprint = Footprint.q500m()
    for x in (0.0, 0.8, 1.5):
        # The outline's front is length/2 ahead of base_link. The circles cover the padded outline, so the
        # clearance is a lower bound: by the padding and the front circle's bulge, about 0.2 m here.
        expected = 3.0 - x - footprint.length / 2.0
        got = field.clearance(x, 0.0, 0.0)
        assert expected - 0.25 <= got <= expected, (x, got, expected)
    assert field.clearance(2.8, 0.0, 0.0) == 0.0  # touching


def test_the_speed_allowed_brakes_into_the_band_and_holds_it():
    limits = ZoneLimits()
    assert allowed_speed(0.5, limits, 0.5, 0.8) == limits.slowdown_speed
    assert allowed_speed(0.1, limits, 0.5, 0.8) == 0.0
    assert allowed_speed(5.0, limits, 0.5, 0.8) == 0.8
    # From the speed allowed 0.5 m before the band, braking at 0.5 m/s^2 arrives at the band at 0.3 m/s.
    v = float(allowed_speed(limits.slowdown_distance + 0.5, limits, 0.5, 0.8))
    assert math.isclose(v * v - 2 * 0.5 * 0.5, limits.slowdown_speed ** 2, rel_tol=1e-6)
