"""Each critic on its own: what its term measures, that disabled gives zeros, the power, the arrival mask;
and the clearance escape, a safety step the optimizer adds whatever the critics list says."""

import numpy as np
import pytest

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.mppi.costmap import IN_CLEARANCE, FootprintCostMap
from lrm_nav.core.mppi.critics import (CRITICS, INTRUSION_COST, CriticData, CriticsSettings, HeadingCritic,
                                       RiskCritic, RouteCritic, TerminalDistanceCritic, TwirlingCritic,
                                       clearance_escape)
from lrm_nav.core.mppi.models import rollout
from lrm_nav.core.mppi.optimizer import MPPIOptimizer, MPPISettings
from lrm_nav.core.q500m import Footprint

H, K = 5, 3


def batch(v=(0.5, 0.0, 0.5), w=(0.0, 0.0, 0.5), footprint=None, arrived=None, start_depth=-1.0, target=(2.0, 0.0)):
    """K rollouts of H steps of 0.1 s from the origin facing +x, each at its own (v, w)."""
    yaw_rate = np.tile(np.float32(w), (H, 1))
    r = rollout((0.0, 0.0, 0.0), np.tile(np.float32(v), (H, 1)), yaw_rate, 0.1)
    fp = np.zeros((H, K), np.float32) if footprint is None else np.asarray(footprint, np.float32)
    return CriticData(r, None, target, fp, np.zeros(K, bool), start_depth, arrived=arrived, yaw_rate=yaw_rate)


def settings(name, **values):
    return getattr(CriticsSettings(), name).__class__(**values)


def test_risk_sums_the_footprints_mu_capped_at_one_and_stops_at_the_goal():
    footprint = np.full((H, K), 0.5, np.float32)
    footprint[:, 2] = 3.0  # a lethal clearance value counts as 1 per step
    critic = RiskCritic(settings("risk"))
    assert np.allclose(critic.term(batch(footprint=footprint)), [2.5, 2.5, 5.0])
    arrived = np.zeros((H, K), bool)
    arrived[1:, 0] = True  # rollout 0 reaches the goal at step 2 (index 1): steps after it do not count
    assert np.allclose(critic.term(batch(footprint=footprint, arrived=arrived)), [1.0, 2.5, 5.0])


def test_terminal_is_the_distance_left_and_nil_for_a_rollout_that_arrived():
    critic = TerminalDistanceCritic(settings("terminal"))
    term = critic.term(batch())
    assert np.isclose(term[1], 2.0) and term[0] < term[1]  # standing still leaves 2 m; driving, less
    arrived = np.zeros((H, K), bool)
    arrived[-1, 0] = True
    assert critic.term(batch(arrived=arrived))[0] == 0.0


def test_heading_is_the_squared_bearing_error_at_the_horizon():
    critic = HeadingCritic(settings("heading"))
    term = critic.term(batch(target=(0.0, 2.0)))  # the target straight to the left
    assert np.isclose(term[1], (np.pi / 2) ** 2, atol=1e-5)  # still facing +x: a quarter turn off
    assert term[2] < term[1]  # turning left closes the error
    assert critic.term(batch(target=(0.05, 0.0)))[1] == 0.0  # within ``near`` of the target: no term


def test_route_is_nothing_without_a_route():
    assert np.all(RouteCritic(settings("route")).term(batch()) == 0.0)


def test_twirling_is_the_mean_turn_rate_up_to_arrival_as_far_as_the_chair_faces_its_way():
    critic = TwirlingCritic(settings("twirling"))
    term = critic.term(batch(w=(0.0, -0.4, 0.5)))  # the target straight ahead
    assert np.allclose(term, [0.0, 0.4, 0.5])  # either way round, the same per rad/s
    # Up to a quarter turn off the way, in full; 120 degrees off, half of it; facing away (a goal behind): nothing.
    assert np.allclose(critic.term(batch(w=(0.0, -0.4, 0.5), target=(1.0, 1.5))), [0.0, 0.4, 0.5])
    assert np.allclose(critic.term(batch(w=(0.0, -0.4, 0.5), target=(-1.0, 3.0 ** 0.5))), [0.0, 0.2, 0.25],
                       atol=1e-6)
    assert np.allclose(critic.term(batch(w=(0.0, -0.4, 0.5), target=(-2.0, 0.0))), 0.0, atol=1e-6)
    arrived = np.zeros((H, K), bool)
    arrived[3:, 1] = True  # rollout 1 turns its way to the goal: what the goal asks for
    assert np.allclose(critic.term(batch(w=(0.3, 0.3, 0.5), arrived=arrived)), [0.3, 0.0, 0.5])


@pytest.mark.parametrize("name", sorted(CRITICS))
def test_a_disabled_critic_adds_nothing_and_power_raises_its_weighted_term(name):
    data = batch(footprint=np.full((H, K), 0.4, np.float32), target=(1.0, 1.0))
    assert name in ("route", "zones") or np.any(CRITICS[name](settings(name)).term(data) != 0.0)  # a term here
    on = CRITICS[name](settings(name, weight=2.0))
    off = CRITICS[name](settings(name, weight=2.0, enabled=False))
    squared = CRITICS[name](settings(name, weight=2.0, power=2))
    assert np.all(off.score(data) == 0.0)
    assert np.allclose(on.score(data), 2.0 * on.term(data))
    assert np.allclose(squared.score(data), (2.0 * on.term(data)) ** 2, rtol=1e-5)


def test_the_clearance_escape_counts_only_inside_a_clearance_and_whatever_the_critics():
    footprint = np.full((H, K), IN_CLEARANCE + 0.1, np.float32)
    footprint[:, 1] = IN_CLEARANCE + 0.3  # rollout 1 goes deeper
    assert np.all(clearance_escape(batch(footprint=footprint)) == 0.0)  # the chair's pose is clear
    inside = clearance_escape(batch(footprint=footprint, start_depth=0.1))
    assert np.allclose(inside, INTRUSION_COST * np.array([0.5, 1.5, 0.5]), rtol=1e-5)
    # The optimizer adds it even with the risk critic dropped from the list.
    geometry = GridGeometry.covering(-2.0, -2.0, 2.0, 2.0, 0.1)
    mu = np.zeros(geometry.shape, np.float32)
    mu[:, 21:] = 1.0  # lethal just ahead of the chair: its front is inside the clearance
    costmap = FootprintCostMap(mu, geometry, Footprint(1.10, 0.62, 0.0, 0.05))
    depth = costmap.pose_state(0.0, 0.0, 0.0)[1]
    assert depth > 0.0
    v = np.zeros((H, 4), np.float32)
    w = np.zeros((H, 4), np.float32)
    v[:, 0] = -0.3  # backing out
    v[:, 1] = 0.3  # in deeper
    for critics in (("risk", "terminal"), ("terminal",)):
        optimizer = MPPIOptimizer(MPPISettings(samples=4, horizon=H), CriticsSettings(critics=critics))
        costs, _, _ = optimizer.score(v, w, (0.0, 0.0, 0.0), costmap, (-1.0, 0.0), depth, 0)
        assert costs[1] > costs[2] > costs[0], (critics, costs)  # deeper costs most, out least
