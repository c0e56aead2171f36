# static_layer: static obstacles from the prior map (INTERFACES.md; the paper's RTAB-Map static layer).
static_layer:
  ros__parameters:
    world_frame: map
    map_file: ""            # a PLY point cloud in world_frame (RTAB-Map: File > Export clouds)
    cloud_topic: ""         # e.g. /rtabmap/cloud_map; empty to use the file only
    z_min: 0.05             # m above ground (world z): lower points are ground
    z_max: 1.80             # m: the chair's vertical clearance with a seated patient
    extent: [-50.0, -50.0, 50.0, 50.0]
    resolution: 0.30
    # Biohazard zone boundaries, always lethal: a list of polygons of [x, y] world points.
    keepout: ""
