"""SegFormer rewritten for export: the same logits for less work, in two places.

**The decode head, folded.** The stock head projects each encoder stage to D channels, upsamples the four
to a quarter of the input size, concatenates them (4D channels) and fuses them with a 1x1 convolution to
D, then batch norm, ReLU and the classifier. Projection, fuse and batch norm are all linear per pixel and
bilinear upsampling is linear per channel with weights that sum to one, so they commute: each stage's
projection, its slice of the fuse and the batch norm fold into one 1x1 convolution applied at the
stage's own resolution, and the upsampled stages are summed instead of concatenated. For B0 at 256 x 320
the head's 1.6 GMAC an image become 0.4 (half of it the classifier). The upsampling is two small matrix
products (ONNX Runtime's Resize took longer than they do on the CPU): along the width per stage, then
along the height for all stages at once, which also sums them; the matrices fix the input size the
export runs at. ReLU and the classifier stay as they were.

**The Mix-FFN, channels first.** Each block's feed-forward (fc1, a 3x3 depthwise convolution, GELU, fc2)
runs on a (batch, tokens, channels) sequence and turns its 4x-wide hidden state into an image and back
around the convolution. Here fc1 and fc2 are 1x1 convolutions, so the whole feed-forward runs on the
image and only its C-channel input and output change layout (a quarter of the data moved, and ONNX
Runtime keeps the convolutions in its blocked layout): about a tenth of B0's forward pass on this CPU.

Both exact up to float rounding (the fold is computed in float64); ``scripts/export_segformer`` checks
the export against the stock torch model on every run.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from lrm_nav.core.layers.terrain import bilinear_sources


def interpolation_matrix(n_in: int, n_out: int) -> np.ndarray:
    """(n_out, n_in): ``torch.nn.functional.interpolate(mode="bilinear", align_corners=False)`` along one
    axis, as a matrix (the terrain layer's ``bilinear_sources``, which samples the same upsample)."""
    low, high, frac = bilinear_sources(n_out, n_in)
    matrix = np.zeros((n_out, n_in))
    rows = np.arange(n_out)
    np.add.at(matrix, (rows, low), 1.0 - frac)
    np.add.at(matrix, (rows, high), frac)
    return matrix


def rewritable(model) -> str | None:
    """None when ``model`` can be rewritten for export, else why not."""
    if model.training:
        return "the model is in training mode (batch norm would use batch statistics)"
    if getattr(model.config, "reshape_last_stage", True) is False:
        return "reshape_last_stage is off (the last stage is a sequence, not a map)"
    if len(model.decode_head.linear_projections) < 2:
        return "the encoder has a single stage (nothing to upsample)"
    if not all(_is_mix_ffn(layer.mlp) for layer in _layers(model)):
        return "a block's feed-forward is not fc1, depthwise convolution, activation, fc2"
    return None


def stage_sizes(model, input_size) -> list:
    """The encoder stages' (height, width), finest first, for input images of ``input_size`` (h, w)."""
    with torch.inference_mode():
        stages = model.segformer(torch.zeros((1, 3, *input_size)), output_hidden_states=True).hidden_states
    return [tuple(stage.shape[2:]) for stage in stages]


def rewrite_for_export(model, input_size):
    """``model`` (eval mode, ``rewritable``) with its decode head folded for ``input_size`` (h, w) and every
    Mix-FFN channels first, in place."""
    sizes = stage_sizes(model, input_size)
    for layer in _layers(model):
        layer.mlp = ChannelsFirstMixFFN(layer.mlp)
    model.decode_head = fold_decode_head(model, sizes)
    return model


def _layers(model):
    return [m for m in model.segformer.modules() if hasattr(m, "mlp") and hasattr(m, "layernorm_after")]


def _is_mix_ffn(mlp) -> bool:
    conv = getattr(getattr(mlp, "dwconv", None), "dwconv", None)
    return (isinstance(getattr(mlp, "fc1", None), nn.Linear) and isinstance(getattr(mlp, "fc2", None), nn.Linear)
            and isinstance(conv, nn.Conv2d) and conv.groups == conv.in_channels == mlp.fc1.out_features
            and hasattr(mlp, "activation_fn"))


class ChannelsFirstMixFFN(nn.Module):
    """A block's Mix-FFN on the image: fc1 and fc2 as 1x1 convolutions around the same depthwise
    convolution and activation (dropout is the identity at inference)."""

    def __init__(self, mlp):
        super().__init__()
        self.fc1, self.fc2 = _as_conv(mlp.fc1), _as_conv(mlp.fc2)
        self.dwconv = mlp.dwconv.dwconv
        self.activation = mlp.activation_fn

    def forward(self, hidden_states, height, width):
        batch, _, channels = hidden_states.shape
        image = hidden_states.transpose(1, 2).reshape(batch, channels, height, width)
        image = self.fc2(self.activation(self.dwconv(self.fc1(image))))
        return image.flatten(2).transpose(1, 2)


def _as_conv(linear: nn.Linear) -> nn.Conv2d:
    conv = nn.Conv2d(linear.in_features, linear.out_features, 1, bias=linear.bias is not None)
    conv.weight.data = linear.weight.detach()[:, :, None, None].clone()
    if linear.bias is not None:
        conv.bias.data = linear.bias.detach().clone()
    return conv


def fold_decode_head(model, stage_sizes):
    """A torch module that computes ``model.decode_head``'s logits, folded; ``stage_sizes`` are the
    encoder stages' (height, width), finest first, for the input size it will run at."""
    head = model.decode_head
    stages = len(head.linear_projections)
    width = head.linear_fuse.out_channels
    fuse = head.linear_fuse.weight.detach().double()[:, :, 0, 0]  # (D, stages * D)
    norm = head.batch_norm
    scale = norm.weight.detach().double() / torch.sqrt(norm.running_var.detach().double() + norm.eps)
    bias = norm.bias.detach().double() - norm.running_mean.detach().double() * scale
    weights = []
    for i, mlp in enumerate(head.linear_projections):
        # The stock head concatenates the stages coarsest first.
        block = fuse[:, (stages - 1 - i) * width:(stages - i) * width]
        proj_w, proj_b = mlp.proj.weight.detach().double(), mlp.proj.bias.detach().double()
        weights.append((scale[:, None] * (block @ proj_w)).float())
        bias = bias + scale * (block @ proj_b)
    out_h, out_w = stage_sizes[0]
    along_width = [torch.from_numpy(interpolation_matrix(w, out_w).T.copy()).float() for _, w in stage_sizes[1:]]
    along_height = torch.from_numpy(np.concatenate([interpolation_matrix(h, out_h) for h, _ in stage_sizes[1:]],
                                                   axis=1)).float()
    return FoldedDecodeHead(weights, bias.float(), along_width, along_height, head.classifier)


class FoldedDecodeHead(nn.Module):
    """The folded head: per stage a 1x1 convolution (the first with the summed bias), the interpolation
    matrices, and the stock classifier."""

    def __init__(self, weights, bias, along_width, along_height, classifier):
        super().__init__()
        self.projections = nn.ModuleList()
        for i, w in enumerate(weights):
            conv = nn.Conv2d(w.shape[1], w.shape[0], 1, bias=(i == 0))
            conv.weight.data = w[:, :, None, None].contiguous()
            if i == 0:
                conv.bias.data = bias
            self.projections.append(conv)
        for i, m in enumerate(along_width):
            self.register_buffer(f"along_width_{i}", m)
        self.register_buffer("along_height", along_height)
        self.classifier = classifier

    def forward(self, encoder_hidden_states, **kwargs):
        finest, *coarser = encoder_hidden_states
        summed = self.projections[0](finest)
        # Each coarser stage projected at its own size and upsampled along the width; then the height of
        # all of them in one product, which also sums them.
        widened = [conv(x) @ getattr(self, f"along_width_{i}")
                   for i, (x, conv) in enumerate(zip(coarser, self.projections[1:]))]
        summed = summed + self.along_height @ torch.cat(widened, dim=2)
        return self.classifier(torch.relu(summed))
