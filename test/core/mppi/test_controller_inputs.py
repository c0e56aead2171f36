"""What the controller's core refuses by itself, whatever its node let through: empty maps, goals too far
to compute with, and rollouts whose costs are not numbers."""

import math

import numpy as np
import pytest

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.mppi.controller import ControllerSettings, NavigationController, State
from lrm_nav.core.mppi.optimizer import MPPISettings

WINDOW = GridGeometry.rolling_window(0.0, 0.0, 10.0, 0.3)


def controller():
    c = NavigationController(ControllerSettings(mppi=MPPISettings(samples=64, horizon=12, noise_bank=0)))
    c.set_fused(np.zeros(WINDOW.shape, np.float32), WINDOW)
    c.set_goal(3.0, 0.0)
    return c


@pytest.mark.parametrize("width,height", [(0, 0), (0, 34), (34, 0)])
def test_an_empty_fused_map_is_refused_and_the_held_one_kept(width, height):
    # With no slope or static map held, an empty fused map reached the route search (extra.min() of an
    # empty array) at the next replan and killed the node.
    c = controller()
    with pytest.raises(ValueError, match="empty fused map"):
        c.set_fused(np.zeros((height, width), np.float32), GridGeometry(0.3, width, height, -5.1, -5.1))
    decision = c.step((0.0, 0.0, 0.0), (0.0, 0.0), 10.0)
    assert decision.state is State.ACTIVE and decision.route is not None


def test_an_empty_precomputed_map_is_refused():
    c = controller()
    with pytest.raises(ValueError, match="empty static map"):
        c.set_precomputed("static", np.zeros((0, 0), np.float32), GridGeometry(0.3, 0, 0))
    assert "static" not in c.precomputed


@pytest.mark.parametrize("goal", [(1e300, 0.0), (math.nan, 0.0), (0.0, -math.inf), (2e7, 0.0)])
def test_a_goal_the_rollouts_cannot_compute_with_is_refused_and_the_old_one_kept(goal):
    c = controller()
    with pytest.raises(ValueError, match="goal"):
        c.set_goal(*goal)
    assert c.goal == (3.0, 0.0, 0.0)
    decision = c.step((0.0, 0.0, 0.0), (0.0, 0.0), 10.0)
    assert decision.state is State.ACTIVE and decision.command[0] > 0.0


def test_rollouts_whose_costs_are_not_numbers_stop_the_chair_and_say_so():
    # A target beyond float32 makes every rollout's terminal cost NaN; the optimizer used to average
    # them into a zero command and call it tracking.
    c = controller()
    result = c.optimizer.optimize((0.0, 0.0, 0.0), (0.0, 0.0), c.costmap, (1e39, 0.0))
    assert result.blocked and result.command == (0.0, 0.0)
