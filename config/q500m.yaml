# q500m_base: the Quickie Q500M envelope for autonomous patient transport.
# Where each number comes from: [M] the manufacturer's published figures (Sunrise Medical, QUICKIE Q500 M
# owner's manual / brochure, as cited by the paper), [C] a conservative choice for an unescorted patient.
q500m_base:
  ros__parameters:
    backend: fake             # fake: the pymunk chair; luci: the LUCI payload (needs luci_messages)
    initial_pose: [0.0, 0.0, 0.0]
    scenario: ""              # the fake base's world (obstacles, terrain, hills); empty: open flat ground
    world_frame: map
    base_frame: base_link
    max_speed: 0.8            # m/s [C]; the Q500 M is sold for up to 10 km/h (2.8 m/s) [M]
    max_reverse_speed: 0.3    # m/s [C]
    max_yaw_rate: 0.8         # rad/s [C]
    max_accel: 0.5            # m/s^2 [C], comfortable for a seated patient
    max_yaw_accel: 1.0        # rad/s^2 [C]
    max_decel: 1.0            # m/s^2 [C], braking on a watchdog stop
    mass: 250.0               # kg: chair with batteries about 150 [M, approximate] plus a 100 kg patient [C]
    cmd_timeout: 0.5          # s without a command before the chair stops
    odom_rate: 50.0
    use_stamped_cmd_vel: false
