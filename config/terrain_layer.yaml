# terrain_layer: semantic traversability from RGB-D (INTERFACES.md; the paper's SegFormer layer).
terrain_layer:
  ros__parameters:
    world_frame: map
    resolution: 0.30
    window_size: 10.0
    # The cameras and their mounts: config/camera_rig.yaml, given after this file.
    # segformer: run SegFormer on <ns>/color/image_raw; topic: take <ns>/segmentation/image_raw.
    label_source: segformer
    # A local Hugging Face folder (save_pretrained): SegFormer-B2 fine-tuned on ADE20K on the chair's GPU,
    # B0 where only a CPU is there. Nothing is downloaded.
    model_path: ""
    device: auto            # cuda when present, else cpu
    cost_table: ""          # empty: the package's config/ade20k_costs.yaml
    min_range: 0.3
    max_range: 8.0
    memory: 5.0             # s a cell out of view keeps its last cost
    rate: 15.0
    max_height: 1.8         # m above the chair's ground plane: higher points (awnings, roofs) are ignored
