# field_sim: the simulated field hospital with the fake Q500M and its two seat-rail RGB-D cameras.
field_sim:
  ros__parameters:
    world_frame: map
    layout: ""              # empty: config/field_hospital.yaml
    seed: 0
    rho: 1.0
    start: triage           # a place of the layout (or set initial_pose [x, y, yaw])
    cameras: [cam_left, cam_right]
    cam_left.xyz: [0.30, 0.28, 0.60]
    cam_left.rpy: [0.0, 0.35, 0.0]
    cam_right.xyz: [0.30, -0.28, 0.60]
    cam_right.rpy: [0.0, 0.35, 0.0]
    camera_width: 64        # low for CPU-only runs; 640 x 480 for recorded bags
    camera_height: 48
    camera_hfov_deg: 90.0
    camera_rate: 5.0
    max_range: 10.0
    # The Q500M envelope (config/q500m.yaml).
    max_speed: 0.8
    max_reverse_speed: 0.3
    max_yaw_rate: 0.8
    max_accel: 0.5
    max_yaw_accel: 1.0
    max_decel: 1.0
    mass: 250.0
    cmd_timeout: 0.5
    odom_rate: 50.0
