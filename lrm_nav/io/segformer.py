"""SegFormer semantic segmentation (transformers), loaded from a local Hugging Face folder.

``from_pretrained(model_path)`` only: no hub access is assumed or tried.
Preprocessing is what SegFormer's image processor does (resize to the model's
input size, scale to 0..1, ImageNet normalisation), done in torch on the
whole batch; logits are upsampled back to each image's size and argmaxed.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

IMAGENET_MEAN = (0.485, 0.456, 0.406)
IMAGENET_STD = (0.229, 0.224, 0.225)
DEFAULT_INPUT_SIZE = (512, 512)  # (height, width), SegformerImageProcessor's default


class SegmenterError(RuntimeError):
    """The model cannot be loaded or run; the text says why."""


def resolve_device(device: str) -> str:
    """``auto`` -> ``cuda`` when a GPU is there, else ``cpu``; anything else as given."""
    import torch

    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device.startswith("cuda") and not torch.cuda.is_available():
        raise SegmenterError(f"device '{device}' asked for, but torch sees no CUDA device")
    return device


class SegformerSegmenter:
    """A SegFormer model on ``device``; ``segment`` turns a batch of RGB images into class-id images."""

    def __init__(self, model_path, device: str, input_size=None):
        import torch
        from transformers import SegformerForSemanticSegmentation

        path = Path(model_path)
        if not (path / "config.json").is_file():
            raise SegmenterError(f"no SegFormer model at '{model_path}' (expected a folder with config.json "
                                 "and weights, as save_pretrained writes)")
        self.device = resolve_device(device)
        try:
            model = SegformerForSemanticSegmentation.from_pretrained(str(path), local_files_only=True)
        except (OSError, ValueError) as err:
            raise SegmenterError(f"cannot load SegFormer from '{model_path}': {err}") from None
        self.model = model.eval().to(self.device)
        self.id2label = {int(k): v for k, v in model.config.id2label.items()}
        size, mean, std = DEFAULT_INPUT_SIZE, IMAGENET_MEAN, IMAGENET_STD
        processor = path / "preprocessor_config.json"
        if processor.is_file():
            cfg = json.loads(processor.read_text())
            if isinstance(cfg.get("size"), dict) and "height" in cfg["size"]:
                size = (int(cfg["size"]["height"]), int(cfg["size"]["width"]))
            mean = tuple(cfg.get("image_mean", mean))
            std = tuple(cfg.get("image_std", std))
        self.input_size = tuple(input_size) if input_size else size
        self._mean = torch.tensor(mean, dtype=torch.float32, device=self.device).view(1, 3, 1, 1)
        self._std = torch.tensor(std, dtype=torch.float32, device=self.device).view(1, 3, 1, 1)

    @property
    def num_labels(self) -> int:
        return int(self.model.config.num_labels)

    def segment(self, images: list) -> list:
        """RGB uint8 images (h, w, 3), any sizes -> class ids (h, w) int32 each, in one forward pass."""
        import torch
        import torch.nn.functional as F

        if not images:
            return []
        with torch.inference_mode():
            batch = []
            for image in images:
                tensor = torch.from_numpy(np.ascontiguousarray(image)).to(self.device)
                tensor = tensor.permute(2, 0, 1).unsqueeze(0).float().div_(255.0)
                batch.append(F.interpolate(tensor, size=self.input_size, mode="bilinear", align_corners=False,
                                           antialias=True))
            pixels = (torch.cat(batch) - self._mean) / self._std
            logits = self.model(pixel_values=pixels).logits
            out = []
            for i, image in enumerate(images):
                up = F.interpolate(logits[i : i + 1], size=image.shape[:2], mode="bilinear", align_corners=False)
                out.append(up.argmax(dim=1)[0].to(torch.int32).cpu().numpy())
        return out
