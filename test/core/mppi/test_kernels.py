"""The MPPI building blocks against plain step-by-step references: the rate limit, the rollout, the
footprint's collision lookups and the route field."""

import math

import numpy as np
import pytest

from lrm_nav.core.grid import GridGeometry
from lrm_nav.core.mppi.costmap import IN_CLEARANCE, OFF_MAP, FootprintCostMap, footprint_outline
from lrm_nav.core.mppi.route import RouteField
from lrm_nav.core.mppi.models import Rollout, perturbed, rate_limit, rollout
from lrm_nav.core.q500m import Footprint

RNG = np.random.default_rng(7)


def test_rate_limit_matches_the_definition_and_respects_every_limit():
    u = RNG.normal(0.3, 0.4, size=(30, 50)).astype(np.float32)
    expected = np.empty_like(u)
    for j in range(u.shape[1]):
        level, before = 0.2, 0.2
        for t in range(u.shape[0]):
            level += min(max(u[t, j] - before, -0.05), 0.05)
            before = u[t, j]
            expected[t, j] = min(max(level, 0.0), 0.8)
    out = rate_limit(u.copy(), 0.2, 0.0, 0.8, 0.05)
    np.testing.assert_allclose(out, expected, atol=1e-5)
    assert out.min() >= 0.0 and out.max() <= 0.8
    steps = np.diff(np.vstack([np.full((1, 50), 0.2, np.float32), out]), axis=0)
    assert np.abs(steps).max() <= 0.05 + 1e-6
    assert np.ptp(out[-1]) > 0.3  # the speed wanders over its range within the horizon


def test_perturbed_samples_keep_the_nominal_and_a_stop():
    noise = RNG.standard_normal((10, 6)).astype(np.float32)
    nominal = np.linspace(0.1, 0.5, 10).astype(np.float32)
    u = perturbed(noise, 0.2, nominal)
    np.testing.assert_allclose(u[:, 2:], nominal[:, None] + 0.2 * noise[:, 2:], atol=1e-6)
    np.testing.assert_array_equal(u[:, 0], nominal)
    assert not u[:, 1].any()


def test_rollout_is_explicit_euler_step_by_step():
    v = RNG.uniform(0.0, 0.8, size=(40, 20)).astype(np.float32)
    w = RNG.uniform(-0.8, 0.8, size=(40, 20)).astype(np.float32)
    state = (1.5, -2.0, 2.9)
    r = rollout(state, v, w, 0.1)
    for j in range(20):
        x, y, yaw = state
        for t in range(40):
            x += v[t, j] * math.cos(yaw) * 0.1
            y += v[t, j] * math.sin(yaw) * 0.1
            yaw += w[t, j] * 0.1
            assert abs(r.x[t, j] - x) < 1e-4 and abs(r.y[t, j] - y) < 1e-4 and abs(r.yaw[t, j] - yaw) < 1e-4
    np.testing.assert_allclose(r.cos, np.cos(r.yaw), atol=1e-6)
    np.testing.assert_allclose(r.sin, np.sin(r.yaw), atol=1e-6)


def _post_map():
    geometry = GridGeometry(0.3, 30, 30, -4.5, -4.5)
    x, y = geometry.cell_centers()
    mu = np.full(geometry.shape, 0.2, np.float32)
    lethal = (np.abs(x - 0.15) < 0.2) & (np.abs(y - 0.15) < 0.2)  # one lethal cell: [0, 0.3] x [0, 0.3]
    mu[lethal] = 1.0
    return FootprintCostMap(mu, geometry, Footprint(1.10, 0.62, 0.0, 0.05)), geometry


def _distance_to_square(px, py, lo=0.0, hi=0.3):
    dx = np.maximum(np.maximum(lo - px, px - hi), 0.0)
    dy = np.maximum(np.maximum(lo - py, py - hi), 0.0)
    return np.hypot(dx, dy)


def test_footprint_lookup_never_misses_a_lethal_cell_and_is_not_much_more_cautious():
    costmap, _ = _post_map()
    n = 4000
    x = RNG.uniform(-1.5, 1.8, size=(n, 1)).astype(np.float32)
    y = RNG.uniform(-1.5, 1.8, size=(n, 1)).astype(np.float32)
    yaw = RNG.uniform(-math.pi, math.pi, size=(n, 1)).astype(np.float32)
    values = costmap.footprint_values(x, y, yaw)
    # The exact clearance of the three circles from the lethal square, pose by pose.
    nearest = np.min([_distance_to_square(x + o * np.cos(yaw), y + o * np.sin(yaw)) for o in costmap.offsets],
                     axis=0)
    touching = nearest < costmap.radius
    assert touching.any() and (~touching).any()
    assert (values[touching] >= IN_CLEARANCE).all()  # never a miss: safety
    far = nearest > costmap.radius + 2 * costmap.fine_resolution  # beyond the fine cell's rounding
    assert (values[far] < IN_CLEARANCE).all()
    assert np.allclose(values[far & (nearest > 1.0)], 0.2)  # the risk around it, read over the footprint


