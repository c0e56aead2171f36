"""The semantic layer on real photos with a real, trained ADE20K model (test/data/models: DeepLabV3+
MobileNetV2 as ONNX with its sidecar JSON, the same 150 class ids as SegFormer; test/data/SOURCES.md),
through the ONNX backend terrain_layer uses: the layer's cells agree with the cost table applied to the
model's full-resolution labels, and what a person calls ground comes out traversable while the trolley,
the trees and the bushes come out lethal (real_photos.py: hand-drawn ground truth, ground-plane depth)."""

import numpy as np
import pytest
from helpers.real_photos import HORIZONS, MODEL, cell_truth, ground_camera, hand_labels, photo

from lrm_nav.core.camera import DepthRange, Pose3
from lrm_nav.core.grid import WindowSettings
from lrm_nav.core.layers.terrain import TerrainMapper, TerrainSettings
from lrm_nav.io.config import load_cost_table
from lrm_nav.io.segformer import SegformerSegmenter

# name -> (most ground cells lethal, fewest obstacle cells lethal) with the evidence rule; measured
# 0% / 78% and 22% / 97% (the trail's lethal ground cells are the model's own "plant" on leaf litter).
TARGETS = {"milrem_trolley1": (0.05, 0.70), "milrem_forest2": (0.30, 0.90)}


@pytest.fixture(scope="module")
def model():
    return SegformerSegmenter(MODEL, "cpu", "onnxruntime")


def layer(labels, camera, intrinsics, depth, table, settings=TerrainSettings()):
    mapper = TerrainMapper(table, WindowSettings(), settings)
    mapper.add_frame(camera, labels, depth, intrinsics, Pose3.planar(0.0, 0.0, 0.0), 0.0)
    return mapper.window(0.0, 0.0, 0.0)


def test_the_trained_model_loads_through_the_onnx_backend_with_its_sidecar(model):
    assert model.backend == "onnxruntime" and model.num_labels == 150
    assert model.input_size == (513, 513)
    table = load_cost_table(None, model.id2label)  # the shipped cost table names the model's 150 classes
    assert table.names[9] == "grass" and table.names[12] == "person"


@pytest.mark.parametrize("name", sorted(HORIZONS))
def test_real_photos_ground_traversable_obstacles_lethal(model, name):
    rgb = photo(name)
    camera, intrinsics, depth = ground_camera(name, rgb.shape)
    table = load_cost_table(None, model.id2label)
    scores = model.segment([rgb])[0]
    risk, geometry = layer(scores, camera, intrinsics, depth, table)
    # The layer samples the scores at logit resolution; the reference upsamples them to the photo first.
    reference, _ = layer(model.segment_full([rgb])[0], camera, intrinsics, depth, table)
    lit = np.isfinite(risk) | np.isfinite(reference)
    assert lit.sum() > 150
    assert (risk[lit] == reference[lit]).mean() >= 0.97

    ground, obstacle = cell_truth(camera, intrinsics, depth, hand_labels(name, rgb.shape), geometry, DepthRange())
    assert ground.sum() >= 30 and obstacle.sum() >= 30
    most_ground, fewest_obstacle = TARGETS[name]
    ground_lethal = (risk[ground] >= 100).mean()
    assert ground_lethal <= most_ground, ground_lethal
    assert (risk[obstacle] >= 100).mean() >= fewest_obstacle
    # The costliest pixel per cell (evidence_share 0) walls off more of the ground than the evidence rule.
    costliest, _ = layer(scores, camera, intrinsics, depth, table, TerrainSettings(evidence_share=0.0))
    assert (costliest[ground] >= 100).mean() > ground_lethal
