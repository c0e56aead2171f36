# field_sim: the simulated field hospital with the fake Q500M and its seat-rail RGB-D cameras.
# Start it with config/camera_rig.yaml (the cameras) and config/q500m_envelope.yaml (the chair) after it.
field_sim:
  ros__parameters:
    world_frame: map
    layout: ""              # empty: config/field_hospital.yaml
    seed: 0
    rho: 1.0
    start: triage           # a place of the layout (or set initial_pose [x, y, yaw])
    camera_width: 64        # low for CPU-only runs; 640 x 480 for recorded bags
    camera_height: 48
    camera_hfov_deg: 90.0
    camera_rate: 5.0
    max_range: 10.0
    mass: 250.0
    odom_rate: 50.0
