"""Benchmark of the camera layers: the whole terrain update per frame, torch against ONNX Runtime (fp32 and
int8), one and two cameras; the dynamic layer's frame; and the rate terrain_layer reaches as a process
fed 640 x 480 frames over DDS.

SegFormer-B0 (256 x 320 input) and -B2 (512 x 512) are built from their published architectures
(SegformerConfig) with random weights, exported through scripts/export_segformer's code (rewritten, and
beside it the stock graph as the reference): no weights can be downloaded here, and the time
of a forward pass does not depend on them. Each number is printed beside
its target and the paper's 15 Hz budget. Run through scripts/bench_layers.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from lrm_nav.tools.benchmark import median_ms
from lrm_nav.core.camera import DepthCamera, Intrinsics, Pose3
from lrm_nav.core.layers.dynamic import DynamicMapper
from lrm_nav.core.layers.terrain import ClassScores, CostTable, TerrainMapper
from lrm_nav.io.config import load_stack

BUDGET_MS = 1000.0 / 15.0  # the paper's terrain and dynamic layers refresh at 15 Hz

ARCHITECTURES = {  # SegFormer's published encoder sizes (mit-b0, mit-b2)
    "B0": dict(hidden_sizes=[32, 64, 160, 256], depths=[2, 2, 2, 2], decoder_hidden_size=256),
    "B2": dict(hidden_sizes=[64, 128, 320, 512], depths=[3, 4, 6, 3], decoder_hidden_size=768),
}


def scene_frame():
    """A 640x480 frame of a seat-rail camera looking at flat ground and a person, ~75% valid depth."""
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


def camera_image() -> np.ndarray:
    """A 640x480 colour frame with regions and edges, as a camera's has (export_segformer's sample). White
    noise would be the wrong stand-in: the random model gives it a different class almost everywhere (15% of
    2x2 blocks of score pixels agree, 86% on this frame), which doubled the window step (20 against 10 ms)."""
    from lrm_nav.tools.export_segformer import sample_images

    return sample_images(n=1)[0]


def line(name: str, ms: float, target_ms: float | None = None) -> str:
    met = "" if target_ms is None else f"   target < {target_ms:g} ms ({'met' if ms < target_ms else 'MISSED'})"
    return f"  {name:<52} median {ms:7.2f} ms{met}   15 Hz budget {BUDGET_MS:.1f} ms, x{BUDGET_MS / ms:.1f}"


def bench_frames(repeats: int) -> None:
    """The geometry of one 640x480 frame in each camera layer (no segmentation)."""
    camera, k, depth, labels = scene_frame()
    table = CostTable(["c"] * 150, np.full(150, 100.0, np.float32))
    stack = load_stack()  # the shipped config's layers
    terrain = TerrainMapper(table, stack.terrain.camera.window, stack.terrain.terrain)
    dynamic = DynamicMapper(stack.dynamic.camera.window, stack.dynamic.dynamic)
    pose = Pose3.planar(1.0, 2.0, 0.3)
    print(f"640x480 frame, {100 * np.isfinite(depth).mean():.0f}% valid depth:")
    print(line("back-projection to world points", median_ms(
        lambda: camera.back_project(depth, k, pose, stack.terrain.terrain.depth), repeats)))
    print(line("terrain frame into the window (class ids)", median_ms(
        lambda: terrain.add_frame(camera, labels, depth, k, pose, 0.0), repeats), 5.0))
    print(line("dynamic frame (with see-through rays)", median_ms(
        lambda: dynamic.add_frame(camera, depth, k, pose, 0.0), repeats), 5.0))


def build_models(name: str, input_size, folder: Path, int8: bool) -> dict:
    """SegFormer-<name> with random weights: the Hugging Face folder, its ONNX export and (int8) quantised copy."""
    import torch
    from transformers import SegformerConfig, SegformerForSemanticSegmentation

    from lrm_nav.io.segformer import export_onnx, quantize_int8

    # The ADE20K label names (the repository's test data), so the shipped cost table fits the model.
    labels = json.loads((Path(__file__).resolve().parent.parent / "test" / "data" / "ade20k_id2label.json").read_text())
    config = SegformerConfig(num_labels=150, id2label={int(k): v for k, v in labels.items()}, **ARCHITECTURES[name])
    torch.manual_seed(0)
    hf = folder / name
    SegformerForSemanticSegmentation(config).save_pretrained(hf)
    (hf / "preprocessor_config.json").write_text(json.dumps({
        "size": {"height": input_size[0], "width": input_size[1]},
        "image_mean": [0.485, 0.456, 0.406], "image_std": [0.229, 0.224, 0.225]}))
    models = {"torch": hf, "onnxruntime fp32": export_onnx(hf, folder / f"{name}.onnx"),
              # The reference the rewritten export is measured against: the model as Hugging Face writes it.
              "ort fp32 stock graph": export_onnx(hf, folder / f"{name}.stock.onnx", rewrite=False)}
    if int8:
        models["onnxruntime int8"] = quantize_int8(models["onnxruntime fp32"], folder / f"{name}.int8.onnx")
    return models


def bench_terrain_update(name: str, input_size, repeats: int, device: str, folder: Path, int8: bool) -> None:
    """The whole terrain update per frame: decode the messages, preprocess, segment, back-project into the
    window; each backend, one camera and two batched."""
    from lrm_nav.io.image_msg import color_from_msg, depth_from_msg, image_msg
    from lrm_nav.io.segformer import SegformerSegmenter

    camera, k, depth, _ = scene_frame()
    rgb = camera_image()
    color_msg = image_msg(rgb, "rgb8")
    depth_msg = image_msg(np.nan_to_num(depth * 1000.0).round(), "16UC1")
    stack = load_stack()
    table = CostTable([f"class{i}" for i in range(150)], np.linspace(0, 100, 150, dtype=np.float32))
    mapper = TerrainMapper(table, stack.terrain.camera.window, stack.terrain.terrain)
    pose = Pose3.planar(1.0, 2.0, 0.3)
    models = build_models(name, input_size, folder, int8)
    print(f"\nterrain update per frame, SegFormer-{name} {input_size[0]}x{input_size[1]}, 640x480 frames "
          f"({os.cpu_count()} cores):")
    # The window step samples the class scores at every back-projected pixel: cheap where the scores of
    # neighbouring score pixels agree (a trained model's map: regions), dearer where they do not. Its time
    # is taken on scene-like scores (the scene's regions) and, beside it, on the random model's own.
    _, _, _, scene_labels = scene_frame()
    h, w = input_size[0] // 4, input_size[1] // 4
    regions = scene_labels[(np.arange(h) * 480) // h][:, (np.arange(w) * 640) // w]
    scene_scores = np.random.default_rng(1).normal(0.0, 1.0, (150, h, w)).astype(np.float32)
    scene_scores[regions, np.arange(h)[:, None], np.arange(w)[None, :]] += 8.0
    forward = {}
    print(f"  {'backend':<24}{'cameras':>8}{'decode':>8}{'preproc':>8}{'segment':>8}{'window':>8}{'total':>8}"
          f"{'rate':>9}   target          (window on the random model's own scores)")
    for label, path in models.items():
        seg = SegformerSegmenter(path, device, "torch" if label == "torch" else "onnxruntime")
        for cameras, target_hz in ((1, 15.0), (2, 10.0)):
            images = [rgb] * cameras
            t_decode = median_ms(lambda: [(color_from_msg(color_msg), depth_from_msg(depth_msg))
                                          for _ in range(cameras)], repeats)
            pixels = seg.preprocess(images)
            t_pre = median_ms(lambda: seg.preprocess(images), repeats)
            t_seg = median_ms(lambda: seg.model.logits(pixels), repeats)
            forward[label, cameras] = t_seg
            t_window = median_ms(lambda: [mapper.add_frame(camera, ClassScores(scene_scores), depth, k, pose, 0.0)
                                          for _ in range(cameras)], repeats)
            model_scores = seg.logits(images)
            t_random = median_ms(lambda: [mapper.add_frame(camera, ClassScores(s), depth, k, pose, 0.0)
                                          for s in model_scores], repeats)
            total = t_decode + t_pre + t_seg + t_window
            rate = 1000.0 / total
            verdict = "met" if rate >= target_hz else f"MISSED by {total - 1000.0 / target_hz:.0f} ms"
            print(f"  {label + ' (' + seg.runs_on.split(' on ')[-1] + ')':<24}{cameras:>8}{t_decode:>8.1f}"
                  f"{t_pre:>8.1f}{t_seg:>8.1f}{t_window:>8.1f}{total:>8.1f}{rate:>6.1f} Hz   >= {target_hz:g} Hz "
                  f"({verdict})   ({t_random:.1f} ms)")
    for cameras in (1, 2):
        rewritten, stock = forward["onnxruntime fp32", cameras], forward["ort fp32 stock graph", cameras]
        print(f"  forward pass, {cameras} camera(s): rewritten export {rewritten:.1f} ms, stock graph {stock:.1f} ms "
              f"(x{stock / rewritten:.2f} faster)")


def bench_real_scores(repeats: int) -> None:
    """The window step on a trained model's scores of real photos (test/data: DeepLabV3+ MobileNetV2,
    ADE20K, ONNX) beside the random model's scores of a scene-like frame at the same score size: a trained
    model's map is regions, so most pixels take the cheap path of ClassScores.at."""
    import sys

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "test"))
    from helpers.real_photos import HORIZONS, MODEL, ground_camera, photo

    from lrm_nav.io.config import load_cost_table
    from lrm_nav.io.segformer import SegformerSegmenter

    if not MODEL.is_file():
        print("  (no test/data model: skipped)")
        return
    seg = SegformerSegmenter(MODEL, "cpu", "onnxruntime")
    table = load_cost_table(None, seg.id2label)
    stack = load_stack()
    print("\nthe window step on real photos, a trained ADE20K model's scores (129 x 129) against random ones:")
    for name in sorted(HORIZONS):
        rgb = photo(name)
        camera, k, depth = ground_camera(name, rgb.shape)
        real = ClassScores(seg.logits([rgb])[0])
        noise = ClassScores(np.random.default_rng(0).normal(0.0, 1.0, real.scores.shape).astype(np.float32))
        pose = Pose3.planar(0.0, 0.0, 0.0)
        times = {}
        for label, scores in (("real", real), ("random", noise)):
            mapper = TerrainMapper(table, stack.terrain.camera.window, stack.terrain.terrain)
            times[label] = median_ms(lambda: mapper.add_frame(camera, scores, depth, k, pose, 0.0), repeats)
        flat = real.classes
        agree = float((flat[:-1, :-1] == flat[1:, 1:]).mean())
        print(f"  {name:<18} {rgb.shape[1]}x{rgb.shape[0]}: window step on real scores {times['real']:6.2f} ms, on "
              f"random scores {times['random']:6.2f} ms (x{times['random'] / times['real']:.2f}); "
              f"{agree:.0%} of diagonal score neighbours agree")


