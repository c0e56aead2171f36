"""Fusion rules checked by hand on small grids (INTERFACES.md, "Fusion")."""

import numpy as np
import pytest

from lrm_nav.core.fusion import FUSION_METHODS, FusionRule, fuse, to_risk_percent

NAN = np.nan


def stack(*layers):
    return np.array(layers, dtype=np.float32)


def test_two_half_risks_compound_under_noisy_or_but_not_under_max():
    # The case that motivates the paper: two independent 50% hazards.
    layers = stack([[50.0]], [[50.0]])
    assert fuse(layers, FusionRule("noisy_or"))[0, 0] == pytest.approx(0.75)
    assert fuse(layers, FusionRule("max"))[0, 0] == pytest.approx(0.5)
    assert to_risk_percent(fuse(layers, FusionRule("noisy_or")))[0, 0] == 75


def test_noisy_or_by_hand_over_four_layers():
    layers = stack([[10.0, 0.0]], [[20.0, 0.0]], [[30.0, 0.0]], [[40.0, 100.0]])
    expected = 1 - (0.9 * 0.8 * 0.7 * 0.6)  # 0.6976
    fused = fuse(layers, FusionRule("noisy_or"))
    assert fused[0, 0] == pytest.approx(expected, abs=1e-6)
    assert fused[0, 1] == pytest.approx(1.0)
    assert to_risk_percent(fused).tolist() == [[70, 100]]


def test_max_takes_the_highest_layer():
    layers = stack([[10.0, 80.0]], [[30.0, 20.0]], [[0.0, 0.0]])
    np.testing.assert_allclose(fuse(layers, FusionRule("max")), [[0.3, 0.8]], atol=1e-6)


def test_log_odds_with_the_clamp():
    eps = 0.01
    # 0.5 carries no evidence; 0 is clamped to eps, so logit(0.01) = -4.595 per zero layer.
    layers = stack([[50.0, 90.0, 0.0, 100.0]], [[50.0, 90.0, 0.0, 100.0]])
    fused = fuse(layers, FusionRule("log_odds", log_odds_eps=eps))
    logit = lambda p: np.log(p / (1 - p))  # noqa: E731
    sigmoid = lambda z: 1 / (1 + np.exp(-z))  # noqa: E731
    assert fused[0, 0] == pytest.approx(0.5)
    assert fused[0, 1] == pytest.approx(sigmoid(2 * logit(0.9)), abs=1e-6)  # 0.9878
    assert fused[0, 2] == pytest.approx(sigmoid(2 * logit(eps)), abs=1e-7)
    assert fused[0, 3] == pytest.approx(sigmoid(2 * logit(1 - eps)), abs=1e-6)  # clamped, < 1
    assert fused[0, 3] < 1.0


def test_log_odds_dilutes_a_lone_non_obstacle_hazard():
    # Slope at 80 among three safe layers: log-odds nearly erases it, Noisy-OR keeps it.
    layers = stack([[80.0]], [[0.0]], [[0.0]], [[0.0]])
    assert fuse(layers, FusionRule("log_odds", log_odds_eps=0.01))[0, 0] < 0.01
    assert fuse(layers, FusionRule("noisy_or"))[0, 0] == pytest.approx(0.8)


@pytest.mark.parametrize("method", FUSION_METHODS)
def test_lethal_obstacle_cells_stay_lethal_under_every_method(method):
    # Layers: slope, terrain, static, dynamic; static lethal at (0,0), dynamic lethal at (0,1).
    layers = stack([[0.0, 0.0, 80.0]], [[0.0, 0.0, 0.0]], [[100.0, 0.0, 0.0]], [[0.0, 100.0, 0.0]])
    fused = fuse(layers, FusionRule(method), lethal_layers=[False, False, True, True])
    assert fused[0, 0] == 1.0
    assert fused[0, 1] == 1.0
    assert fused[0, 2] < 1.0


def test_none_is_zero_except_lethal_obstacles():
    layers = stack([[80.0, 100.0, 0.0]], [[65.0, 100.0, 0.0]], [[0.0, 0.0, 100.0]], [[0.0, 0.0, 0.0]])
    fused = fuse(layers, FusionRule("none"), lethal_layers=[False, False, True, True])
    # A slope or terrain 100 is not an obstacle: the risk-unaware baseline ignores it.
    assert fused.tolist() == [[0.0, 0.0, 1.0]]


def test_lethal_in_a_non_obstacle_layer_is_not_forced_under_log_odds():
    layers = stack([[100.0]], [[0.0]])
    fused = fuse(layers, FusionRule("log_odds", log_odds_eps=0.01), lethal_layers=[False, False])
    assert fused[0, 0] == pytest.approx(0.5)  # logit(0.99) + logit(0.01) = 0


def test_unknown_cells_count_as_unknown_risk():
    layers = stack([[NAN, NAN]], [[50.0, NAN]])
    np.testing.assert_allclose(fuse(layers, FusionRule("noisy_or", unknown_risk=0.0)), [[0.5, 0.0]], atol=1e-6)
    np.testing.assert_allclose(fuse(layers, FusionRule("noisy_or", unknown_risk=0.2)),
                               [[1 - 0.8 * 0.5, 1 - 0.8 * 0.8]], atol=1e-6)
    np.testing.assert_allclose(fuse(layers, FusionRule("max", unknown_risk=0.6)), [[0.6, 0.6]], atol=1e-6)


def test_unknown_obstacle_cell_is_not_lethal():
    layers = stack([[0.0]], [[NAN]])
    assert fuse(layers, FusionRule("none"), lethal_layers=[False, True])[0, 0] == 0.0


def test_fuse_handles_any_number_of_layers_and_full_grids():
    rng = np.random.default_rng(0)
    layers = rng.integers(0, 101, size=(7, 20, 30)).astype(np.float32)
    expected = 1 - np.prod(1 - layers / 100.0, axis=0)
    np.testing.assert_allclose(fuse(layers, FusionRule("noisy_or")), expected, atol=1e-5)
    assert fuse(np.zeros((0, 3, 4)), FusionRule("noisy_or")).shape == (3, 4)


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError, match="unknown fusion method"):
        fuse(stack([[0.0]]), FusionRule("sum"))
    with pytest.raises(ValueError, match="unknown_risk"):
        fuse(stack([[0.0]]), FusionRule("max", unknown_risk=2.0))
    with pytest.raises(ValueError, match="lethal_layers"):
        fuse(stack([[0.0]]), FusionRule("max"), lethal_layers=[True, False])
    with pytest.raises(ValueError, match="log_odds_eps"):
        fuse(stack([[0.0]]), FusionRule("log_odds", log_odds_eps=0.0))


def test_risk_percent_rounds_halves_up():
    assert to_risk_percent(np.array([0.004, 0.005, 0.745, 0.755, 1.2, -0.1])).tolist() == [0, 1, 75, 76, 100, 0]
