"""SegFormer semantic segmentation, from a local Hugging Face folder (torch) or an ONNX file that
``scripts/export_segformer`` wrote from one (ONNX Runtime). No hub access is assumed or tried.

Preprocessing is SegFormer's image processor's (resize to the model's input size, scale to 0..1,
ImageNet normalisation), the same numpy code for both backends, on the whole batch. The class of a
pixel is taken at logit resolution (a quarter of the input size): the argmax over the 150 classes of
the decoder's output, never a 150 x H x W upsample to the camera's size (that cost 470-590 ms a 640 x
480 frame on this CPU, the forward pass 83-150 ms). The terrain layer samples the scores at the depth
pixels it back-projects (``core.layers.terrain.ClassScores``: the same classes as the upsample, exactly);
``segment_full`` keeps the full-size upsample as the reference the tests compare against.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from lrm_nav.core.stack import SEGMENTATION_BACKENDS as BACKENDS

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
DEFAULT_INPUT_SIZE = (512, 512)  # (height, width), SegformerImageProcessor's default
# ONNX Runtime's execution providers, best first: where present, the first is used.
PROVIDERS = ("TensorrtExecutionProvider", "CUDAExecutionProvider", "CPUExecutionProvider")


class SegmenterError(RuntimeError):
    """The model cannot be loaded or run; the text says why."""


def resolve_device(device: str) -> str:
    """``auto`` -> ``cuda`` when torch sees a GPU, else ``cpu``; anything else as given."""
    import torch

    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise SegmenterError(f"device '{device}' asked for, but torch sees no CUDA device")
    return device


def pick_providers(device: str, available) -> list[str]:
    """The ONNX Runtime providers for ``device`` (auto, cpu, cuda, tensorrt) among ``available``: for auto,
    TensorRT, then CUDA, then the CPU, whichever are present (the CPU always last, as the fallback)."""
    available = list(available)
    wanted = {"auto": PROVIDERS, "cpu": PROVIDERS[2:], "cuda": PROVIDERS[1:], "tensorrt": PROVIDERS}.get(device)
    if wanted is None:
        raise SegmenterError(f"device must be auto, cpu, cuda or tensorrt for ONNX Runtime, got '{device}'")
    chosen = [p for p in wanted if p in available]
    if device in ("cuda", "tensorrt") and chosen[:1] != [wanted[0]]:
        raise SegmenterError(f"device '{device}' asked for, but ONNX Runtime has only {', '.join(available)}")
    if not chosen:
        raise SegmenterError(f"ONNX Runtime offers none of {', '.join(wanted)} (only {', '.join(available)})")
    return chosen


def _preprocessing(folder: Path):
    """(input size (h, w), mean, std) from a Hugging Face folder's preprocessor_config.json."""
    size, mean, std = DEFAULT_INPUT_SIZE, IMAGENET_MEAN, IMAGENET_STD
    processor = folder / "preprocessor_config.json"
    if processor.is_file():
        cfg = json.loads(processor.read_text())
        if isinstance(cfg.get("size"), dict) and "height" in cfg["size"]:
            size = (int(cfg["size"]["height"]), int(cfg["size"]["width"]))
        mean = tuple(cfg.get("image_mean", mean))
        std = tuple(cfg.get("image_std", std))
    return size, mean, std


def labels_file(onnx_path) -> Path:
    """Where ``scripts/export_segformer`` keeps an ONNX model's labels and preprocessing: beside it."""
    path = Path(onnx_path)
    return path.with_suffix(".json")


class _TorchModel:
    def __init__(self, folder: Path, device: str):
        import torch
        from transformers import SegformerForSemanticSegmentation
        from transformers.utils import logging as hf_logging

        hf_logging.disable_progress_bar()  # "Loading weights" bars are noise in a node's log
        if not (folder / "config.json").is_file():
            raise SegmenterError(f"no SegFormer model at '{folder}' (expected a folder with config.json and "
                                 "weights, as save_pretrained writes, or an .onnx file from scripts/export_segformer)")
        self.device = resolve_device(device)
        try:
            model = SegformerForSemanticSegmentation.from_pretrained(str(folder), local_files_only=True)
        except (OSError, ValueError) as err:
            raise SegmenterError(f"cannot load SegFormer from '{folder}': {err}") from None
        self.model = model.eval().to(self.device)
        self.id2label = {int(k): v for k, v in model.config.id2label.items()}
        self.preprocessing = _preprocessing(folder)
        self.runs_on = f"torch on {self.device}"
        self._torch = torch

    def logits(self, pixels: np.ndarray) -> np.ndarray:
        torch = self._torch
        with torch.inference_mode():
            out = self.model(pixel_values=torch.from_numpy(pixels).to(self.device)).logits
            return out.float().cpu().numpy()


