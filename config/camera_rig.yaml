# The chair's cameras, for every node that uses them (terrain_layer, dynamic_layer, field_sim): the
# Q500M's two Orbbec Gemini 336L on the seat rails, facing forward. Each mount is the camera body frame
# (x forward, z up) on base_link; the optical rotation is applied by the nodes. Give this file after a
# node's own params file: `--params-file terrain_layer.yaml --params-file camera_rig.yaml`.
/**:
  ros__parameters:
    cameras: [cam_left, cam_right]
    cam_left.xyz: [0.30, 0.28, 0.60]     # m: 0.3 ahead of the drive axle, 0.28 left, 0.6 up
    cam_left.rpy: [0.0, 0.35, 0.0]       # rad: pitched 0.35 down
    cam_right.xyz: [0.30, -0.28, 0.60]
    cam_right.rpy: [0.0, 0.35, 0.0]
