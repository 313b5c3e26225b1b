"""Procedural object textures (numpy) and a minimal PNG writer (zlib, no image library).

Patterns give a point tracker corners and blobs to follow: `label` (printed blocks and bars),
`leaves` (veined blobs), `speckle` (fine spots), `stripes` (curved bands with crumbs), `flowers`
(printed rosettes), `wood` (grain, for the table). `make_texture(spec, size)` returns an
(size, size, 3) uint8 RGB array; a spec is a dict with pattern, base, ink (RGB) and seed.
"""

from __future__ import annotations

import struct
import zlib

import numpy as np

from visgrasp_sim.fileio import atomic_write

PATTERNS = ("label", "leaves", "speckle", "stripes", "flowers", "wood")


def _blobs(rng, size, count, radius_range):
    mask = np.zeros((size, size))
    yy, xx = np.mgrid[0:size, 0:size]
    for _ in range(count):
        cx, cy = rng.uniform(0, size, 2)
        r = rng.uniform(*radius_range)
        # Periodic distance so the texture tiles.
        dx = np.minimum(np.abs(xx - cx), size - np.abs(xx - cx))
        dy = np.minimum(np.abs(yy - cy), size - np.abs(yy - cy))
        mask = np.maximum(mask, (dx**2 + dy**2 < r**2).astype(float))
    return mask


def make_texture(spec: dict, size: int = 128) -> np.ndarray:
    pattern = spec.get("pattern", "speckle")
    if pattern not in PATTERNS:
        raise ValueError(f"unknown texture pattern {pattern!r}; known: {PATTERNS}")
    rng = np.random.default_rng(int(spec.get("seed", 0)))
    base = np.array(spec.get("base", [200, 200, 200]), float)
    ink = np.array(spec.get("ink", [40, 40, 40]), float)
    yy, xx = np.mgrid[0:size, 0:size] / size
    if pattern == "label":
        amount = np.zeros((size, size))
        for _ in range(14):
            x0, y0 = rng.uniform(0, 1, 2)
            w, h = rng.uniform(0.05, 0.3), rng.uniform(0.03, 0.12)
            amount[((xx - x0) % 1 < w) & ((yy - y0) % 1 < h)] = rng.choice([1.0, 0.6])
        amount = np.maximum(amount, _blobs(rng, size, 10, (2, 6)))
    elif pattern == "leaves":
        veins = np.abs(np.sin(2 * np.pi * (3 * xx + 0.4 * np.sin(2 * np.pi * 2 * yy))))
        amount = 0.7 * (veins < 0.18) + _blobs(rng, size, 18, (3, 9)) * 0.8
    elif pattern == "speckle":
        amount = _blobs(rng, size, 110, (1.5, 4.5)) * 0.9  # dense enough for LK on every patch
    elif pattern == "stripes":
        bands = np.sin(2 * np.pi * (5 * xx + 0.6 * np.sin(2 * np.pi * yy)))
        amount = 0.8 * (bands > 0.4) + 0.6 * _blobs(rng, size, 25, (1, 3))
    elif pattern == "flowers":
        amount = np.zeros((size, size))
        for _ in range(9):
            cx, cy = rng.uniform(0, size, 2)
            r = rng.uniform(6, 12)
            dx = (np.mgrid[0:size, 0:size][1] - cx + size / 2) % size - size / 2
            dy = (np.mgrid[0:size, 0:size][0] - cy + size / 2) % size - size / 2
            ang, rad = np.arctan2(dy, dx), np.hypot(dx, dy)
            amount = np.maximum(amount, (rad < r * (0.6 + 0.4 * np.cos(5 * ang))).astype(float))
    else:  # wood
        rings = np.sin(2 * np.pi * (8 * yy + 0.3 * np.sin(2 * np.pi * 3 * xx)))
        amount = 0.5 + 0.5 * rings
    noise = rng.normal(0.0, 6.0, (size, size, 1))
    amount = np.clip(amount, 0, 1)[..., None]
    image = base * (1 - amount) + ink * amount + noise
    return np.clip(image, 0, 255).astype(np.uint8)


def write_png(path: str, image: np.ndarray) -> None:
    """Write an RGB (H, W, 3) or mono (H, W) uint8 image as PNG, atomically."""
    image = np.ascontiguousarray(image, dtype=np.uint8)
    if image.ndim == 2:
        color_type = 0
    elif image.ndim == 3 and image.shape[2] == 3:
        color_type = 2
    else:
        raise ValueError(f"write_png needs HxW or HxWx3 uint8, got shape {image.shape}")
    height, width = image.shape[:2]
    raw = b"".join(b"\x00" + image[row].tobytes() for row in range(height))

    def chunk(tag, data):
        body = tag + data
        return (
            struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body) & 0xFFFFFFFF)
        )

    header = struct.pack(">IIBBBBB", width, height, 8, color_type, 0, 0, 0)
    data = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 6))
        + chunk(b"IEND", b"")
    )
    atomic_write(path, data)