class _OnnxModel:
    def __init__(self, path: Path, device: str, threads: int = 0):
        try:
            import onnxruntime as ort
        except ImportError:
            raise SegmenterError("backend onnxruntime asked for, but onnxruntime is not installed") from None
        meta_file = labels_file(path)
        if not path.is_file():
            raise SegmenterError(f"no ONNX model at '{path}'")
        if not meta_file.is_file():
            raise SegmenterError(f"no labels beside '{path}' (expected {meta_file.name}, as scripts/export_segformer "
                                 "writes)")
        meta = json.loads(meta_file.read_text())
        providers = pick_providers(device, ort.get_available_providers())
        options = ort.SessionOptions()
        if threads:
            options.intra_op_num_threads = threads
        # Idle pool threads sleep instead of spinning: on a CPU the node shares with its own window thread,
        # the executor and the DDS threads, spinning doubled a forward pass under load (44 -> 89 ms).
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        try:
            self.session = ort.InferenceSession(str(path), options, providers=providers)
        except Exception as err:  # onnxruntime raises its own exception types for a bad file
            raise SegmenterError(f"cannot load ONNX model '{path}': {err}") from None
        self.id2label = {int(k): v for k, v in meta["id2label"].items()}
        self.preprocessing = (tuple(meta["input_size"]), tuple(meta["image_mean"]), tuple(meta["image_std"]))
        used = self.session.get_providers()[0]
        self.runs_on = f"ONNX Runtime on {used.replace('ExecutionProvider', '')}"
        self._input = self.session.get_inputs()[0].name

    def logits(self, pixels: np.ndarray) -> np.ndarray:
        return self.session.run(None, {self._input: pixels})[0]


def backend_for(model_path, backend: str) -> str:
    """Which backend runs ``model_path``: an .onnx file runs on ONNX Runtime, a Hugging Face folder on
    torch; ``backend`` other than auto must agree."""
    onnx = str(model_path).endswith(".onnx")
    if backend not in BACKENDS:
        raise SegmenterError(f"backend must be one of {', '.join(BACKENDS)}, got '{backend}'")
    if backend == "auto":
        return "onnxruntime" if onnx else "torch"
    if (backend == "onnxruntime") != onnx:
        raise SegmenterError(f"backend {backend} cannot run '{model_path}': ONNX Runtime runs an .onnx file "
                             "(scripts/export_segformer), torch a Hugging Face folder")
    return backend