def feed_cameras(cameras: int, transport: str = "raw") -> None:
    """Publish 640x480 colour, depth and camera_info at 20 Hz per camera, with /odom and the pose on /lrm/pose
    (the layers' pose_topic), until killed: the
    camera drivers of ``bench_node_rate``, in a process of their own as a driver would be. ``transport``
    compressed: image_transport's compressed colour (JPEG) and compressedDepth, encoded once (the scene
    does not change), so the node's decoding is what the comparison with raw measures."""
    import rclpy
    from geometry_msgs.msg import PoseWithCovarianceStamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import CameraInfo, CompressedImage, Image

    from lrm_nav.io.camera_inputs import IMAGE_RELIABLE_QOS
    from lrm_nav.core.camera import Pose3
    from lrm_nav.io.image_msg import camera_info_msg, compressed_depth_msg, compressed_msg, image_msg
    from lrm_nav.io.pose_msg import located_pose_msg

    _, k, depth, _ = scene_frame()
    rclpy.init()
    node = rclpy.create_node("bench_layers_cameras")
    names = CAMERAS[:cameras]
    compressed = transport == "compressed"
    color_topic, depth_topic, kind = (("color/image_raw/compressed", "depth/image_raw/compressedDepth", CompressedImage)
                                      if compressed else ("color/image_raw", "depth/image_raw", Image))
    pubs = {ns: (node.create_publisher(kind, f"/{ns}/{color_topic}", IMAGE_RELIABLE_QOS),
                 node.create_publisher(kind, f"/{ns}/{depth_topic}", IMAGE_RELIABLE_QOS),
                 node.create_publisher(CameraInfo, f"/{ns}/color/camera_info", IMAGE_RELIABLE_QOS)) for ns in names}
    odom_pub = node.create_publisher(Odometry, "/odom", qos_profile_sensor_data)
    pose_pub = node.create_publisher(PoseWithCovarianceStamped, "/lrm/pose", qos_profile_sensor_data)
    at_origin = Pose3(np.eye(3), np.zeros(3))
    rgb = camera_image()
    depth_mm = np.nan_to_num(depth * 1000.0).round().astype(np.uint16)
    if compressed:
        color_once, depth_once = compressed_msg(rgb), compressed_depth_msg(depth_mm)

        def color_of(stamp):
            color_once.header.stamp = stamp
            return color_once

        def depth_of(stamp):
            depth_once.header.stamp = stamp
            return depth_once
    else:
        def color_of(stamp):
            return image_msg(rgb, "rgb8", stamp=stamp)

        def depth_of(stamp):
            return image_msg(depth_mm, "16UC1", stamp=stamp)

    def feed():
        stamp = node.get_clock().now().to_msg()
        odom = Odometry()
        odom.header.stamp, odom.header.frame_id = stamp, "map"
        odom.pose.pose.orientation.w = 1.0
        odom_pub.publish(odom)
        pose_pub.publish(located_pose_msg(stamp, "map", at_origin, 0.01, 1e-4))
        for color_pub, depth_pub, info_pub in pubs.values():
            info_pub.publish(camera_info_msg(k, "", stamp))
            color_pub.publish(color_of(stamp))
            depth_pub.publish(depth_of(stamp))

    node.create_timer(0.05, feed)  # 20 Hz per camera, as a RealSense at its lowest colour rate
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


