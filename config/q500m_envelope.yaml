# The Quickie Q500M envelope for autonomous patient transport, for every node that drives the chair
# (q500m_base, and field_sim's simulated chair). Where each number comes from: [M] the manufacturer's
# published figures (Sunrise Medical, QUICKIE Q500 M owner's manual / brochure, as cited by the paper),
# [C] a conservative choice for an unescorted patient. Give this file after the node's own.
/**:
  ros__parameters:
    max_speed: 0.8            # m/s [C]; the Q500 M is sold for up to 10 km/h (2.8 m/s) [M]
    max_reverse_speed: 0.3    # m/s [C]
    max_yaw_rate: 0.8         # rad/s [C]
    max_accel: 0.5            # m/s^2 [C], comfortable for a seated patient
    max_yaw_accel: 1.0        # rad/s^2 [C]
    max_decel: 1.0            # m/s^2 [C], braking on a watchdog stop
    cmd_timeout: 0.5          # s without a command before the chair stops
