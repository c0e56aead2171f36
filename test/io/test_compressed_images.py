"""image_transport's compressed formats, as field bags and real drivers carry them: compressed colour
(JPEG, PNG) and compressedDepth (16UC1 millimetres, 32FC1 quantised inverse depth), and their refusals."""

import numpy as np
import pytest
from sensor_msgs.msg import CompressedImage

from lrm_nav.io.image_msg import (JPEG_FRAME_MARKERS, ImageMessageError, color_from_compressed, compressed_depth_msg,
                                  compressed_msg, declared_size, depth_from_compressed)


def smooth_depth_mm():
    y, x = np.mgrid[0:48, 0:64]
    depth = (800 + 40 * y + 5 * x).astype(np.uint16)
    depth[:4] = 0  # no return
    return depth


def test_16uc1_compressed_depth_round_trips_exactly():
    depth = smooth_depth_mm()
    back = depth_from_compressed(compressed_depth_msg(depth))
    assert np.isnan(back[:4]).all()
    assert np.allclose(back[4:], depth[4:] / 1000.0, atol=1e-6)


def test_32fc1_compressed_depth_is_inverse_depth_as_the_plugin_quantises_it():
    import cv2

    metres = np.linspace(0.5, 6.0, 48 * 64, dtype=np.float32).reshape(48, 64)
    metres[0, :10] = np.nan
    # compressed_depth_image_transport's encoder, depth_quantization 100, depth_max 10.
    quant_a = 100.0 * (100.0 + 1.0)
    quant_b = 1.0 - quant_a / 10.0
    inverse = np.where(np.isfinite(metres), quant_a / np.nan_to_num(metres, nan=1.0) + quant_b, 0).astype(np.uint16)
    header = np.array([0], "<i4").tobytes() + np.array([quant_a, quant_b], "<f4").tobytes()
    msg = CompressedImage(format="32FC1; compressedDepth png",
                          data=header + cv2.imencode(".png", inverse)[1].tobytes())
    back = depth_from_compressed(msg)
    assert np.isnan(back[0, :10]).all()
    finite = np.isfinite(metres)
    assert np.abs(back[finite] - metres[finite]).max() < 0.01 * 6.0 ** 2  # inverse depth: coarser far away


def test_compressed_colour_jpeg_and_png():
    import cv2

    rgb = np.zeros((48, 64, 3), np.uint8)
    rgb[:, :32] = (200, 30, 30)
    rgb[:, 32:] = (20, 180, 60)
    jpeg = color_from_compressed(compressed_msg(rgb))
    assert jpeg.shape == rgb.shape and np.abs(jpeg.astype(int) - rgb).mean() < 4  # RGB order kept
    png = CompressedImage(format="rgb8; png compressed bgr8",
                          data=cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))[1].tobytes())
    assert (color_from_compressed(png) == rgb).all()


@pytest.mark.parametrize("fmt,data,cause", [
    ("16UC1; compressedDepth rvl", b"\x00" * 40, "depth format unsupported"),
    ("mono8; compressedDepth png", b"\x00" * 40, "depth format unsupported"),
    ("16UC1; compressedDepth png", b"\x00" * 12, "depth image data length wrong"),
    ("16UC1; compressedDepth png", b"\x00" * 12 + b"not a png", "depth image undecodable"),
])
def test_bad_compressed_depth_is_refused_with_its_cause(fmt, data, cause):
    with pytest.raises(ImageMessageError) as err:
        depth_from_compressed(CompressedImage(format=fmt, data=data))
    assert err.value.cause == cause


def test_bad_compressed_colour_is_refused_with_its_cause():
    with pytest.raises(ImageMessageError, match="colour image undecodable"):
        color_from_compressed(CompressedImage(format="rgb8; jpeg compressed bgr8", data=b"\xff\xd8 garbage"))
    with pytest.raises(ImageMessageError, match="colour image empty"):
        color_from_compressed(CompressedImage(format="jpeg", data=b""))
    depth = compressed_depth_msg(smooth_depth_mm())
    with pytest.raises(ImageMessageError, match="is depth, not colour"):
        color_from_compressed(depth)


def with_declared_size(payload: bytes, width: int, height: int) -> bytes:
    """A PNG or JPEG whose header declares ``width`` x ``height`` (the PNG's IHDR CRC made right again)."""
    import zlib

    data = bytearray(payload)
    if data[:8] == b"\x89PNG\r\n\x1a\n":
        data[16:20], data[20:24] = width.to_bytes(4, "big"), height.to_bytes(4, "big")
        data[29:33] = zlib.crc32(bytes(data[12:29])).to_bytes(4, "big")
        return bytes(data)
    i = 2
    while data[i + 1] not in JPEG_FRAME_MARKERS:
        i += 2 + int.from_bytes(data[i + 2:i + 4], "big")
    data[i + 5:i + 7], data[i + 7:i + 9] = height.to_bytes(2, "big"), width.to_bytes(2, "big")
    return bytes(data)


def test_the_headers_declared_size_is_read_without_decoding():
    rgb = np.zeros((30, 40, 3), np.uint8)
    assert declared_size(bytes(compressed_msg(rgb).data)) == (40, 30)
    depth = compressed_depth_msg(smooth_depth_mm())
    assert declared_size(bytes(depth.data)[12:]) == (smooth_depth_mm().shape[1], smooth_depth_mm().shape[0])
    assert declared_size(b"not an image") is None


def test_a_decompression_bomb_is_refused_before_it_is_decoded():
    # 50000 x 50000 declared by a few hundred bytes: refused on the header, nothing allocated.
    depth = compressed_depth_msg(smooth_depth_mm())
    bomb = bytes(depth.data)[:12] + with_declared_size(bytes(depth.data)[12:], 50_000, 50_000)
    with pytest.raises(ImageMessageError) as err:
        depth_from_compressed(CompressedImage(format=depth.format, data=bomb))
    assert err.value.cause == "image too large" and "header" in err.value.detail
    colour = compressed_msg(np.zeros((30, 40, 3), np.uint8))
    bomb = with_declared_size(bytes(colour.data), 60_000, 60_000)
    with pytest.raises(ImageMessageError) as err:
        color_from_compressed(CompressedImage(format=colour.format, data=bomb))
    assert err.value.cause == "image too large"
