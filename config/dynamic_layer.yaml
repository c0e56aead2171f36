# dynamic_layer: moving hazards from the live depth stream (INTERFACES.md).
dynamic_layer:
  ros__parameters:
    world_frame: map
    resolution: 0.30
    window_size: 10.0
    cameras: [cam_left, cam_right]
    cam_left.xyz: [0.30, 0.28, 0.60]
    cam_left.rpy: [0.0, 0.35, 0.0]
    cam_right.xyz: [0.30, -0.28, 0.60]
    cam_right.rpy: [0.0, 0.35, 0.0]
    z_min: 0.10             # m above the chair's ground plane
    z_max: 1.80
    static_margin: 0.30     # m: returns this close to a static obstacle are the obstacle
    decay: 1.0              # s an unseen hazard is remembered
    min_range: 0.3
    max_range: 8.0
    rate: 15.0
    min_points: 3           # returns a cell needs to be a hazard (one noisy pixel is not a person)
    max_ground_angle: 35.0  # degrees: surfaces rising less steeply are ground (slope patches), not hazards
