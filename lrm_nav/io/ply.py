"""PLY point clouds (as RTAB-Map exports its map): read ascii and binary, write binary, x/y/z only."""

from __future__ import annotations

from pathlib import Path

import numpy as np

_TYPES = {
    "char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2", "int16": "i2",
    "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4", "uint": "u4", "uint32": "u4",
    "float": "f4", "float32": "f4", "double": "f8", "float64": "f8",
}


class PlyError(RuntimeError):
    """A PLY file that cannot be read; the text says why."""


def read_ply_points(path) -> np.ndarray:
    """The vertices' (x, y, z) of a PLY file as float64 (n, 3); non-finite points are dropped."""
    path = Path(path)
    if not path.is_file():
        raise PlyError(f"PLY file not found: {path}")
    data = path.read_bytes()
    if not data.startswith(b"ply"):
        raise PlyError(f"{path} is not a PLY file (no 'ply' magic)")
    end = data.find(b"end_header")
    if end < 0:
        raise PlyError(f"{path}: PLY header has no end_header")
    body_start = data.index(b"\n", end) + 1
    header = data[:end].decode("ascii", errors="replace").splitlines()
    fmt, elements = None, []
    for line in header:
        words = line.split()
        if not words:
            continue
        if words[0] == "format":
            fmt = words[1]
        elif words[0] == "element":
            elements.append((words[1], int(words[2]), []))
        elif words[0] == "property":
            if not elements:
                raise PlyError(f"{path}: property before any element")
            if words[1] == "list":
                elements[-1][2].append((words[-1], "list", words[2], words[3]))
            else:
                if words[1] not in _TYPES:
                    raise PlyError(f"{path}: unknown property type '{words[1]}'")
                elements[-1][2].append((words[2], words[1]))
    if fmt not in ("ascii", "binary_little_endian", "binary_big_endian"):
        raise PlyError(f"{path}: unsupported PLY format {fmt!r}")
    offset_bytes, offset_lines = body_start, 0
    for name, count, props in elements:
        has_list = any(len(p) == 4 for p in props)
        if name == "vertex":
            if has_list:
                raise PlyError(f"{path}: list properties on vertices are not supported")
            names = [p[0] for p in props]
            if not {"x", "y", "z"} <= set(names):
                raise PlyError(f"{path}: vertices have no x, y, z properties")
            if fmt == "ascii":
                lines = data[body_start:].decode("ascii", errors="replace").splitlines()
                rows = lines[offset_lines : offset_lines + count]
                if len(rows) < count:
                    raise PlyError(f"{path}: expected {count} vertices, found {len(rows)} (truncated?)")
                table = np.array([r.split()[: len(names)] for r in rows], dtype=np.float64).reshape(-1, len(names))
                xyz = table[:, [names.index("x"), names.index("y"), names.index("z")]]
            else:
                order = "<" if fmt == "binary_little_endian" else ">"
                dtype = np.dtype([(p[0], order + _TYPES[p[1]]) for p in props])
                if len(data) - offset_bytes < count * dtype.itemsize:
                    raise PlyError(f"{path}: expected {count} vertices, the file is truncated")
                table = np.frombuffer(data, dtype=dtype, count=count, offset=offset_bytes)
                xyz = np.stack([table["x"], table["y"], table["z"]], axis=1).astype(np.float64)
            return xyz[np.isfinite(xyz).all(axis=1)]
        if has_list:
            raise PlyError(f"{path}: element '{name}' with list properties comes before the vertices")
        if fmt == "ascii":
            offset_lines += count
        else:
            offset_bytes += count * sum(np.dtype(_TYPES[p[1]]).itemsize for p in props)
    raise PlyError(f"{path}: no vertex element")


def write_ply_points(path, points: np.ndarray, binary: bool = True) -> Path:
    """Write (n, 3) points as a PLY of float x, y, z vertices (binary little-endian or ascii)."""
    path = Path(path)
    points = np.asarray(points, dtype=np.float32).reshape(-1, 3)
    fmt = "binary_little_endian" if binary else "ascii"
    header = (f"ply\nformat {fmt} 1.0\ncomment written by lrm_nav\nelement vertex {len(points)}\n"
              "property float x\nproperty float y\nproperty float z\nend_header\n").encode("ascii")
    if binary:
        body = points.astype("<f4").tobytes()
    else:
        body = "".join(f"{x:.6f} {y:.6f} {z:.6f}\n" for x, y, z in points).encode("ascii")
    path.write_bytes(header + body)
    return path
