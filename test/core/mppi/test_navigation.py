"""The controller in closed loop on a kinematic chair: the paper's cases plus the route and safety."""

import numpy as np
import pytest
from helpers.navigation_world import PAPER_MPPI, drive, fill, outline_hits_lethal, world_grid

from lrm_nav.core.mppi.controller import State


def reached(decisions):
    return decisions[-1].state is State.REACHED


def assert_never_lethal(mu, poses):
    hits = [i for i, p in enumerate(poses) if outline_hits_lethal(mu, p)]
    assert not hits, f"outline in a lethal cell at steps {hits[:5]}"


def test_reaches_a_goal_5_m_ahead_in_an_empty_grid():
    poses, decisions = drive(world_grid(), (5.0, 0.0))
    assert reached(decisions), decisions[-1].reason
    assert np.hypot(*(poses[-1][:2] - [5.0, 0.0])) <= 0.3 + 0.1
    assert len(decisions) < 150  # about 5 m at up to 0.8 m/s, with acceleration limits


@pytest.mark.parametrize("precomputed", [False, True])
def test_goal_behind_a_wall_through_a_gap_to_the_side(precomputed):
    mu = fill(world_grid(), 2.7, 3.3, -10, 10, 1.0)  # a lethal wall across the straight line at x = 3
    mu = fill(mu, 2.0, 4.0, 0.9, 2.1, 0.0)  # a 1.2 m gap centred 1.5 m to the side
    poses, decisions = drive(mu, (6.0, 0.0), precomputed=precomputed)
    assert reached(decisions), decisions[-1].reason
    assert_never_lethal(mu, poses)
    crossing = poses[np.argmin(np.abs(poses[:, 0] - 3.0))]
    assert 0.9 < crossing[1] < 2.1  # it went through the gap


def test_detours_round_a_risk_80_patch_when_a_free_way_exists():
    mu = fill(world_grid(), 2.0, 4.0, -1.0, 1.0, 0.8)
    poses, decisions = drive(mu, (6.0, 0.0))
    assert reached(decisions), decisions[-1].reason
    x, y = poses[:, 0], poses[:, 1]
    inside = (x > 2.0) & (x < 4.0) & (np.abs(y) < 1.0)
    assert not inside.any(), "drove into the risk-80 patch although a way round was free"


def test_crosses_a_risk_80_band_when_it_is_the_only_way():
    mu = fill(world_grid(), 2.4, 3.6, -11, 11, 0.8)  # spans the whole world: no way round
    poses, decisions = drive(mu, (6.0, 0.0))
    assert reached(decisions), decisions[-1].reason
    assert (poses[:, 0] > 3.6).any()


def test_a_gap_narrower_than_the_chair_stops_it_instead_of_squeezing_through():
    mu = fill(world_grid(), 2.7, 3.3, -11, 11, 1.0)
    mu = fill(mu, 2.0, 4.0, -0.3, 0.3, 0.0)  # a 0.6 m gap: the chair is 0.62 m wide
    poses, decisions = drive(mu, (6.0, 0.0), steps=250)
    assert not reached(decisions)
    assert_never_lethal(mu, poses)
    assert poses[:, 0].max() < 3.0
    assert np.hypot(*(poses[-1][:2] - poses[-20][:2])) < 0.05  # it has stopped
    assert any(d.state is State.BLOCKED or d.command == (0.0, 0.0) for d in decisions[-10:])


def test_the_shipped_controller_runs_the_papers_mppi():
    from lrm_nav.core.settings import to_flat
    from lrm_nav.core.stack import MPPIControllerSettings
    from lrm_nav.io.config import load_settings

    shipped = to_flat(load_settings(MPPIControllerSettings, "mppi_controller"))
    assert {k: shipped[k] for k in PAPER_MPPI} == PAPER_MPPI


def test_a_chair_that_finds_itself_too_close_backs_out_instead_of_freezing():
    # The map changed under it: a wall cell (x in [0.9, 1.2]) now lies within the footprint's clearance
    # of a chair at x = 0.2 facing it (its front 0.15 m from the wall, its corners 0.33 m as it turns).
    # It may not touch the wall, but it must be able to turn away and leave.
    mu = fill(world_grid(), 0.9, 1.2, -10, 10, 1.0)
    poses, decisions = drive(mu, (-3.0, 0.0), start=(0.2, 0.0, 0.0), steps=300)
    assert reached(decisions), decisions[-1].reason
    assert_never_lethal(mu, poses)


def test_a_fused_map_whose_cells_do_not_match_its_grid_is_refused():
    from lrm_nav.core.grid import GridGeometry
    from lrm_nav.core.mppi.controller import ControllerSettings, NavigationController

    controller = NavigationController(ControllerSettings())
    with pytest.raises(ValueError, match="cells on a grid of"):
        controller.set_fused(np.zeros((34, 0), np.float32), GridGeometry(0.3, 34, 34, -5.1, -5.1))
    assert controller.costmap is None  # nothing half-prepared
