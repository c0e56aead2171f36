# dynamic_layer: moving hazards from the live depth stream (INTERFACES.md).
dynamic_layer:
  ros__parameters:
    world_frame: map
    resolution: 0.30
    window_size: 10.0
    # The cameras and their mounts: config/camera_rig.yaml, given after this file.
    z_min: 0.10             # m above the chair's ground plane
    z_max: 1.80
    static_margin: 0.30     # m: returns this close to a static obstacle are the obstacle
    decay: 1.0              # s an unseen hazard is remembered
    min_range: 0.3
    max_range: 8.0
    rate: 15.0
    min_points: 3           # returns a cell needs to be a hazard (one noisy pixel is not a person)
    max_ground_angle_deg: 35.0  # degrees: surfaces rising less steeply are ground (slope patches), not hazards
