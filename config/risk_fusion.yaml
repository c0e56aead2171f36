# risk_fusion: the fused cost surface (INTERFACES.md, "Fusion").
risk_fusion:
  ros__parameters:
    world_frame: map
    # noisy_or (the paper's rule), max (Nav2's default), log_odds, none (risk-unaware baseline).
    method: noisy_or
    resolution: 0.30        # m per cell, as in the paper's field setup
    window_size: 10.0       # m, live window centred on the chair (34 x 34 cells)
    rate: 10.0              # Hz; a fresh live layer is also published at once, within this rate
    stale_timeout: 1.0      # s; a live layer older than this stops the fused map
    required_layers: [slope, terrain, static, dynamic]
    unknown_risk: 0.0       # risk (0..1) counted for never-observed cells
    # log_odds: evidence against the prior p0 (a layer at or below it adds nothing), each layer at most
    # 1 - eps so its logit stays finite.
    log_odds_prior: 0.01
    log_odds_eps: 0.001