class SegformerSegmenter:
    """A SegFormer model; ``segment`` turns a batch of RGB images into class-id images at logit resolution."""

    def __init__(self, model_path, device: str, backend: str, input_size=None, threads: int = 0):
        path = Path(model_path)
        self.backend = backend_for(path, backend)
        self.model = _OnnxModel(path, device, threads) if self.backend == "onnxruntime" else _TorchModel(path, device)
        self.id2label = self.model.id2label
        size, mean, std = self.model.preprocessing
        self.input_size = tuple(input_size) if input_size else tuple(size)
        if self.backend == "onnxruntime" and self.input_size != tuple(size):
            raise SegmenterError(f"'{path}' was exported for {size[0]}x{size[1]} input, not "
                                 f"{self.input_size[0]}x{self.input_size[1]} (export the model again at that size)")
        self._mean = np.asarray(mean, np.float32).reshape(1, 3, 1, 1)
        self._std = np.asarray(std, np.float32).reshape(1, 3, 1, 1)

    @property
    def runs_on(self) -> str:
        return self.model.runs_on

    @property
    def device(self) -> str:
        return getattr(self.model, "device", "cpu")

    @property
    def num_labels(self) -> int:
        return len(self.id2label)

    def preprocess(self, images: list) -> np.ndarray:
        """RGB uint8 images (h, w, 3) -> the model's input batch (n, 3, H, W) float32, normalised."""
        import cv2

        h, w = self.input_size
        batch = np.empty((len(images), 3, h, w), np.float32)
        for i, image in enumerate(images):
            # Area averaging when shrinking (the image processor's antialiased resize), bilinear otherwise.
            shrink = image.shape[0] > h or image.shape[1] > w
            resized = cv2.resize(np.ascontiguousarray(image), (w, h), interpolation=cv2.INTER_AREA if shrink
                                 else cv2.INTER_LINEAR)
            batch[i] = resized.transpose(2, 0, 1)
        batch *= np.float32(1.0 / 255.0)
        batch -= self._mean
        batch /= self._std
        return batch

    def logits(self, images: list) -> np.ndarray:
        """(n, classes, H/4, W/4) float32 logits of a batch, in one forward pass."""
        return self.model.logits(self.preprocess(images))

    def segment(self, images: list) -> list:
        """Per image its ``ClassScores`` at logit resolution (H/4, W/4): what the terrain layer samples at the
        pixels it back-projects."""
        from lrm_nav.core.layers.terrain import ClassScores

        if not images:
            return []
        return [ClassScores(scores) for scores in self.logits(images)]

    def segment_full(self, images: list) -> list:
        """The reference: logits upsampled bilinearly to each image's size, then argmax (h, w) int32."""
        import torch
        import torch.nn.functional as F

        if not images:
            return []
        logits = torch.from_numpy(self.logits(images))
        return [F.interpolate(logits[i: i + 1], size=image.shape[:2], mode="bilinear", align_corners=False)
                .argmax(dim=1)[0].to(torch.int32).numpy() for i, image in enumerate(images)]


def export_onnx(model_dir, out_path, opset: int = 17, rewrite: bool = True) -> Path:
    """A Hugging Face SegFormer folder -> an ONNX file (dynamic batch, the folder's input size) and its labels
    beside it. ``rewrite``: the model rewritten for export (``segformer_export``: the decode head folded, the
    feed-forwards channels first; the same logits for less work) where it allows; otherwise, or with False,
    as Hugging Face writes it."""
    import torch

    from lrm_nav.io.segformer_export import rewritable, rewrite_for_export

    folder = Path(model_dir)
    torch_model = _TorchModel(folder, "cpu")
    size, mean, std = torch_model.preprocessing
    model = torch_model.model
    graph = "stock"
    if rewrite:
        why_not = rewritable(model)
        if why_not:
            graph = f"stock ({why_not})"
        else:
            rewrite_for_export(model, size)  # this copy of the model is the export's alone: rewritten in place
            graph = "rewritten (decode head folded, feed-forwards channels first)"

    class Logits(torch.nn.Module):
        def __init__(self, inner):
            super().__init__()
            self.inner = inner

        def forward(self, pixel_values):
            return self.inner(pixel_values=pixel_values).logits

    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    sample = torch.zeros((1, 3, *size), dtype=torch.float32)
    torch.onnx.export(Logits(model), (sample,), str(out), input_names=["pixel_values"], output_names=["logits"],
                      dynamic_axes={"pixel_values": {0: "batch"}, "logits": {0: "batch"}}, opset_version=opset,
                      dynamo=False)
    labels_file(out).write_text(json.dumps({
        "id2label": {str(k): v for k, v in sorted(torch_model.id2label.items())},
        "input_size": list(size), "image_mean": list(mean), "image_std": list(std),
        "source": str(folder), "opset": opset, "graph": graph}, indent=1) + "\n")
    return out


def quantize_int8(onnx_path, out_path) -> Path:
    """A dynamically quantised (int8 weights, MatMul and Gemm) copy of an exported model, labels beside it."""
    from onnxruntime.quantization import QuantType, quantize_dynamic

    out = Path(out_path)
    quantize_dynamic(str(onnx_path), str(out), weight_type=QuantType.QInt8, op_types_to_quantize=["MatMul", "Gemm"])
    meta = json.loads(labels_file(onnx_path).read_text())
    meta["quantized"] = "dynamic int8 (MatMul, Gemm)"
    labels_file(out).write_text(json.dumps(meta, indent=1) + "\n")
    return out