CAMERAS = ["cam_left", "cam_right"]


def bench_node_rate(model: Path | None, cameras: int, seconds: float, transport: str = "raw") -> float:
    """terrain_layer as a process on ``model`` (None: dynamic_layer), fed 640x480 colour and depth at 20 Hz
    per camera over DDS by a camera process, as image_transport ``transport``: the rate of its grid it
    reaches, and the frames it dropped (newest kept). Returns the rate."""
    import subprocess
    import sys

    from diagnostic_msgs.msg import DiagnosticArray
    from nav_msgs.msg import OccupancyGrid

    from lrm_nav.orchestration.dds import frame_publisher_env
    from lrm_nav.io.ros import LIVE_QOS
    from lrm_nav.io.spin import BackgroundNode
    from lrm_nav.orchestration.process import NodeProcess, interrupt_popen, wait_for

    harness = BackgroundNode("bench_layers_probe")
    node = harness.node
    arrivals, drops = [], {}
    layer = "terrain" if model is not None else "dynamic"
    node.create_subscription(OccupancyGrid, f"/lrm/risk/{layer}", lambda m: arrivals.append(time.monotonic()), LIVE_QOS)

    def on_diag(msg):
        for status in msg.status:
            for kv in status.values:
                drops[kv.key] = int(kv.value)

    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    # The cameras in a process of their own, as their drivers are, with the Fast DDS profile for frame
    # publishers (lrm_nav.orchestration.dds: without it a third of the colour images never reached the node).
    feeder = subprocess.Popen([sys.executable, __file__, "--feed", str(cameras), "--feed-transport", transport],
                              start_new_session=True, env=frame_publisher_env(os.environ))
    params = {"rate": 30.0, "cameras": CAMERAS[:cameras], "image_transport": transport}
    if model is not None:
        params.update(label_source="segformer", model_path=str(model))
    executable = f"{layer}_layer"
    proc = NodeProcess(executable, params=params,
                       log_path=Path(tempfile.gettempdir()) / f"bench_{executable}.log").start()
    try:
        wait_for(lambda: len(arrivals) > 3, 120.0)
        time.sleep(1.0)  # past the first frames (numba and ONNX Runtime warm up)
        n0 = len(arrivals)
        d0 = dict(drops)
        feeder0, node0, probe0 = _cpu_seconds(feeder.pid), _cpu_seconds(proc.proc.pid), time.process_time()
        time.sleep(seconds)
        n1, d1 = len(arrivals), dict(drops)
        feeder_cpu = (_cpu_seconds(feeder.pid) - feeder0) / seconds
        node_cpu = (_cpu_seconds(proc.proc.pid) - node0) / seconds
        probe_cpu = (time.process_time() - probe0) / seconds
    finally:
        proc.stop()
        interrupt_popen(feeder, timeout=10.0)
        harness.close()
    rate = (n1 - n0) / seconds
    processed = d1.get("frames_processed", 0) - d0.get("frames_processed", 0)
    per_camera = {ns: (d1.get(f"frames_processed.{ns}", 0) - d0.get(f"frames_processed.{ns}", 0)) / seconds
                  for ns in CAMERAS[:cameras]}
    dropped = d1.get("frames_dropped", 0) - d0.get("frames_dropped", 0)
    target = 15.0 if cameras == 1 or model is None else 10.0
    print(f"  {executable} process, {cameras} camera(s) at 20 Hz, 640x480 {transport} over DDS, "
          f"{model.name if model else 'depth'}: "
          f"{rate:5.1f} Hz published, {processed} frames processed and {dropped} dropped (newest kept) in "
          f"{seconds:.0f} s   target >= {target:g} Hz ({'met' if rate >= target else 'MISSED'})")
    # The processes share the 2 cores: the cameras' cost (building and serialising the images) is
    # cores the node's inference does not get.
    if model is not None:  # terrain_layer counts each camera's frames on /diagnostics
        print("    fresh labels per camera: " + ", ".join(f"{ns} {hz:.1f} Hz" for ns, hz in per_camera.items()))
    if len(per_camera) > 1 and min(per_camera.values()) > 0:
        print(f"    fairness: the slower camera's fresh rate is {min(per_camera.values()) / max(per_camera.values()):.0%} "
              "of the faster's   target >= 80%")
    print(f"    cores busy: cameras {feeder_cpu:.2f}, {executable} {node_cpu:.2f}, this probe {probe_cpu:.2f} "
          f"(of {os.cpu_count()})")
    return rate


