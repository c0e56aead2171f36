"""``scripts/export_segformer MODEL_DIR OUT.onnx [--int8]``: a Hugging Face SegFormer folder to ONNX.

Writes OUT.onnx (opset 17 or later, dynamic batch) and OUT.json beside it (the label names and the
preprocessing the terrain layer needs), then runs both the export and the torch model on a sample image
and prints how far their logits are apart and on how many pixels their classes agree. The model is
rewritten for export (``lrm_nav.io.segformer_export``: the decode head folded, the feed-forwards channels
first; the same logits for less work); ``--stock`` exports it as Hugging Face writes it. ``--int8`` also
writes OUT.int8.onnx, dynamically quantised, and prints its class agreement with the fp32 export.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def agreement(a: list, b: list) -> float:
    return float(np.mean([np.mean(x == y) for x, y in zip(a, b)]))


def sample_images(n: int = 2, image_seed: int = 0) -> list:
    """Camera-sized sample frames: smooth colour fields with edges, closer to a photo than noise."""
    rng = np.random.default_rng(image_seed)
    h, w = 480, 640
    v, u = np.mgrid[0:h, 0:w] / np.array([h, w]).reshape(2, 1, 1)
    images = []
    for _ in range(n):
        phases = rng.uniform(0, 2 * np.pi, 3)
        field = np.stack([np.sin(6 * u + 4 * v + p) for p in phases], axis=-1)
        field += (u > rng.uniform(0.3, 0.7))[..., None] * rng.uniform(-1, 1, 3)
        images.append(np.clip(127.5 + 90.0 * field, 0, 255).astype(np.uint8))
    return images


def main(argv=None) -> int:
    from lrm_nav.io.segformer import SegformerSegmenter, SegmenterError, export_onnx, quantize_int8

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model_dir", help="a Hugging Face SegFormer folder (save_pretrained)")
    parser.add_argument("out", help="the ONNX file to write (OUT.json is written beside it)")
    parser.add_argument("--int8", action="store_true", help="also write OUT.int8.onnx, dynamically quantised")
    parser.add_argument("--opset", type=int, default=17, help="ONNX opset, 17 or later (default 17)")
    parser.add_argument("--stock", action="store_true", help="export the model as Hugging Face writes it, not "
                        "rewritten (the reference bench_layers times the rewritten one against)")
    args = parser.parse_args(argv)
    if args.opset < 17:
        parser.error("--opset must be 17 or later")
    out = Path(args.out)
    if out.suffix != ".onnx":
        parser.error("OUT must end in .onnx")
    try:
        torch_model = SegformerSegmenter(args.model_dir, "cpu", "torch")
        export_onnx(args.model_dir, out, args.opset, rewrite=not args.stock)
        onnx_model = SegformerSegmenter(out, "cpu", "onnxruntime")
    except SegmenterError as err:
        print(f"export_segformer: {err}", file=sys.stderr)
        return 1
    images = sample_images()
    reference, exported = torch_model.logits(images), onnx_model.logits(images)
    same = agreement(list(reference.argmax(axis=1)), list(exported.argmax(axis=1)))
    graph = json.loads(out.with_suffix(".json").read_text())["graph"]
    print(f"export_segformer: wrote {out} and {out.with_suffix('.json')} ({len(onnx_model.id2label)} classes, input "
          f"{onnx_model.input_size[0]}x{onnx_model.input_size[1]}, opset {args.opset}, dynamic batch, graph "
          f"{graph})")
    print(f"  against torch on {len(images)} sample frames: max |logit difference| "
          f"{float(np.abs(reference - exported).max()):.2e}, classes agree on {100 * same:.3f}% of pixels")
    if same < 0.999:
        print("export_segformer: the export does not agree with torch", file=sys.stderr)
        return 1
    if args.int8:
        int8_path = out.with_suffix(".int8.onnx")
        quantize_int8(out, int8_path)
        int8 = SegformerSegmenter(int8_path, "cpu", "onnxruntime")
        agree = agreement(list(exported.argmax(axis=1)), list(int8.logits(images).argmax(axis=1)))
        print(f"  wrote {int8_path} (dynamic int8): classes agree with fp32 on {100 * agree:.2f}% of pixels")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
