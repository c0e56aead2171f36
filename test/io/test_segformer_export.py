"""SegFormer rewritten for export (lrm_nav.io.segformer_export) against Hugging Face's own, in torch: the
folded decode head, the channels-first feed-forwards, and the whole model give the same logits."""

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from helpers.segformer_model import tiny_segformer

from lrm_nav.io.segformer_export import (ChannelsFirstMixFFN, fold_decode_head, interpolation_matrix, rewritable,
                                         rewrite_for_export, stage_sizes)


@pytest.mark.parametrize("n_in, n_out", [(2, 16), (8, 64), (10, 80), (5, 5), (7, 30), (3, 4)])
def test_the_interpolation_matrix_is_torchs_bilinear_upsample(n_in, n_out):
    x = torch.randn(1, 3, n_in, 6, dtype=torch.float64)
    reference = F.interpolate(x, size=(n_out, 6), mode="bilinear", align_corners=False)
    matrix = torch.from_numpy(interpolation_matrix(n_in, n_out))
    torch.testing.assert_close(matrix @ x, reference)
    assert np.allclose(interpolation_matrix(n_in, n_out).sum(axis=1), 1.0)  # a constant stays that constant


def _model(tmp_path, seed=2):
    from transformers import SegformerForSemanticSegmentation

    return SegformerForSemanticSegmentation.from_pretrained(str(tiny_segformer(tmp_path / "m", seed=seed))).eval()


@pytest.mark.parametrize("size", [(64, 64), (48, 80)])
def test_the_folded_head_gives_the_stock_logits(tmp_path, size):
    model = _model(tmp_path)
    pixels = torch.randn(3, 3, *size)
    with torch.inference_mode():
        stages = model.segformer(pixels, output_hidden_states=True).hidden_states
        stock = model.decode_head(stages)
        folded = fold_decode_head(model, stage_sizes(model, size))(stages)
    assert folded.shape == stock.shape == (3, 150, size[0] // 4, size[1] // 4)
    torch.testing.assert_close(folded, stock, atol=1e-5, rtol=1e-5)
    assert torch.equal(folded.argmax(1), stock.argmax(1))


def test_a_channels_first_feed_forward_gives_the_stock_one(tmp_path):
    model = _model(tmp_path)
    block = next(m for m in model.segformer.modules() if hasattr(m, "layernorm_after"))
    tokens = torch.randn(2, 6 * 10, block.mlp.fc1.in_features)
    with torch.inference_mode():
        torch.testing.assert_close(ChannelsFirstMixFFN(block.mlp)(tokens, 6, 10), block.mlp(tokens, 6, 10),
                                   atol=1e-6, rtol=1e-5)


def test_the_rewritten_model_gives_the_stock_logits(tmp_path):
    model, stock_model = _model(tmp_path), _model(tmp_path)
    pixels = torch.randn(2, 3, 64, 64)
    assert rewritable(model) is None
    rewrite_for_export(model, (64, 64))
    assert sum(isinstance(m, ChannelsFirstMixFFN) for m in model.modules()) == 4  # one per block
    with torch.inference_mode():
        torch.testing.assert_close(model(pixel_values=pixels).logits, stock_model(pixel_values=pixels).logits,
                                   atol=1e-5, rtol=1e-5)


def test_a_model_that_cannot_be_rewritten_says_why(tmp_path):
    model = _model(tmp_path)
    assert "training mode" in rewritable(model.train())
    model.eval().config.reshape_last_stage = False
    assert "reshape_last_stage" in rewritable(model)
