"""SegFormer through transformers, loaded from a local folder: a real forward pass on a tiny model."""

import numpy as np
import pytest
from segformer_model import tiny_segformer

from lrm_nav.io.segformer import SegformerSegmenter, SegmenterError, resolve_device


def test_forced_class_comes_out_everywhere(tmp_path):
    folder = tiny_segformer(tmp_path / "grass", force_class=9)
    seg = SegformerSegmenter(folder, device="auto")
    assert seg.device == "cpu" and seg.num_labels == 150 and seg.input_size == (64, 64)
    assert seg.id2label[9] == "grass"
    rng = np.random.default_rng(0)
    images = [rng.integers(0, 256, (48, 64, 3), dtype=np.uint8), rng.integers(0, 256, (30, 40, 3), dtype=np.uint8)]
    out = seg.segment(images)  # two cameras, one forward pass, each back at its own size
    assert [o.shape for o in out] == [(48, 64), (30, 40)]
    assert all((o == 9).all() for o in out)


def test_a_random_model_gives_varied_valid_ids_that_depend_on_the_image(tmp_path):
    seg = SegformerSegmenter(tiny_segformer(tmp_path / "random", seed=1), device="cpu")
    rng = np.random.default_rng(1)
    a = rng.integers(0, 256, (64, 64, 3), dtype=np.uint8)
    out_a = seg.segment([a])[0]
    assert out_a.dtype == np.int32 and out_a.min() >= 0 and out_a.max() < 150
    out_b = seg.segment([255 - a])[0]
    assert not np.array_equal(out_a, out_b)  # the model really looked at the pixels


def test_missing_model_is_a_clear_error(tmp_path):
    with pytest.raises(SegmenterError, match="no SegFormer model at"):
        SegformerSegmenter(tmp_path / "nothing", "cpu")
    (tmp_path / "broken").mkdir()
    (tmp_path / "broken" / "config.json").write_text("{}")
    with pytest.raises(SegmenterError):
        SegformerSegmenter(tmp_path / "broken", "cpu")


def test_cuda_asked_for_without_a_gpu():
    import torch

    if torch.cuda.is_available():
        pytest.skip("a GPU is present")
    with pytest.raises(SegmenterError, match="no CUDA device"):
        resolve_device("cuda")
