"""Risk grids to pictures (PNG through OpenCV): one tile per grid, titled, tiled into a panel."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

UNKNOWN_BGR = (150, 150, 150)


def risk_tile(risk: np.ndarray, title: str, cell_px: int = 8) -> np.ndarray:
    """A BGR image of a risk grid (0..100, NaN unknown): green safe -> red lethal, grey unknown.

    Row 0 of the grid is drawn at the bottom, so north is up as in RViz.
    """
    risk = np.asarray(risk, dtype=np.float32)
    level = np.nan_to_num(np.clip(risk, 0.0, 100.0), nan=0.0)
    # Green (0) through yellow (50) to red (100), in BGR.
    red = np.clip(level / 50.0, 0.0, 1.0) * 255.0
    green = np.clip((100.0 - level) / 50.0, 0.0, 1.0) * 255.0
    image = np.stack([np.zeros_like(level), green, red], axis=-1).astype(np.uint8)
    image[np.isnan(risk)] = UNKNOWN_BGR
    image = np.flipud(image)
    image = cv2.resize(image, (image.shape[1] * cell_px, image.shape[0] * cell_px),
                       interpolation=cv2.INTER_NEAREST)
    header = np.full((28, image.shape[1], 3), 255, dtype=np.uint8)
    cv2.putText(header, title, (4, 20), cv2.FONT_HERSHEY_SIMPLEX, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    return np.vstack([header, image])


def panel(tiles: list, columns: int, gap: int = 6) -> np.ndarray:
    """Tiles (same size) in rows of ``columns``, white gaps between."""
    h, w = tiles[0].shape[:2]
    rows = (len(tiles) + columns - 1) // columns
    out = np.full((rows * (h + gap) + gap, columns * (w + gap) + gap, 3), 255, dtype=np.uint8)
    for i, tile in enumerate(tiles):
        r, c = divmod(i, columns)
        y, x = gap + r * (h + gap), gap + c * (w + gap)
        out[y : y + h, x : x + w] = tile
    return out


def write_png(path, image: np.ndarray) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(path), image):
        raise OSError(f"could not write {path}")
    return path
