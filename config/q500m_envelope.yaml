# The Quickie Q500M envelope for autonomous patient transport, for every node that drives the chair
# (q500m_base, and field_sim's simulated chair) or guards it (safety_monitor's tilt rule). Where each
# number comes from: [M] the manufacturer's published figures (Sunrise Medical, QUICKIE Q500 M owner's
# manual / brochure, as cited by the paper), [C] a conservative choice for an unescorted patient. Give
# this file after the node's own.
# Generated (python -m lrm_nav.tools.params_files): the values set here differ from their defaults;
# every other parameter is listed commented out with its default (docs/INTERFACES.md has them all):
# uncomment one to tune it, the file stays valid.
/**:
  ros__parameters: {
    # max_speed: 0.8,  # [m/s] top speed [C]; the Q500 M is sold for up to 2.8 m/s [M]
    # max_reverse_speed: 0.3,  # [m/s] top reverse speed [C]
    # max_yaw_rate: 0.8,  # [rad/s] top yaw rate [C]
    # max_accel: 0.5,  # [m/s^2] acceleration, comfortable for a seated patient [C]
    # max_yaw_accel: 1.0,  # [rad/s^2] yaw acceleration [C]
    # max_decel: 1.0,  # [m/s^2] braking, as on a watchdog stop [C]
    # max_jerk: 2.0,  # [m/s^3] rate of change of acceleration in normal driving [C]
    # emergency_decel: 2.0,  # [m/s^2] braking on an emergency stop [C]
    # cmd_timeout: 0.5,  # [s] without a command for this long the chair brakes to a stop
    # max_tilt_deg: 8.0,  # [deg] above this roll or pitch the chair may not drive forward [M]
    # slow_tilt_deg: 5.0,  # [deg] above this roll or pitch the speed is held to slowdown_speed [C]
    # stop_distance: 0.15,  # [m] obstacle points this close to the outline stop the chair
    # slowdown_distance: 0.8,  # [m] obstacle points this close to the outline hold the speed down
    # slowdown_speed: 0.3,  # [m/s] the speed held near obstacles, when leaning, and reversing
    # time_to_collision: 1.5,  # [s] the outline moved along the command this long must reach no obstacle point
  }
