"""Benchmark of the camera layers: back-projection of a 640x480 RGB-D frame, and SegFormer per frame.

SegFormer-B0 (256x320 input) and -B2 (512x512) are built from their published
architectures (SegformerConfig) with random weights: no weights can be
downloaded here, and the time of a forward pass does not depend on them. Each
number is printed beside its target and beside a reference run (the paper's
15 Hz budget, 66.7 ms per frame). Run through scripts/bench_layers.
"""

from __future__ import annotations

import argparse
import math
import tempfile

import numpy as np

from lrm_nav.benchmark import median_ms
from lrm_nav.core.camera import DepthCamera, Intrinsics, Pose3
from lrm_nav.core.layers.dynamic import DynamicMapper
from lrm_nav.core.layers.terrain import CostTable, TerrainMapper
from lrm_nav.io.config import load_stack

BUDGET_MS = 1000.0 / 15.0  # the paper's terrain and dynamic layers refresh at 15 Hz

ARCHITECTURES = {  # SegFormer's published encoder sizes (mit-b0, mit-b2)
    "B0": dict(hidden_sizes=[32, 64, 160, 256], depths=[2, 2, 2, 2], decoder_hidden_size=256),
    "B2": dict(hidden_sizes=[64, 128, 320, 512], depths=[3, 4, 6, 3], decoder_hidden_size=768),
}


def scene_frame():
    """A 640x480 frame of a seat-rail camera looking at flat ground and a person, ~85% valid depth."""
    k = Intrinsics(380.0, 380.0, 319.5, 239.5, 640, 480)
    pitch = 0.35
    camera = DepthCamera(Pose3.from_xyz_rpy([0.3, 0.0, 0.6], [0.0, pitch, 0.0]))
    v, u = np.mgrid[0:480, 0:640].astype(np.float64)
    ray_down = (v - k.cy) / k.fy
    # Optical ray (rx, ry, 1) in the body frame tilted by pitch: its downward slope.
    down = ray_down * math.cos(pitch) + math.sin(pitch)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(down > 1e-3, 0.6 / down, np.nan)
    depth = (t * 1.0).astype(np.float32)  # depth along the optical axis = t for a unit-z ray
    depth[(np.abs(u - 320) < 40) & (v < 300)] = 3.0  # a person 3 m ahead
    depth[depth > 8.0] = np.nan
    labels = np.where(np.abs(u - 320) < 40, 12, 9).astype(np.int32)  # person, grass
    return camera, k, depth, labels


def bench_back_projection(repeats: int) -> None:
    camera, k, depth, labels = scene_frame()
    table = CostTable(["c"] * 150, np.full(150, 100.0, np.float32))
    stack = load_stack()  # the shipped config's layers
    terrain = TerrainMapper(table, stack.terrain.camera.window, stack.terrain.terrain)
    dynamic = DynamicMapper(stack.dynamic.camera.window, stack.dynamic.dynamic)
    pose = Pose3.planar(1.0, 2.0, 0.3)
    valid = np.isfinite(depth).mean()
    t_back = median_ms(lambda: camera.back_project(depth, k, pose, stack.terrain.terrain.depth), repeats)
    t_terrain = median_ms(lambda: terrain.add_frame(camera, labels, depth, k, pose, 0.0), repeats)
    t_dynamic = median_ms(lambda: dynamic.add_frame(camera, depth, k, pose, 0.0), repeats)
    print(f"640x480 frame, {100 * valid:.0f}% valid depth:")
    for name, ms in (("back-projection to world points", t_back), ("terrain frame into the window", t_terrain),
                     ("dynamic frame (with see-through rays)", t_dynamic)):
        print(f"  {name:<40} median {ms:7.2f} ms   target < 5 ms ({'met' if ms < 5 else 'MISSED'})   "
              f"15 Hz budget {BUDGET_MS:.1f} ms, x{BUDGET_MS / ms:.0f} inside it")
    return t_terrain


def bench_segformer(name: str, input_size, repeats: int, device: str, terrain_ms: float) -> None:
    import torch
    from transformers import SegformerConfig, SegformerForSemanticSegmentation

    from lrm_nav.io.segformer import SegformerSegmenter

    config = SegformerConfig(num_labels=150, **ARCHITECTURES[name])
    with tempfile.TemporaryDirectory() as folder:
        torch.manual_seed(0)
        SegformerForSemanticSegmentation(config).save_pretrained(folder)
        seg = SegformerSegmenter(folder, device=device, input_size=input_size)
    image = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    sync = torch.cuda.synchronize if seg.device.startswith("cuda") else (lambda: None)

    def one(batch):
        seg.segment([image] * batch)
        sync()

    t1 = median_ms(lambda: one(1), repeats)
    t2 = median_ms(lambda: one(2), repeats)
    rate = 1000.0 / (t2 + 2 * terrain_ms)
    print(f"SegFormer-{name} {input_size[0]}x{input_size[1]} on {seg.device} ({torch.get_num_threads()} threads): "
          f"one camera {t1:7.1f} ms, two cameras batched {t2:7.1f} ms -> terrain_layer at {rate:5.1f} Hz with "
          f"two cameras (paper: 15 Hz, B2 on a laptop GPU; x{rate / 15.0:.2f} of it)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu", help="SegFormer device: cpu, cuda, auto (default cpu)")
    parser.add_argument("--repeats", type=int, default=5, help="SegFormer repeats (default 5)")
    parser.add_argument("--no-segformer", action="store_true")
    args = parser.parse_args(argv)
    terrain_ms = bench_back_projection(50)
    if not args.no_segformer:
        bench_segformer("B0", (256, 320), args.repeats, args.device, terrain_ms)
        bench_segformer("B2", (512, 512), max(2, args.repeats // 2), args.device, terrain_ms)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