def test_off_the_map_or_nan_pose_is_off_the_known_map():
    costmap, _ = _post_map()
    x = np.array([[9.0, 0.0, np.nan]], np.float32)
    y = np.array([[0.0, -9.0, 0.0]], np.float32)
    values = costmap.footprint_values(x, y, np.zeros_like(x))
    assert (values >= OFF_MAP).all()


def test_outline_hits_count_the_outline_points_in_lethal_squares():
    costmap, _ = _post_map()
    points = footprint_outline(Footprint(1.10, 0.62, 0.0, 0.05))
    n = 500
    x = RNG.uniform(-1.0, 1.3, size=(n, 1))
    y = RNG.uniform(-1.0, 1.3, size=(n, 1))
    yaw = RNG.uniform(-math.pi, math.pi, size=(n, 1))
    hits = costmap.outline_hits(x, y, yaw)
    px = x + points[:, 0] * np.cos(yaw) - points[:, 1] * np.sin(yaw)
    py = y + points[:, 0] * np.sin(yaw) + points[:, 1] * np.cos(yaw)
    inside = (px >= 0.0) & (px < 0.3) & (py >= 0.0) & (py < 0.3)
    expected = inside.sum(axis=1, keepdims=True)
    assert (expected > 0).sum() > 20
    assert (np.abs(hits - expected) <= 1).all()  # a point exactly on an edge may round either way
    assert (hits == expected).mean() > 0.95
    # Skipping the poses whose circles are clear changes no count: the circles cover the outline.
    values = costmap.footprint_values(x, y, yaw)
    assert (values < IN_CLEARANCE).any()
    np.testing.assert_array_equal(costmap.outline_hits(x, y, yaw, values=values), hits)


@pytest.mark.parametrize("start_hits", [0, 4])
def test_collisions_of_a_chair_inside_a_clearance_count_the_outline_at_every_step(start_hits):
    costmap, _ = _post_map()
    h, k = 12, 300
    # Rollouts wandering round the post, some off the map's edge.
    x = (RNG.uniform(-1.5, 1.8, size=(1, k)) + np.cumsum(RNG.normal(0, 0.1, size=(h, k)), axis=0)).astype(np.float32)
    y = (RNG.uniform(-1.5, 1.8, size=(1, k)) + np.cumsum(RNG.normal(0, 0.1, size=(h, k)), axis=0)).astype(np.float32)
    x[:, :30] += 3.5  # these near the map's edge at 4.5 m
    yaw = RNG.uniform(-math.pi, math.pi, size=(h, k)).astype(np.float32)
    assert (x > 4.5).any(axis=0).sum() > 3
    r = Rollout(x, y, yaw, np.cos(yaw), np.sin(yaw))
    values = costmap.footprint_values(x, y, yaw)
    hits = costmap.outline_hits(x, y, yaw, values=values)
    expected = (hits > start_hits).any(axis=0) | (values.max(axis=0) >= OFF_MAP)
    assert 10 < expected.sum() < k - 10
    np.testing.assert_array_equal(costmap.collisions(r, 0.1, start_hits), expected)
    np.testing.assert_array_equal(costmap.collisions(r, 0.1, start_hits, values), expected)


def test_route_field_is_the_distance_to_the_route_and_zero_off_its_grid():
    geometry = GridGeometry(0.3, 40, 20, 0.0, 0.0)
    route = np.array([[0.15, 3.15], [6.15, 3.15], [11.85, 3.15]])
    field = RouteField(route, geometry)
    x = np.array([[3.0, 3.0, 3.0, 30.0]])
    y = np.array([[3.15, 4.95, 1.05, 3.15]])
    np.testing.assert_allclose(field.lookup(x, y), [[0.0, 1.8, 2.1, 0.0]], atol=1e-5)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_route_field_treats_non_finite_points_as_off_the_grid(bad):
    geometry = GridGeometry(0.3, 10, 10, 0.0, 0.0)
    field = RouteField(np.array([[0.15, 0.15], [2.85, 0.15]]), geometry)
    assert field.lookup(np.array([[bad]]), np.array([[1.0]]))[0, 0] == 0.0