def bench_decode(repeats: int) -> None:
    """Decoding a 640 x 480 frame as the camera nodes do: JPEG colour and compressedDepth (16UC1, PNG)
    beside raw, and each message's size."""
    from lrm_nav.io.image_msg import (color_from_compressed, color_from_msg, compressed_depth_msg, compressed_msg,
                                      depth_from_compressed, depth_from_msg, image_msg)

    import cv2

    _, _, depth, _ = scene_frame()
    rgb = camera_image()
    path = Path(__file__).resolve().parents[1] / "test" / "data" / "photos" / "milrem_trolley1.jpg"
    photo = cv2.resize(cv2.cvtColor(cv2.imread(str(path)), cv2.COLOR_BGR2RGB), (640, 480))
    depth_mm = np.nan_to_num(depth * 1000.0).round().astype(np.uint16)
    pairs = {"colour": (image_msg(rgb, "rgb8"), compressed_msg(rgb), color_from_msg, color_from_compressed),
             "a real photo": (image_msg(photo, "rgb8"), compressed_msg(photo), color_from_msg, color_from_compressed),
             "depth": (image_msg(depth_mm, "16UC1"), compressed_depth_msg(depth_mm), depth_from_msg,
                       depth_from_compressed)}
    print("decoding a 640x480 frame (one core):")
    for name, (raw, packed, from_raw, from_packed) in pairs.items():
        t_raw = median_ms(lambda: from_raw(raw), repeats)
        t_packed = median_ms(lambda: from_packed(packed), repeats)
        print(f"{line(f'{name}: {packed.format}', t_packed, 5.0)}\n    raw {t_raw:.2f} ms (x{t_packed / t_raw:.1f}); "
              f"{len(packed.data) / 1e3:.1f} kB against {len(raw.data) / 1e3:.1f} kB raw "
              f"(x{len(raw.data) / len(packed.data):.1f} smaller)")


