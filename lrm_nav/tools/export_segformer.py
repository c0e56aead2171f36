"""``scripts/export_segformer MODEL_DIR OUT.onnx [--fp32] [--photos DIR]``: a SegFormer folder to ONNX.

Writes OUT.fp32.onnx (opset 17 or later, dynamic batch) and OUT.fp32.json beside it (the label names and
the preprocessing the terrain layer needs), then runs both the export and the torch model on sample frames
and prints how far their logits are apart and on how many pixels their classes agree. The model is
rewritten for export (``lrm_nav.io.segformer_export``: the decode head folded, the feed-forwards channels
first; the same logits for less work); ``--stock`` exports it as Hugging Face writes it.

It then writes OUT.int8.onnx, dynamically quantised, and compares its classes with the fp32 export's on
real photos (``--photos``; the repository's test/data/photos by default). OUT.onnx, the file to give
terrain_layer, is the int8 copy where its classes agree on at least ``--min-agreement`` (98%) of the
photos' pixels, and the fp32 export otherwise (or with ``--fp32``, or with no photos to check on);
OUT.json says which, and the agreement measured.
"""

from __future__ import annotations

import argparse
import json
import shutil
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


REPOSITORY_PHOTOS = Path(__file__).resolve().parents[2] / "test" / "data" / "photos"


def load_photos(folder) -> list:
    """The RGB images (.jpg, .jpeg, .png) in ``folder``, sorted by name; none if it is not there."""
    import cv2

    folder = Path(folder)
    if not folder.is_dir():
        return []
    images = []
    for path in sorted(folder.iterdir()):
        if path.suffix.lower() in (".jpg", ".jpeg", ".png") and (bgr := cv2.imread(str(path))) is not None:
            images.append(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB))
    return images


def classes(segmenter, images: list) -> list:
    """Class ids at logit resolution, one image at a time (photos differ in size)."""
    return [segmenter.logits([image])[0].argmax(axis=0) for image in images]


def main(argv=None) -> int:
    from lrm_nav.io.segformer import SegformerSegmenter, SegmenterError, export_onnx, labels_file, quantize_int8

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("model_dir", help="a Hugging Face SegFormer folder (save_pretrained)")
    parser.add_argument("out", help="the ONNX file to give terrain_layer (OUT.fp32.onnx, OUT.int8.onnx and the "
                        ".json of each are written beside it)")
    parser.add_argument("--fp32", action="store_true", help="OUT.onnx is the fp32 export; no int8 copy")
    parser.add_argument("--photos", default=str(REPOSITORY_PHOTOS),
                        help="real photos (.jpg, .png) the int8 copy's classes are compared on (default: the "
                        "repository's test/data/photos)")
    parser.add_argument("--min-agreement", type=float, default=0.98,
                        help="the share of the photos' pixels on which int8 must give fp32's class for OUT.onnx "
                        "to be the int8 copy (default 0.98)")
    parser.add_argument("--opset", type=int, default=17, help="ONNX opset, 17 or later (default 17)")
    parser.add_argument("--stock", action="store_true", help="export the model as Hugging Face writes it, not "
                        "rewritten (the reference bench_layers times the rewritten one against)")
    args = parser.parse_args(argv)
    if args.opset < 17:
        parser.error("--opset must be 17 or later")
    if not 0.0 <= args.min_agreement <= 1.0:
        parser.error("--min-agreement must be within 0 and 1")
    out = Path(args.out)
    if out.suffix != ".onnx":
        parser.error("OUT must end in .onnx")
    fp32_path, int8_path = out.with_suffix(".fp32.onnx"), out.with_suffix(".int8.onnx")
    try:
        torch_model = SegformerSegmenter(args.model_dir, "cpu", "torch")
        export_onnx(args.model_dir, fp32_path, args.opset, rewrite=not args.stock)
        onnx_model = SegformerSegmenter(fp32_path, "cpu", "onnxruntime")
    except SegmenterError as err:
        print(f"export_segformer: {err}", file=sys.stderr)
        return 1
    images = sample_images()
    reference, exported = torch_model.logits(images), onnx_model.logits(images)
    same = agreement(list(reference.argmax(axis=1)), list(exported.argmax(axis=1)))
    graph = json.loads(labels_file(fp32_path).read_text())["graph"]
    print(f"export_segformer: wrote {fp32_path} and {labels_file(fp32_path)} ({len(onnx_model.id2label)} classes, "
          f"input {onnx_model.input_size[0]}x{onnx_model.input_size[1]}, opset {args.opset}, dynamic batch, graph "
          f"{graph})")
    print(f"  against torch on {len(images)} sample frames: max |logit difference| "
          f"{float(np.abs(reference - exported).max()):.2e}, classes agree on {100 * same:.3f}% of pixels")
    if same < 0.999:
        print("export_segformer: the export does not agree with torch", file=sys.stderr)
        return 1
    chosen, why, measured = fp32_path, "--fp32 asked for", None
    if not args.fp32:
        quantize_int8(fp32_path, int8_path)
        photos = load_photos(args.photos)
        if not photos:
            why = f"no photos in '{args.photos}' to compare int8 with fp32 on (give --photos)"
        else:
            int8_model = SegformerSegmenter(int8_path, "cpu", "onnxruntime")
            measured = agreement(classes(onnx_model, photos), classes(int8_model, photos))
            print(f"  wrote {int8_path} (dynamic int8): classes agree with fp32 on {100 * measured:.2f}% of the "
                  f"pixels of {len(photos)} photos in {args.photos}")
            if measured >= args.min_agreement:
                chosen, why = int8_path, f"int8 agrees with fp32 on {100 * measured:.2f}% >= {100 * args.min_agreement:g}%"
            else:
                why = f"int8 agrees with fp32 on only {100 * measured:.2f}% < {100 * args.min_agreement:g}%"
    shutil.copyfile(chosen, out)
    meta = json.loads(labels_file(chosen).read_text())
    meta.update(precision="int8" if chosen == int8_path else "fp32", chosen_because=why,
                int8_agreement_on_photos=measured)
    labels_file(out).write_text(json.dumps(meta, indent=1) + "\n")
    print(f"export_segformer: {out} is the {meta['precision']} export: {why}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
