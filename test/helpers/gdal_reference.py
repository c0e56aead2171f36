"""Real gdaldem, for cross-checks: GDALDEMProcessing from the libgdal that rasterio's wheel bundles.

No GDAL command-line tools or Python bindings are installed here; rasterio
ships libgdal itself, and its C API is called through ctypes.
"""

import ctypes
import glob
import os

import rasterio
import rasterio._base  # noqa: F401  (loads and initialises the bundled libgdal)


def _libgdal():
    base = os.path.dirname(rasterio.__file__)
    found = glob.glob(os.path.join(base, "..", "rasterio.libs", "libgdal*")) + \
        glob.glob(os.path.join(base, ".libs", "libgdal*"))
    if not found:
        return None
    lib = ctypes.CDLL(found[0])
    lib.GDALAllRegister()
    lib.GDALOpen.restype = ctypes.c_void_p
    lib.GDALOpen.argtypes = [ctypes.c_char_p, ctypes.c_int]
    lib.GDALDEMProcessingOptionsNew.restype = ctypes.c_void_p
    lib.GDALDEMProcessingOptionsNew.argtypes = [ctypes.POINTER(ctypes.c_char_p), ctypes.c_void_p]
    lib.GDALDEMProcessingOptionsFree.argtypes = [ctypes.c_void_p]
    lib.GDALDEMProcessing.restype = ctypes.c_void_p
    lib.GDALDEMProcessing.argtypes = [ctypes.c_char_p, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_char_p,
                                      ctypes.c_void_p, ctypes.POINTER(ctypes.c_int)]
    lib.GDALClose.argtypes = [ctypes.c_void_p]
    return lib


LIBGDAL = _libgdal()


def gdaldem_slope(src_path, dst_path, *options: str):
    """Run ``gdaldem slope SRC DST OPTIONS`` in-process; returns the slope array (NaN for nodata)."""
    import numpy as np

    argv = (ctypes.c_char_p * (len(options) + 3))(b"-of", b"GTiff", *[o.encode() for o in options], None)
    opts = LIBGDAL.GDALDEMProcessingOptionsNew(argv, None)
    src = LIBGDAL.GDALOpen(str(src_path).encode(), 0)
    assert src, f"GDAL cannot open {src_path}"
    usage_error = ctypes.c_int(0)
    out = LIBGDAL.GDALDEMProcessing(str(dst_path).encode(), src, b"slope", None, opts, ctypes.byref(usage_error))
    assert out and not usage_error.value, "GDALDEMProcessing failed"
    LIBGDAL.GDALClose(out)
    LIBGDAL.GDALClose(src)
    LIBGDAL.GDALDEMProcessingOptionsFree(opts)
    with rasterio.open(dst_path) as ds:
        slope = ds.read(1).astype(np.float64)
        slope[slope == ds.nodata] = np.nan
    return slope
