"""The folded decode head (lrm_nav.io.segformer_head) against SegFormer's own, in torch: the same logits."""

import numpy as np
import pytest
import torch
import torch.nn.functional as F
from segformer_model import tiny_segformer

from lrm_nav.io.segformer_head import fold_decode_head, foldable, interpolation_matrix


@pytest.mark.parametrize("n_in, n_out", [(2, 16), (8, 64), (10, 80), (5, 5), (7, 30), (3, 4)])
def test_the_interpolation_matrix_is_torchs_bilinear_upsample(n_in, n_out):
    x = torch.randn(1, 3, n_in, 6, dtype=torch.float64)
    reference = F.interpolate(x, size=(n_out, 6), mode="bilinear", align_corners=False)
    matrix = torch.from_numpy(interpolation_matrix(n_in, n_out))
    torch.testing.assert_close(matrix @ x, reference)
    assert np.allclose(interpolation_matrix(n_in, n_out).sum(axis=1), 1.0)  # a constant stays that constant


@pytest.mark.parametrize("size", [(64, 64), (48, 80)])
def test_the_folded_head_gives_the_stock_logits(tmp_path, size):
    from transformers import SegformerForSemanticSegmentation

    model = SegformerForSemanticSegmentation.from_pretrained(str(tiny_segformer(tmp_path / "m", seed=2)))
    model.eval()
    assert foldable(model) is None
    pixels = torch.randn(3, 3, *size)
    with torch.inference_mode():
        stock = model(pixel_values=pixels).logits
        stages = model.segformer(pixels, output_hidden_states=True).hidden_states
        folded = fold_decode_head(model, [tuple(s.shape[2:]) for s in stages])(stages)
    assert folded.shape == stock.shape == (3, 150, size[0] // 4, size[1] // 4)
    torch.testing.assert_close(folded, stock, atol=1e-5, rtol=1e-5)
    assert torch.equal(folded.argmax(1), stock.argmax(1))


def test_a_head_that_cannot_be_folded_says_why(tmp_path):
    from transformers import SegformerForSemanticSegmentation

    model = SegformerForSemanticSegmentation.from_pretrained(str(tiny_segformer(tmp_path / "m")))
    assert "training mode" in foldable(model.train())
    model.eval().config.reshape_last_stage = False
    assert "reshape_last_stage" in foldable(model)
