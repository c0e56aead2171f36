# mppi_controller: risk-aware MPPI over /lrm/risk/fused (INTERFACES.md, "Control").
# Generated (python -m lrm_nav.tools.params_files): the values set here differ from their defaults;
# every other parameter is listed commented out with its default (docs/INTERFACES.md has them all):
# uncomment one to tune it, the file stays valid.
mppi_controller:
  ros__parameters: {
    # autostart: true,  # configure and activate at start; false: wait for <node>/change_state
    # max_grid_cells: 4000000,  # grids with more cells are refused
    # min_resolution_ratio: 0.125,  # grids finer than this times the node's resolution are refused
    # max_goal_distance: 1000.0,  # [m] goals farther than this from the chair are refused
    # max_coordinate: 1000000.0,  # [m] positions and grid origins farther than this from world (0, 0) are refused
    # max_odom_speed: 1.6,  # [m/s] odometry faster than this (twice the envelope's top speed) is refused
    # max_odom_yaw_rate: 1.6,  # [rad/s] odometry turning faster than this (twice the envelope's) is refused
    # max_image_pixels: 16777216,  # images with more pixels are refused
    # min_fov_deg: 2.0,  # [deg] camera_info whose horizontal or vertical field of view is narrower is refused
    # max_fov_deg: 170.0,  # [deg] camera_info whose horizontal or vertical field of view is wider is refused
    # max_pixel_aspect: 2.0,  # camera_info whose fx / fy (or fy / fx) is above this is refused
    # max_cloud_points: 20000000,  # point clouds with more points are refused
    # world_frame: "map",  # fixed frame of every grid and pose; other frames are refused
    # resolution: 0.3,  # [m] cell size of the live windows (the paper's 0.30 m)
    # window_size: 10.0,  # [m] side of the square live window centred on the chair
    # samples: 1000,  # K: rollouts per cycle
    # horizon: 40,  # H: steps per rollout
    # dt: 0.1,  # [s] step of a rollout
    # sigma_v: 0.2,  # [m/s] speed noise
    # sigma_w: 0.1,  # [rad/s] yaw-rate noise
    # temperature: 0.4,  # lambda: softmax temperature of the rollout weights
    # v_max: 0.8,  # [m/s] highest speed a rollout may command
    # v_min: 0.0,  # [m/s] lowest speed (0: no reversing, the cameras face forward)
    # w_max: 0.8,  # [rad/s] highest yaw rate a rollout may command
    # accel: 0.5,  # [m/s^2] speed change per second a rollout may make
    # yaw_accel: 1.0,  # [rad/s^2] yaw-rate change per second a rollout may make
    # seed: 0,  # seed of the noise
    # noise_bank: 16384,  # pre-drawn noise sequences (K random ones per cycle); 0 draws fresh noise every cycle
    # noise_refresh: 32,  # bank sequences redrawn per cycle (the bank turns over every noise_bank / noise_refresh cycles, 51 s at 10 Hz)
    # smooth_controls: false,  # smooth the control sequence with Nav2's Savitzky-Golay filter (9 steps, quadratic), the last commands sent leading it in
    # critics: ["risk", "terminal", "heading", "route", "zones"],  # the critics that score rollouts, by name: risk, terminal, heading, route, zones, twirling
    # risk.enabled: true,  # whether the critic adds its term
    # risk.power: 1,  # its cost is (weight * term) ** power
    # risk.weight: 1.0,  # w_risk: weight of sum_t mu over the footprint (1 in the paper)
    # terminal.enabled: true,  # whether the critic adds its term
    # terminal.power: 1,  # its cost is (weight * term) ** power
    # terminal.weight: 12.0,  # w_terminal (lambda_term): weight of the distance to the goal at the horizon's end
    # heading.enabled: true,  # whether the critic adds its term
    # heading.power: 1,  # its cost is (weight * term) ** power
    # heading.weight: 0.5,  # w_heading (lambda_hdg): weight of the squared heading error at the horizon's end
    # heading.near: 0.3,  # [m] no heading term once the horizon ends this close to the target
    # route.enabled: true,  # whether the critic adds its term
    # route.power: 1,  # its cost is (weight * term) ** power
    # route.weight: 2.0,  # [1/m] beyond the paper: weight of the mean distance from the global route
    # zones.enabled: true,  # whether the critic adds its term
    # zones.power: 1,  # its cost is (weight * term) ** power
    # zones.weight: 10.0,  # [s/m] beyond the paper: weight of the speed above what the safety monitor's zones allow, summed over a rollout's steps
    # twirling.enabled: true,  # whether the critic adds its term
    # twirling.power: 1,  # its cost is (weight * term) ** power
    # twirling.weight: 8.0,  # [s/rad] beyond the paper: weight of the mean |yaw rate| over a rollout (Nav2's TwirlingCritic): where nothing else tells rollouts apart, the chair does not spin in place
    # footprint: [1.1, 0.62],  # [m] the chair's outline [length, width] or [length, width, x_offset ahead of base_link]
    # footprint_padding: 0.05,  # [m] safety margin added all round the outline
    # goal_tolerance: 0.3,  # [m] the goal is reached within this distance
    # goal_confidence: 2.0,  # [sigma] the goal counts as reached only this many position sigmas (of the pose's covariance) inside goal_tolerance, down to half of it
    # lethal_cost: 100.0,  # [0..100] fused cost at and above which a cell is an obstacle
    # route_risk_weight: 10.0,  # a metre through fused risk mu costs 1 + this * mu metres
    # route_clearance_weight: 3.0,  # ... plus up to this much more next to lethal cells: routes keep to the middle of passages and meet doors square on
    # route_clearance_distance: 0.9,  # [m] over which the clearance cost fades out
    # route_method: "noisy_or",  # fusion rule: noisy_or (the paper's), max (Nav2's default), log_odds, none (risk-unaware baseline: obstacles only)
    # route_unknown_risk: 0.0,  # [0..1] risk counted for never-observed cells
    # route_log_odds_prior: 0.01,  # [0..1] log_odds: p0, the risk of a cell no layer has evidence about; a layer at or below it adds nothing
    # route_log_odds_eps: 0.001,  # [0..1] log_odds: each mu_i at most 1 - eps, so its logit stays finite
    # replan_period: 1.0,  # [s] the route is planned again this often (and when blocked)
    # terminal_cost_to_go: true,  # MPPI's terminal terms follow the route's cost-to-go; false: a lookahead point on the route
    # lookahead: 0.0,  # [m] with terminal_cost_to_go false: how far along the route MPPI aims; 0: the horizon's reach, v_max * horizon * dt
    # map_timeout: 0.5,  # [s] stop when the newest fused map is older than this
    # odom_timeout: 0.5,  # [s] stop when the newest pose is older than this
    # stall_timeout: 8.0,  # [s] no progress_distance of movement in this long is a stall: the recoveries begin
    # progress_distance: 0.3,  # [m] movement that counts as progress
    # recovery_wait: 3.0,  # [s] first recovery: stand still this long (a person may pass)
    # backup_distance: 0.6,  # [m] second: reverse this far back along the driven path
    # backup_speed: 0.15,  # [m/s] ... at this speed (slowly: the cameras face forward)
    # spin_yaw_rate: 0.5,  # [rad/s] third: turn on the spot towards the route at this rate
    # spin_tolerance: 0.25,  # [rad] ... until the heading is within this of the route's
    # behaviour_timeout: 10.0,  # [s] a back-up or turn not done in this long is cut short
    # max_recoveries: 3,  # stalls in a row, each with its recoveries, before the goal is aborted
    # stop_distance: 0.15,  # [m] obstacle points this close to the outline stop the chair
    # slowdown_distance: 0.8,  # [m] obstacle points this close to the outline hold the speed down
    # slowdown_speed: 0.3,  # [m/s] the speed held near obstacles, when leaning, and reversing
    # time_to_collision: 1.5,  # [s] the outline moved along the command this long must reach no obstacle point
    # zone_governor: true,  # hold the command sent to the safety monitor's zones on the fused map (its slowdown band and speed, a braking curve before it, its time-to-collision rule), so the monitor need not act
    # pose_topic: "/lrm/pose",  # the chair's pose in world_frame, geometry_msgs/PoseWithCovarianceStamped at the odometry's rate: the localizer's (which can carry AMCL's or RTAB-Map's, external_pose_topic)
    # odom_frame: "odom",  # frame of /odom (the odometry's own, drifting); its twist is the chair's velocity
    # rate: 10.0,  # [Hz] control cycles per second
    # use_stamped_cmd_vel: false,  # /cmd_vel as geometry_msgs/TwistStamped instead of Twist
    # max_speed: 0.8,  # [m/s] top speed [C]; the Q500 M is sold for up to 2.8 m/s [M]
    # max_reverse_speed: 0.3,  # [m/s] top reverse speed [C]
    # max_yaw_rate: 0.8,  # [rad/s] top yaw rate [C]
    # max_accel: 0.5,  # [m/s^2] acceleration, comfortable for a seated patient [C]
    # max_yaw_accel: 1.0,  # [rad/s^2] yaw acceleration [C]
    # max_decel: 1.0,  # [m/s^2] braking, as on a watchdog stop [C]
    # max_jerk: 2.0,  # [m/s^3] rate of change of acceleration in normal driving [C]
    # emergency_decel: 2.0,  # [m/s^2] braking on an emergency stop [C]
  }
