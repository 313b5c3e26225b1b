"""The table top drawn from the camera rays, beneath what TinyRenderer draws.

TinyRenderer fills every pixel of a triangle's bounding box, and the table quad covers most of
the wrist image, so the table was the largest single cost of a frame. It is a flat textured
rectangle: at a pixel that nothing else covers, its colour and depth follow from the camera ray
alone (the texture through a homography, the depth from the ray's slope). The world renders
everything else with TinyRenderer and fills the empty pixels here.

Texture lookup matches the quad that `World` writes (box-projected UVs, `tile` metres per
texture, v up, nearest texel). TinyRenderer's lighting of a horizontal plane is a per-channel
gain (measured 0.93 and the same from every view); `fit_gain` measures it from one TinyRenderer
frame of the table.
"""

from __future__ import annotations

import cv2
import numpy as np

# TinyRenderer clears the depth buffer to 1; anything drawn lies below.
EMPTY_DEPTH_BUFFER = 1.0 - 1e-6


class TableBackdrop:
    def __init__(self, texture, center_xy, half_xy, top_z, tile, camera):
        texture = np.asarray(texture)
        if texture.ndim != 3 or texture.shape[2] != 3:
            raise ValueError(f"table texture must be (H, W, 3), got {texture.shape}")
        if not (np.all(np.asarray(half_xy) > 0) and tile >= 2 * max(half_xy[:2])):
            raise ValueError("table half extents must be positive and the texture tile cover them")
        self._texture = texture.astype(np.float64)
        self.center_xy = np.asarray(center_xy, float)[:2]
        self.half_xy = np.asarray(half_xy, float)[:2]
        self.top_z = float(top_z)
        self.tile = float(tile)
        self.gain = np.ones(3)
        self._shaded = self._shade()
        self._ray_from_pixel = np.linalg.inv(camera.K())
        self._cols = np.arange(camera.width, dtype=float)[None, :]
        self._rows = np.arange(camera.height, dtype=float)[:, None]
        self._size = (camera.width, camera.height)

    def _shade(self):
        """RGBA texture with TinyRenderer's gain; alpha 255 marks texels on the table (the
        texture spans the longer side; the warp's border is 0)."""
        rgb = np.clip(np.rint(self._texture * self.gain), 0, 255).astype(np.uint8)
        tex_h, tex_w = rgb.shape[:2]
        x = ((np.arange(tex_w) + 0.5) / tex_w - 0.5) * self.tile
        y = (0.5 - (np.arange(tex_h) + 0.5) / tex_h) * self.tile
        on_table = (np.abs(y)[:, None] <= self.half_xy[1]) & (np.abs(x)[None, :] <= self.half_xy[0])
        alpha = np.where(on_table, 255, 0).astype(np.uint8)[..., None]
        return np.ascontiguousarray(np.concatenate([rgb, alpha], axis=2))

    def _texel_from_pixel(self, world_from_optical):
        """Homography from image pixels to texels of the table plane, and each pixel's depth of
        the plane along the optical axis (non-positive or non-finite: the ray misses it)."""
        rotation, origin = world_from_optical[:3, :3], world_from_optical[:3, 3]
        height = self.top_z - origin[2]
        offset = origin[:2] - self.center_xy
        # Table-plane point (x, y, 1) ~ [h dx + ox dz, h dy + oy dz, dz] for the world ray d.
        plane_from_ray = np.array(
            [[height, 0.0, offset[0]], [0.0, height, offset[1]], [0.0, 0.0, 1.0]]
        )
        tex_h, tex_w = self._texture.shape[:2]
        # Nearest texel of u = x / tile + 0.5 (v up: rows run against y), as TinyRenderer samples.
        texel_from_plane = np.array(
            [
                [tex_w / self.tile, 0.0, tex_w / 2.0 - 0.5],
                [0.0, -tex_h / self.tile, tex_h / 2.0 - 0.5],
                [0.0, 0.0, 1.0],
            ]
        )
        world_ray_from_pixel = rotation @ self._ray_from_pixel
        homography = texel_from_plane @ plane_from_ray @ world_ray_from_pixel
        ray_z = world_ray_from_pixel[2]
        ray_z = ray_z[0] * self._cols + ray_z[1] * self._rows + ray_z[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            return homography, height / ray_z

    def fill(self, rgb, depth, zbuffer, world_from_optical):
        """Draw the table into the pixels TinyRenderer left empty (rgb and depth in place)."""
        homography, table_depth = self._texel_from_pixel(world_from_optical)
        table = cv2.warpPerspective(
            self._shaded,
            homography,
            self._size,
            flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(0, 0, 0, 0),
        )
        # In front of the camera (the homography also maps rays that point away from the plane).
        draw = (zbuffer >= EMPTY_DEPTH_BUFFER) & (table[..., 3] > 0) & (table_depth > 0)
        cv2.copyTo(cv2.cvtColor(table, cv2.COLOR_RGBA2RGB), draw.view(np.uint8), rgb)  # in place
        np.copyto(depth, table_depth, where=draw)

    def fit_gain(self, rendered_rgb, table_mask, world_from_optical):
        """Per-channel gain of TinyRenderer's table pixels over the texture (least squares)."""
        homography, table_depth = self._texel_from_pixel(world_from_optical)
        texels = cv2.warpPerspective(
            self._texture.astype(np.float32),
            homography,
            self._size,
            flags=cv2.INTER_NEAREST | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=(-1, -1, -1),
        )
        seen = table_mask & (texels[..., 0] >= 0) & (table_depth > 0)
        if seen.sum() < 100:
            raise ValueError(f"table calibration view shows only {int(seen.sum())} table pixels")
        colour = texels[seen].astype(np.float64)
        shown = rendered_rgb[seen].astype(np.float64)
        self.gain = (shown * colour).sum(0) / np.maximum((colour * colour).sum(0), 1e-9)
        self._shaded = self._shade()
        return self.gain
