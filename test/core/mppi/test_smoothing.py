"""Nav2's Savitzky-Golay smoothing of MPPI's control sequence: the commands a patient rides on."""

from dataclasses import replace

import numpy as np
from helpers.navigation_world import drive, fill, paper_settings, world_grid

from lrm_nav.core.mppi.optimizer import SAVGOL_LEAD, savgol_smooth


def test_the_filter_keeps_a_quadratic_and_takes_the_noise_off_it():
    t = np.arange(-SAVGOL_LEAD, 30, dtype=np.float32)
    quadratic = (0.3 + 0.02 * t - 0.001 * t * t).astype(np.float32)
    lead, sequence = quadratic[:SAVGOL_LEAD], quadratic[SAVGOL_LEAD:]
    smoothed = savgol_smooth(sequence, lead)
    # Exact for a quadratic where the window lies on it (everywhere but the padded end).
    assert np.allclose(smoothed[:-SAVGOL_LEAD], sequence[:-SAVGOL_LEAD], atol=1e-5)
    noisy = sequence + np.random.default_rng(0).normal(0.0, 0.03, sequence.size).astype(np.float32)
    rough = np.abs(np.diff(noisy, 2)).mean()
    assert np.abs(np.diff(savgol_smooth(noisy, lead), 2)).mean() < 0.3 * rough


def commanded_jerk(settings):
    """p95 of |second difference| / dt^2 of the speeds commanded on a drive round a patch of risk."""
    mu = fill(world_grid(), 2.0, 3.0, -0.6, 0.6, 0.8)
    _, decisions = drive(mu, (6.0, 0.0), settings, steps=300)
    v = np.array([d.command[0] for d in decisions])
    dt = settings.mppi.dt
    return float(np.percentile(np.abs(np.diff(v, 2)) / dt / dt, 95))


def test_the_commands_driven_are_smoother_with_the_filter_than_without():
    settings = paper_settings()
    assert not settings.mppi.smooth_controls  # shipped off (README: the pacing person's gaps)
    rough = commanded_jerk(settings)
    smooth = commanded_jerk(replace(settings, mppi=replace(settings.mppi, smooth_controls=True)))
    assert smooth < 0.75 * rough, (smooth, rough)  # 4.0 against 6.7 m/s^3 here


def test_speeding_up_is_smoothed_and_slowing_down_is_not_put_off():
    from lrm_nav.core.mppi.critics import CriticsSettings
    from lrm_nav.core.mppi.optimizer import MPPIOptimizer, MPPISettings

    optimizer = MPPIOptimizer(MPPISettings(), CriticsSettings())
    h = optimizer.settings.horizon
    w = np.zeros(h, np.float32)
    optimizer._sent = [(0.2, 0.0)] * SAVGOL_LEAD
    v, _ = optimizer._smoothed(np.full(h, 0.6, np.float32), w, (0.2, 0.0))
    assert 0.2 < v[0] < 0.6  # MPPI asks for 0.6 m/s at once: the chair is eased towards it
    optimizer._sent = [(0.6, 0.0)] * SAVGOL_LEAD
    braking = np.maximum(0.0, 0.25 - 0.05 * np.arange(h)).astype(np.float32)
    v, _ = optimizer._smoothed(braking, w, (0.6, 0.0))
    assert v[0] == braking[0]  # MPPI brakes: the command is its own, not the lead-in's 0.6 m/s
