# mppi_controller: risk-aware MPPI over /lrm/risk/fused (INTERFACES.md, "Control").
mppi_controller:
  ros__parameters:
    world_frame: map
    rate: 10.0
    # The paper's MPPI (see mppi_paper.yaml: they pass our tests with the route leading, so we keep them).
    # Tried on the same tests: sigma_w 0.3 behaves the same; sigma_w 0.5 stalls before a risk-80 band it
    # must cross (its noisier rollouts spend too long in the band to beat stopping).
    samples: 1000
    horizon: 40
    dt: 0.1
    sigma_v: 0.2
    sigma_w: 0.1
    temperature: 0.4
    # The critics that score the rollouts, by name (Nav2's plug-in convention); each has weight, power, enabled.
    critics: [risk, terminal, heading, route]
    risk.weight: 1.0        # weight of sum_t mu over the footprint (1 in the paper)
    terminal.weight: 12.0   # lambda_term
    heading.weight: 0.5     # lambda_hdg
    route.weight: 2.0       # beyond the paper: mean distance from the global route
    # Limits: the Q500M envelope for patient transport (config/q500m.yaml).
    v_max: 0.8
    v_min: 0.0              # no reversing: the cameras face forward
    w_max: 0.8
    accel: 0.5
    yaw_accel: 1.0
    # The chair's outline [length, width] (m) and a margin all round; lethal_cost marks collisions.
    footprint: [1.10, 0.62]
    footprint_padding: 0.05
    lethal_cost: 100.0
    goal_tolerance: 0.3
    # Stop (zero command) when the fused map or the pose is older than this (s).
    map_timeout: 0.5
    odom_timeout: 0.5
    # The global route (beyond the paper): Dijkstra from the goal over slope + static with the fused window
    # on top; the same search gives the cost-to-go from every cell.
    route_risk_weight: 10.0   # a metre through risk mu costs 1 + 10 * mu metres
    route_clearance_weight: 3.0     # ... plus up to 3 more next to lethal cells, fading out over
    route_clearance_distance: 0.9   # 0.9 m: routes keep to the middle of passages and meet doors square on
    route_method: noisy_or    # how the precomputed layers combine for the route
    replan_period: 1.0
    # MPPI's terminal distance and heading read the route's cost-to-go (the distance to the goal round walls
    # and through doors) rather than the straight line to a lookahead point, which cut corners into door
    # jambs in the Monte-Carlo study; false: the lookahead point as before.
    terminal_cost_to_go: true
    lookahead: 0.0            # with terminal_cost_to_go false: m along the route MPPI aims at; 0: v_max * H * dt
    seed: 0
    noise_bank: 16384         # pre-drawn noise sequences; 0 draws fresh noise every cycle
    noise_refresh: 32
