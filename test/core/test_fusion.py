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


def logit(p):
    return np.log(p / (1 - p))


def sigmoid(z):
    return 1 / (1 + np.exp(-z))


L0 = logit(0.01)  # the prior's log-odds, -4.595


def test_log_odds_by_hand_against_the_prior():
    # Four layers per cell. (0) all safe: the prior itself, 1 % as published. (1) one hazard of 0.5
    # alone: itself. (2) two agreeing 0.5 hazards: l0 + 2 (0 - l0) = -l0, 0.99. (3) 0.2 and 0.3: each adds
    # its evidence over the prior. (4) a slope at 0.8 among three safe layers: 0.8, not drowned.
    layers = stack([[0.0, 50.0, 50.0, 20.0, 80.0]], [[0.0, 0.0, 50.0, 30.0, 0.0]], [[0.0, 0.0, 0.0, 0.0, 0.0]],
                   [[0.0, 0.0, 0.0, 0.0, 0.0]])
    fused = fuse(layers, FusionRule("log_odds", log_odds_prior=0.01, log_odds_eps=0.001))
    assert fused[0, 0] == pytest.approx(0.01, abs=1e-6)
    assert to_risk_percent(fused)[0, 0] == 1
    assert fused[0, 1] == pytest.approx(0.5, abs=1e-6)
    assert fused[0, 2] == pytest.approx(sigmoid(-L0), abs=1e-6) and fused[0, 2] == pytest.approx(0.99, abs=1e-6)
    assert fused[0, 3] == pytest.approx(sigmoid(L0 + (logit(0.2) - L0) + (logit(0.3) - L0)), abs=1e-5)  # 0.914
    assert fused[0, 4] == pytest.approx(0.8, abs=1e-6)


def test_log_odds_of_a_lethal_obstacle_and_of_a_layer_at_100():
    # A lethal static cell stays 1.0 (the obstacle rule); a slope layer at 100 alone is clamped to 1 - eps.
    layers = stack([[0.0, 100.0]], [[100.0, 0.0]])
    fused = fuse(layers, FusionRule("log_odds", log_odds_prior=0.01, log_odds_eps=0.001), lethal_layers=[False, True])
    assert fused[0, 0] == 1.0
    assert fused[0, 1] == pytest.approx(0.999, abs=1e-6) and to_risk_percent(fused)[0, 1] == 100


def test_log_odds_layers_below_the_prior_add_no_evidence():
    # 0 and 0.5 % are both at or below p0 = 1 %: the same as no layer at all.
    one = fuse(stack([[40.0]]), FusionRule("log_odds"))
    four = fuse(stack([[40.0]], [[0.0]], [[0.5]], [[1.0]]), FusionRule("log_odds"))
    assert four[0, 0] == pytest.approx(one[0, 0]) == pytest.approx(0.4, abs=1e-6)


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
    assert fused[0, 0] == pytest.approx(0.99)  # clamped to 1 - eps, not forced to 1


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
    with pytest.raises(ValueError, match="log_odds_prior"):
        fuse(stack([[0.0]]), FusionRule("log_odds", log_odds_prior=0.0))


def test_risk_percent_rounds_halves_up():
    assert to_risk_percent(np.array([0.004, 0.005, 0.745, 0.755, 1.2, -0.1])).tolist() == [0, 1, 75, 76, 100, 0]