def bench_transports(device: str, seconds: float) -> int:
    """terrain_layer (SegFormer-B0 int8, two cameras) and dynamic_layer (two cameras) over DDS, fed raw and
    then compressed frames: each layer's rate with compressed input beside raw."""
    bench_decode(30)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        bench_terrain_update("B0", (256, 320), 3, device, folder, int8=True)
        print("\nthe layers' rate, raw against compressed input:")
        for model in (folder / "B0.int8.onnx", None):
            rates = {t: bench_node_rate(model, 2, seconds, t) for t in ("raw", "compressed")}
            print(f"    {'terrain' if model else 'dynamic'}_layer: compressed {rates['compressed']:.1f} Hz against raw "
                  f"{rates['raw']:.1f} Hz (x{rates['compressed'] / max(rates['raw'], 1e-9):.2f})")
    return 0


def _cpu_seconds(pid: int) -> float:
    """User plus system CPU seconds of process ``pid`` (all its threads), from /proc."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--device", default="cpu", help="SegFormer device: cpu, cuda, tensorrt, auto (default cpu)")
    parser.add_argument("--repeats", type=int, default=10, help="repeats of each timing (default 10)")
    parser.add_argument("--no-segformer", action="store_true", help="only the frames' geometry")
    parser.add_argument("--b2", action="store_true", help="also SegFormer-B2 at 512x512 (for a GPU)")
    parser.add_argument("--no-node", action="store_true", help="skip the terrain_layer process over DDS")
    parser.add_argument("--node-seconds", type=float, default=15.0)
    parser.add_argument("--feed", type=int, metavar="CAMERAS", help=argparse.SUPPRESS)  # bench_node_rate's cameras
    parser.add_argument("--feed-transport", default="raw", help=argparse.SUPPRESS)
    parser.add_argument("--transports", action="store_true",
                        help="only the layers' rate over DDS with raw against compressed input (B0 int8, two cameras)")
    args = parser.parse_args(argv)
    if args.feed:
        feed_cameras(args.feed, args.feed_transport)
        return 0
    if args.transports:
        return bench_transports(args.device, args.node_seconds)
    bench_frames(max(20, args.repeats))
    if args.no_segformer:
        return 0
    bench_real_scores(args.repeats)
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        bench_terrain_update("B0", (256, 320), args.repeats, args.device, folder, int8=True)
        if args.b2:
            bench_terrain_update("B2", (512, 512), max(3, args.repeats // 2), args.device, folder, int8=False)
        if not args.no_node:
            print("\nterrain_layer at camera rate:")
            for cameras in (1, 2):
                for model in (folder / "B0.onnx", folder / "B0.int8.onnx", folder / "B0.stock.onnx"):
                    bench_node_rate(model, cameras, args.node_seconds)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
