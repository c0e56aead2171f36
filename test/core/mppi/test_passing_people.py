"""A person who keeps crossing the chair's way: the chair waits for its gap and goes, rather than turning
on the spot after every gap the person leaves behind them."""

import math

import numpy as np
from helpers.navigation_world import closed_loop, fill, outline_hits_lethal, world_grid

from lrm_nav.core.mppi.controller import NavigationController, State
from lrm_nav.core.stack import MPPIControllerSettings
from lrm_nav.io.config import load_settings


def pacing_person(phase: float):
    """The crossing test's walker in the controller's world: 1 m/s to and fro across the chair's way 1.8 m
    ahead (x from -2.5 to 2.5 at y = -1.8), lethal where they are and where they were in the last second
    (the dynamic layer's memory, ``decay``)."""

    def scene(t, pose):
        mu = world_grid()
        for back in np.arange(0.0, 1.01, 0.25):
            s = (t - back + phase) % 10.0
            x = -2.5 + s if s < 5.0 else 2.5 - (s - 5.0)
            fill(mu, x - 0.3, x + 0.3, -2.1, -1.5, 1.0)
        return mu

    return scene


def turning(poses) -> tuple[float, float]:
    """(all the turning, the longest turn one way), in degrees."""
    steps = np.diff(np.unwrap([p[2] for p in poses]))
    longest = run = 0.0
    for step in steps:
        run = run + step if run * step >= 0.0 else step
        longest = max(longest, abs(run))
    return math.degrees(np.abs(steps).sum()), math.degrees(longest)


WITH_TWIRLING = ["risk", "terminal", "heading", "route", "zones", "twirling"]


def cross(phase: float, **overrides):
    overrides = {"critics": WITH_TWIRLING, **overrides}
    settings = load_settings(MPPIControllerSettings, "mppi_controller", overrides=overrides).controller
    ctrl = NavigationController(settings)
    ctrl.set_goal(0.0, -4.0)
    scene = pacing_person(phase)
    poses, decisions = closed_loop(ctrl, scene, (0.0, 0.0, -math.pi / 2), 600)
    # Steps where the chair moved into a cell its map had lethal (the person walks into a chair standing in
    # their way: they do not give way in this world, the simulation's walkers do).
    dt = settings.mppi.dt
    driven_in = [i for i in range(len(poses) - 1)
                 if outline_hits_lethal(mu := scene(i * dt, poses[i]), poses[i + 1])
                 and not outline_hits_lethal(mu, poses[i])]
    return poses, decisions, driven_in


def test_with_the_twirling_critic_a_person_pacing_across_the_way_is_passed_with_less_turning_on_the_spot():
    """Five crossings, the person met at five points of their walk. Without the twirling critic (the default):
    one never got past in 60 s (1330 degrees one way round: the route round the person moved with them, and
    the chair turned after it), the others took 19-56 s, and the five turned 4306 degrees in all. With it:
    21-56 s, 3006 degrees in all; still up to 476 degrees one way in one crossing (this person never gives
    way, the simulation's do)."""
    total = 0.0
    for phase in (0.0, 2.0, 4.0, 6.0, 8.0):
        poses, decisions, driven_in = cross(phase)
        assert decisions[-1].state is State.REACHED, (phase, decisions[-1].reason, poses[-1])
        assert not driven_in, (phase, driven_in[:5])  # never into the person
        total += turning(poses)[0]
    assert total <= 3300.0, total
