"""SegFormer, a real forward pass on a tiny random model: torch from its Hugging Face folder, ONNX Runtime
from the file scripts/export_segformer writes from it; classes at logit resolution, and the terrain
layer's grid from them against the full-size upsample reference."""

import json
import subprocess
import sys

import numpy as np
import pytest
from helpers.segformer_model import tiny_segformer

from lrm_nav.io.segformer import (PROVIDERS, SegformerSegmenter, SegmenterError, backend_for, pick_providers,
                                  resolve_device)

TRT, CUDA, CPU = PROVIDERS


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A tiny random model, and its export (fp32, int8 and the one chosen of them) through
    scripts/export_segformer's code, the int8 copy checked on the repository's photos."""
    folder = tmp_path_factory.mktemp("model")
    tiny_segformer(folder / "hf", seed=3, input_size=64)
    done = subprocess.run([sys.executable, "-m", "lrm_nav.tools.export_segformer", str(folder / "hf"),
                           str(folder / "model.onnx")], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    return folder, done.stdout


def test_forced_class_comes_out_everywhere_at_logit_resolution(tmp_path):
    folder = tiny_segformer(tmp_path / "grass", force_class=9)
    seg = SegformerSegmenter(folder, "auto", "auto")
    assert seg.device == "cpu" and seg.num_labels == 150 and seg.input_size == (64, 64)
    assert seg.id2label[9] == "grass" and seg.backend == "torch" and seg.runs_on == "torch on cpu"
    rng = np.random.default_rng(0)
    images = [rng.integers(0, 256, (48, 64, 3), dtype=np.uint8), rng.integers(0, 256, (30, 40, 3), dtype=np.uint8)]
    out = seg.segment(images)  # two cameras, one forward pass, each at the logits' 16 x 16
    assert [o.shape for o in out] == [(16, 16), (16, 16)]
    assert all((o.classes == 9).all() for o in out)
    assert [o.shape for o in seg.segment_full(images)] == [(48, 64), (30, 40)]  # the reference: full size


def test_a_random_model_gives_varied_valid_ids_that_depend_on_the_image(tmp_path):
    seg = SegformerSegmenter(tiny_segformer(tmp_path / "random", seed=1), "cpu", "auto")
    rng = np.random.default_rng(1)
    a = rng.integers(0, 256, (64, 64, 3), dtype=np.uint8)
    out_a = seg.segment([a])[0].classes
    assert out_a.dtype == np.int32 and out_a.min() >= 0 and out_a.max() < 150
    out_b = seg.segment([255 - a])[0].classes
    assert not np.array_equal(out_a, out_b)  # the model really looked at the pixels


def test_the_onnx_export_gives_torchs_classes_and_says_so(exported):
    folder, printed = exported
    meta = json.loads((folder / "model.fp32.json").read_text())
    assert meta["id2label"]["9"] == "grass" and meta["input_size"] == [64, 64] and meta["opset"] >= 17
    assert "classes agree on 100.000% of pixels" in printed
    assert "(dynamic int8): classes agree with fp32 on" in printed and (folder / "model.int8.onnx").is_file()
    torch_seg = SegformerSegmenter(folder / "hf", "cpu", "auto")
    onnx_seg = SegformerSegmenter(folder / "model.fp32.onnx", "auto", "auto")
    assert onnx_seg.backend == "onnxruntime" and onnx_seg.runs_on == "ONNX Runtime on CPU"
    rng = np.random.default_rng(2)
    images = [rng.integers(0, 256, (120, 160, 3), dtype=np.uint8) for _ in range(3)]  # a batch of three
    for a, b in zip(torch_seg.segment(images), onnx_seg.segment(images)):
        assert np.array_equal(a.classes, b.classes)
    int8 = SegformerSegmenter(folder / "model.int8.onnx", "cpu", "auto")
    assert int8.segment(images[:1])[0].shape == (16, 16)


def test_the_int8_copy_is_the_shipped_export_only_where_its_classes_agree_on_the_photos(exported, tmp_path):
    from lrm_nav.tools.export_segformer import REPOSITORY_PHOTOS, agreement, classes, load_photos

    folder, printed = exported
    photos = load_photos(REPOSITORY_PHOTOS)
    assert len(photos) >= 2
    fp32 = SegformerSegmenter(folder / "model.fp32.onnx", "cpu", "auto")
    int8 = SegformerSegmenter(folder / "model.int8.onnx", "cpu", "auto")
    measured = agreement(classes(fp32, photos), classes(int8, photos))
    meta = json.loads((folder / "model.json").read_text())
    assert meta["int8_agreement_on_photos"] == pytest.approx(measured, abs=1e-9)
    shipped = "model.int8.onnx" if measured >= 0.98 else "model.fp32.onnx"
    assert meta["precision"] == ("int8" if measured >= 0.98 else "fp32")
    assert (folder / "model.onnx").read_bytes() == (folder / shipped).read_bytes()
    assert f"model.onnx is the {meta['precision']} export" in printed
    # Asked for more agreement than int8 gives, the fp32 export is shipped, and the output says why.
    above = min(1.0, measured + 1e-3)
    if measured < 1.0:
        done = subprocess.run([sys.executable, "-m", "lrm_nav.tools.export_segformer", str(folder / "hf"),
                               str(tmp_path / "strict.onnx"), "--min-agreement", str(above)],
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr[-2000:]
        strict = json.loads((tmp_path / "strict.json").read_text())
        assert strict["precision"] == "fp32" and "int8 agrees with fp32 on only" in strict["chosen_because"]
        assert (tmp_path / "strict.onnx").read_bytes() == (tmp_path / "strict.fp32.onnx").read_bytes()
    # No photos to check on: fp32, and said so.
    done = subprocess.run([sys.executable, "-m", "lrm_nav.tools.export_segformer", str(folder / "hf"),
                           str(tmp_path / "blind.onnx"), "--min-agreement", "0", "--photos", str(tmp_path / "none")],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert json.loads((tmp_path / "blind.json").read_text())["precision"] == "fp32"
    assert "no photos in" in done.stdout


def test_the_export_is_rewritten_and_the_stock_graph_is_there_on_request(exported, tmp_path):
    folder, printed = exported
    rewritten = "rewritten (decode head folded, feed-forwards channels first)"
    assert f"graph {rewritten}" in printed
    assert json.loads((folder / "model.json").read_text())["graph"] == rewritten
    done = subprocess.run([sys.executable, "-m", "lrm_nav.tools.export_segformer", str(folder / "hf"),
                           str(tmp_path / "stock.onnx"), "--stock", "--fp32"], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "graph stock)" in done.stdout and "classes agree on 100.000% of pixels" in done.stdout
    image = np.random.default_rng(4).integers(0, 256, (48, 64, 3), dtype=np.uint8)
    ours = SegformerSegmenter(folder / "model.fp32.onnx", "cpu", "auto").logits([image])
    stock = SegformerSegmenter(tmp_path / "stock.onnx", "cpu", "auto").logits([image])
    np.testing.assert_allclose(ours, stock, atol=1e-5)


def test_an_onnx_model_runs_at_the_size_it_was_exported_for(exported):
    folder, _ = exported
    assert SegformerSegmenter(folder / "model.onnx", "cpu", "auto", input_size=(64, 64)).input_size == (64, 64)
    with pytest.raises(SegmenterError, match="exported for 64x64 input, not 128x128"):
        SegformerSegmenter(folder / "model.onnx", "cpu", "auto", input_size=(128, 128))


def test_the_layer_from_logit_resolution_agrees_with_the_full_upsample(exported):
    """On simulated frames of the field hospital (the sim's RGB), the terrain window built from classes
    at logit resolution and the one built from full-size classes agree on at least 99% of observed cells."""
    from lrm_nav.core.layers.terrain import TerrainMapper
    from lrm_nav.core.pipeline import TerrainStage
    from lrm_nav.io.config import load_cost_table, load_settings, load_stack, node_files
    from lrm_nav.sim.field import FieldSimSettings, FieldSimulation
    from lrm_nav.sim.world import generate_world
    from lrm_nav.sim.world_files import load_layout

    folder, _ = exported
    seg = SegformerSegmenter(folder / "model.onnx", "cpu", "auto")
    world = generate_world(4, 2.0, load_layout())
    settings = load_settings(FieldSimSettings, "field_sim", node_files("field_sim"),
                             {"camera_width": 160, "camera_height": 120})  # the rig the layers know
    stack = load_stack()
    table = load_cost_table(None, seg.id2label)
    stage = TerrainStage(stack.terrain, table)
    low, full = (TerrainMapper(table, stack.terrain.camera.window, stack.terrain.terrain) for _ in range(2))
    agree = observed = 0
    for i, start in enumerate([(-24.0, 0.0, 0.0), (-10.0, 3.0, 1.5), (0.0, 0.0, -0.5), (10.0, -3.0, 3.0)]):
        sim = FieldSimulation(world, settings, start)
        base = sim.base_pose()
        for shot in sim.shoot(float(i), base):
            if shot.camera not in stage.cameras:
                continue  # a side camera: depth only, not the semantic layer's
            depth = shot.depth_mm.astype(np.float32) / 1000.0
            depth[shot.depth_mm == 0] = np.nan
            camera = stage.cameras[shot.camera]
            low.add_frame(camera, seg.segment([shot.rgb])[0], depth, sim.intrinsics, base, float(i))
            full.add_frame(camera, seg.segment_full([shot.rgb])[0], depth, sim.intrinsics, base, float(i))
        a, _ = low.window(start[0], start[1], float(i))
        b, _ = full.window(start[0], start[1], float(i))
        seen = np.isfinite(a) | np.isfinite(b)
        observed += int(seen.sum())
        agree += int((seen & ((a == b) | (np.isnan(a) & np.isnan(b)))).sum())
    assert observed > 500 and agree / observed >= 0.99, (agree, observed)


def test_class_scores_give_the_upsampled_argmax_at_any_pixel(exported):
    # Every pixel of a 120 x 160 image, from 16 x 16 scores: the same class as the full upsample.
    folder, _ = exported
    seg = SegformerSegmenter(folder / "model.onnx", "cpu", "auto")
    image = np.random.default_rng(5).integers(0, 256, (120, 160, 3), dtype=np.uint8)
    sampled = seg.segment([image])[0].at(np.arange(120 * 160), (120, 160)).reshape(120, 160)
    reference = seg.segment_full([image])[0]
    assert np.mean(sampled == reference) >= 0.99  # a random model: the most contested scores there are


def test_providers_are_the_best_present_with_the_cpu_to_fall_back_on():
    assert pick_providers("auto", [CPU, CUDA, TRT]) == [TRT, CUDA, CPU]
    assert pick_providers("auto", [CUDA, CPU]) == [CUDA, CPU]
    assert pick_providers("auto", ["AzureExecutionProvider", CPU]) == [CPU]
    assert pick_providers("cpu", [TRT, CUDA, CPU]) == [CPU]
    assert pick_providers("cuda", [CUDA, CPU]) == [CUDA, CPU]
    with pytest.raises(SegmenterError, match="asked for, but ONNX Runtime has only"):
        pick_providers("cuda", [CPU])
    with pytest.raises(SegmenterError, match="device must be"):
        pick_providers("gpu", [CPU])


def test_the_backend_follows_the_model_file():
    assert backend_for("m/model.onnx", "auto") == "onnxruntime" and backend_for("m/segformer-b0", "auto") == "torch"
    with pytest.raises(SegmenterError, match="ONNX Runtime runs an .onnx file"):
        backend_for("m/segformer-b0", "onnxruntime")
    with pytest.raises(SegmenterError, match="backend must be"):
        backend_for("m/model.onnx", "tensorflow")


def test_missing_or_broken_models_are_a_clear_error(tmp_path):
    with pytest.raises(SegmenterError, match="no SegFormer model at"):
        SegformerSegmenter(tmp_path / "nothing", "cpu", "auto")
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "config.json").write_text("{}")
    with pytest.raises(SegmenterError):
        SegformerSegmenter(tmp_path / "broken", "cpu", "auto")
    with pytest.raises(SegmenterError, match="no ONNX model at"):
        SegformerSegmenter(tmp_path / "none.onnx", "cpu", "auto")
    (tmp_path / "bad.onnx").write_bytes(b"not a model")
    (tmp_path / "bad.json").write_text(json.dumps({"id2label": {"0": "wall"}, "input_size": [64, 64],
                                                   "image_mean": [0, 0, 0], "image_std": [1, 1, 1]}))
    with pytest.raises(SegmenterError, match="cannot load ONNX model"):
        SegformerSegmenter(tmp_path / "bad.onnx", "cpu", "auto")


def test_cuda_asked_for_without_a_gpu():
    import torch

    if torch.cuda.is_available():
        pytest.skip("a GPU is present")
    with pytest.raises(SegmenterError, match="no CUDA device"):
        resolve_device("cuda")
