"""Simulated RGB-D cameras: colour, depth and ADE20K segmentation rendered by vectorised ray casting.

Every pixel's ray is cast at once against the heightfield (marched in steps, then interpolated to the
crossing), the tents' wall boxes (slab test) and the people (vertical cylinders); the nearest hit gives
depth along the optical axis, the class id and a colour. No hit within range is sky: no depth return.
"""

from __future__ import annotations

import numpy as np

from lrm_nav.core.camera import R_BODY_OPTICAL, Intrinsics, Pose3
from lrm_nav.sim.hospital import ADE, PERSON_HEIGHT, PERSON_RADIUS, TENT_HEIGHT, World

# A colour per class (RGB), shaded by a little texture so images are not flat.
COLORS = {ADE["road"]: (150, 135, 115), ADE["path"]: (170, 165, 160), ADE["floor"]: (200, 200, 190),
          ADE["dirt track"]: (140, 120, 95), ADE["earth"]: (90, 70, 45), ADE["grass"]: (70, 140, 60),
          ADE["rock"]: (120, 120, 125), ADE["tent"]: (210, 215, 205), ADE["person"]: (240, 240, 250),
          ADE["sky"]: (150, 190, 230), ADE["wall"]: (180, 180, 170)}


def camera_pose(base_in_world: Pose3, mount: Pose3) -> Pose3:
    """The optical frame in the world for a camera mounted at ``mount`` on ``base_link``."""
    return base_in_world @ Pose3(mount.rotation @ R_BODY_OPTICAL, mount.translation)


def render(world: World, optical_in_world: Pose3, k: Intrinsics, t: float, max_range: float = 10.0,
           step: float = 0.2):
    """(depth m float32 NaN for no return, labels uint8 ADE20K ids, rgb uint8) seen at time ``t``."""
    v, u = np.mgrid[0 : k.height, 0 : k.width]
    rays = np.stack([(u - k.cx) / k.fx, (v - k.cy) / k.fy, np.ones(u.shape)], axis=-1).reshape(-1, 3)
    d = rays @ optical_in_world.rotation.T  # world direction; its optical-z component is 1, so t = depth
    o = optical_in_world.translation
    n = d.shape[0]
    best_t = np.full(n, np.inf)
    label = np.full(n, ADE["sky"], dtype=np.uint8)

    # Ground: sample every ray at every step at once (in blocks of rays, to bound memory), take the first
    # sample below the ground, and interpolate the crossing between it and the sample before.
    ts = np.arange(0.0, max_range + step, step)
    block = max(1, 400_000 // len(ts))
    for lo in range(0, n, block):
        db = d[lo : lo + block]
        px = o[0] + ts[None, :] * db[:, 0:1]
        py = o[1] + ts[None, :] * db[:, 1:2]
        gap = o[2] + ts[None, :] * db[:, 2:3] - world.height_at(px, py)
        below = gap <= 0.0
        below[:, 0] = False  # the camera itself is above the ground
        first = np.argmax(below, axis=1)
        hit = below[np.arange(len(db)), first]
        steps = first[hit]
        rows = np.flatnonzero(hit)
        before, after = gap[rows, steps - 1], gap[rows, steps]
        frac = before / np.maximum(before - after, 1e-9)
        best_t[lo + rows] = ts[steps - 1] + frac * step
    hit_ground = np.isfinite(best_t)
    if hit_ground.any():
        p = o + best_t[hit_ground, None] * d[hit_ground]
        label[hit_ground] = world.ground_class(p[:, 0], p[:, 1])

    # Tent walls: boxes standing on the (flat) ground under the tents.
    for x0, x1, y0, y1 in world.wall_boxes():
        lo = np.array([x0, y0, -0.5])
        hi = np.array([x1, y1, TENT_HEIGHT])
        with np.errstate(divide="ignore", invalid="ignore"):
            t1 = (lo - o) / d
            t2 = (hi - o) / d
        near = np.nanmax(np.minimum(t1, t2), axis=1)
        far = np.nanmin(np.maximum(t1, t2), axis=1)
        hit = (near <= far) & (near > 0) & (near < best_t)
        best_t[hit] = near[hit]
        label[hit] = ADE["tent"]

    # People: vertical cylinders on the ground.
    for px, py in world.people_at(t):
        ox, oy = o[0] - px, o[1] - py
        a = d[:, 0] ** 2 + d[:, 1] ** 2
        b = 2 * (ox * d[:, 0] + oy * d[:, 1])
        c = ox * ox + oy * oy - PERSON_RADIUS ** 2
        disc = b * b - 4 * a * c
        ok = (disc >= 0) & (a > 1e-12)
        th = np.full(n, np.inf)
        th[ok] = (-b[ok] - np.sqrt(disc[ok])) / (2 * a[ok])
        base = world.height_at(np.array([px]), np.array([py]))[0]
        z = o[2] + th * d[:, 2]
        hit = ok & (th > 0) & (th < best_t) & (z >= base) & (z <= base + PERSON_HEIGHT)
        best_t[hit] = th[hit]
        label[hit] = ADE["person"]

    found = np.isfinite(best_t) & (best_t <= max_range)
    label[~found] = ADE["sky"]
    depth = np.where(found, best_t, np.nan).astype(np.float32)
    rgb = np.zeros((n, 3), dtype=np.float32)
    for cls, color in COLORS.items():
        rgb[label == cls] = color
    hit_xy = o[:2] + np.where(found, best_t, 0.0)[:, None] * d[:, :2]
    texture = 0.85 + 0.15 * np.sin(7.0 * hit_xy[:, 0]) * np.cos(5.0 * hit_xy[:, 1])
    rgb[found] *= texture[found, None]
    shape = (k.height, k.width)
    return depth.reshape(shape), label.reshape(shape), np.clip(rgb, 0, 255).astype(np.uint8).reshape(shape + (3,))
