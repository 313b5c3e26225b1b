"""Wrist-camera frames composed from layers that TinyRenderer draws apart.

TinyRenderer's cost grows with the pixels it covers and the triangles it sets up, visible or
not. Two facts make most of a frame reusable:

- The camera is fixed to the hand. The hand and fingers therefore look the same in every frame
  until a finger moves or the hand turns (TinyRenderer's light is fixed in the world; there are
  no shadows). A held object, or one the hand waits above, does not move in the image either.
  `KeptLayer` keeps a layer's last drawing and says when its state has changed.
- The object covers a part of the image. It is drawn alone in its pixel rectangle
  (`window_around` its projected vertices, an off-centre projection) and composited by depth.

One TinyRenderer pass and these layers composited by depth agree, because nothing is
transparent and nothing casts shadows, up to a kept layer's tolerance and depth ties where a
finger touches the object; the table is ray-cast beneath both (`backdrop.TableBackdrop`).
"""

from __future__ import annotations

import math

import numpy as np


def window_around(pixels, in_front, width, height, margin=3):
    """Pixel rectangle (u0, v0, w, h) that holds the projected points plus a margin, clipped
    to the image; the whole image when a point is not in front of the camera (its projection
    says nothing); None when the rectangle misses the image."""
    pixels = np.asarray(pixels, float).reshape(-1, 2)
    if len(pixels) == 0:
        return None
    if not np.all(in_front) or not np.all(np.isfinite(pixels)):
        return (0, 0, width, height)
    lo = np.floor(pixels.min(axis=0) + 0.5).astype(int) - margin
    hi = np.floor(pixels.max(axis=0) + 0.5).astype(int) + margin + 1
    u0, v0 = max(int(lo[0]), 0), max(int(lo[1]), 0)
    u1, v1 = min(int(hi[0]), width), min(int(hi[1]), height)
    if u1 <= u0 or v1 <= v0:
        return None
    return (u0, v0, u1 - u0, v1 - v0)


def composite(rgb, zbuffer, layer_rgb, layer_zbuffer, window):
    """Draw a layer rendered in `window` over the frame where it is nearer (in place). Returns
    the (h, w) mask of the window's pixels the layer won."""
    u0, v0, w, h = window
    if layer_rgb.shape[:2] != (h, w) or layer_zbuffer.shape != (h, w):
        raise ValueError(f"layer {layer_rgb.shape[:2]} does not match window {window}")
    frame_rgb = rgb[v0 : v0 + h, u0 : u0 + w]
    frame_z = zbuffer[v0 : v0 + h, u0 : u0 + w]
    nearer = layer_zbuffer < frame_z
    np.copyto(frame_rgb, layer_rgb, where=nearer[..., None])
    np.minimum(frame_z, layer_zbuffer, out=frame_z)
    return nearer


class KeptLayer:
    """A layer's last drawing, kept while the state it was drawn in holds within tolerances.

    The state is a dict of named arrays (for example finger joints, or object vertices in the
    camera frame); each name has a tolerance on the largest absolute change. `settled` says
    whether the state held still since the last time it was asked (the world asks on frames
    the kept drawing does not match), when a new drawing is worth keeping.
    """

    def __init__(self, tolerances: dict):
        for name, value in tolerances.items():
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"render tolerance {name} must be finite and >= 0, got {value}")
        self.tolerances = {name: float(value) for name, value in tolerances.items()}
        self.draws = 0
        self.clear()

    def _snapshot(self, state):
        if set(state) != set(self.tolerances):
            raise ValueError(f"layer state needs {sorted(self.tolerances)}, got {sorted(state)}")
        return {name: np.array(value, float) for name, value in state.items()}

    def _close(self, kept, state) -> bool:
        if kept is None:
            return False
        for name, tolerance in self.tolerances.items():
            now = np.asarray(state[name], float)
            if now.shape != kept[name].shape or np.max(np.abs(now - kept[name])) > tolerance:
                return False
        return True

    def current(self, state) -> bool:
        """Whether the kept drawing shows this state."""
        return self._drawing is not None and self._close(self._state, state)

    def settled(self, state) -> bool:
        """Whether this state matches the one seen when last asked (remembers this one)."""
        same = self._close(self._seen, state)
        self._seen = self._snapshot(state)
        return same

    def store(self, state, drawing):
        self._state = self._snapshot(state)
        self._drawing = drawing
        self.draws += 1

    @property
    def drawing(self):
        if self._drawing is None:
            raise RuntimeError("nothing drawn in this layer yet")
        return self._drawing

    def clear(self):
        self._state = self._drawing = self._seen = None
