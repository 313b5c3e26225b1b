"""Ground-truth geometry helpers (numpy only): camera model, projections, point-set measures.

* `PinholeCamera(width, height, fov_y_deg, near, far)`: intrinsics that match pybullet's OpenGL
  projection (square pixels, principal point at the image centre, pixel centres at integer
  coordinates: cx = (width - 1) / 2), `project(points_cam)` -> pixels (x = column, y = row),
  `view_matrix`/`projection_matrix` for pybullet, `depth_from_buffer(zbuffer)` -> metres.
* `procrustes_dissimilarity(G0, Gt, gamma)`: the paper's D_t (centre, Frobenius-normalise, best
  similarity transform, squared residual times gamma).
* `scaling_factor(G0, Gt)`: s_f = sqrt(sum_ij |g_i - g_j|^2) at t over the same at 0.
* Quaternions are (x, y, z, w) throughout, like ROS and pybullet.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


def quat_to_matrix(q) -> np.ndarray:
    x, y, z, w = q
    n = x * x + y * y + z * z + w * w
    if not math.isfinite(n) or n < 1e-12:
        raise ValueError(f"invalid quaternion {q}")
    s = 2.0 / n
    return np.array(
        [
            [1 - s * (y * y + z * z), s * (x * y - z * w), s * (x * z + y * w)],
            [s * (x * y + z * w), 1 - s * (x * x + z * z), s * (y * z - x * w)],
            [s * (x * z - y * w), s * (y * z + x * w), 1 - s * (x * x + y * y)],
        ]
    )


def matrix_to_quat(m) -> np.ndarray:
    m = np.asarray(m, float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 0.5 / math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) * s, (m[0, 2] - m[2, 0]) * s, (m[1, 0] - m[0, 1]) * s, 0.25 / s]
    else:
        i = int(np.argmax(np.diag(m)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + m[i, i] - m[j, j] - m[k, k])
        q = [0.0, 0.0, 0.0, (m[k, j] - m[j, k]) / s]
        q[i] = 0.25 * s
        q[j] = (m[j, i] + m[i, j]) / s
        q[k] = (m[k, i] + m[i, k]) / s
    q = np.array(q)
    return q / np.linalg.norm(q)


def pose_matrix(position, quat) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = quat_to_matrix(quat)
    t[:3, 3] = position
    return t


def to_frame(points_world, world_from_frame: np.ndarray) -> np.ndarray:
    """World points (N, 3) in the frame of a rigid pose world_from_frame (4x4)."""
    return (np.asarray(points_world, float) - world_from_frame[:3, 3]) @ world_from_frame[:3, :3]


@dataclass
class PinholeCamera:
    width: int = 320
    height: int = 240
    fov_y_deg: float = 58.0
    near: float = 0.01
    far: float = 1.5

    def __post_init__(self):
        if self.width < 8 or self.height < 8:
            raise ValueError("camera resolution too small")
        if not 1.0 < self.fov_y_deg < 170.0 or not 0 < self.near < self.far:
            raise ValueError("bad camera fov/near/far")

    @property
    def fy(self) -> float:
        return (self.height / 2.0) / math.tan(math.radians(self.fov_y_deg) / 2.0)

    @property
    def fx(self) -> float:
        return self.fy

    @property
    def cx(self) -> float:
        return (self.width - 1) / 2.0

    @property
    def cy(self) -> float:
        return (self.height - 1) / 2.0

    def K(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])

    def project(self, points_cam: np.ndarray):
        """Optical-frame points (N, 3) -> pixels (N, 2) and in-front-and-inside-image flags."""
        pts = np.asarray(points_cam, float).reshape(-1, 3)
        z = pts[:, 2]
        safe = np.where(z > 1e-6, z, 1e-6)
        u = self.fx * pts[:, 0] / safe + self.cx
        v = self.fy * pts[:, 1] / safe + self.cy
        inside = (
            (z > self.near)
            & (u >= -0.5)
            & (u <= self.width - 0.5)
            & (v >= -0.5)
            & (v <= self.height - 0.5)
        )
        return np.column_stack([u, v]), inside

    def projection_matrix(self, window=None):
        """Column-major OpenGL projection as pybullet's computeProjectionMatrixFOV builds it.

        window (u0, v0, w, h): the projection of that pixel rectangle of this image alone, so
        that a w x h render shows exactly those pixels (an off-centre frustum)."""
        aspect = self.width / self.height
        f = 1.0 / math.tan(math.radians(self.fov_y_deg) / 2.0)
        n, fa = self.near, self.far
        sx = sy = 1.0
        ox = oy = 0.0
        if window is not None:
            if len(window) != 4 or not all(
                isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in window
            ):
                raise ValueError(f"render window must be 4 integers, got {window}")
            u0, v0, w, h = window
            if not (0 <= u0 and 0 <= v0 and w >= 1 and h >= 1):
                raise ValueError(f"bad render window {window}")
            if u0 + w > self.width or v0 + h > self.height:
                raise ValueError(f"render window {window} leaves the image")
            # NDC of the window from NDC of the image (y up, image rows run down).
            sx, sy = self.width / w, self.height / h
            ox, oy = (self.width - w - 2.0 * u0) / w, (h - self.height + 2.0 * v0) / h
        return [
            sx * f / aspect,
            0,
            0,
            0,
            0,
            sy * f,
            0,
            0,
            -ox,
            -oy,
            (n + fa) / (n - fa),
            -1,
            0,
            0,
            2 * n * fa / (n - fa),
            0,
        ]

    @staticmethod
    def view_matrix(world_from_optical: np.ndarray):
        """Column-major OpenGL view matrix for an optical frame (z forward, y down) pose."""
        gl_from_optical = np.diag([1.0, -1.0, -1.0, 1.0])  # OpenGL camera: y up, looks along -z
        view = gl_from_optical @ np.linalg.inv(world_from_optical)
        return view.T.reshape(-1).tolist()

    def depth_from_buffer(self, zbuffer: np.ndarray) -> np.ndarray:
        n, f = self.near, self.far
        return f * n / (f - (f - n) * np.asarray(zbuffer, float))


def _normalise(points: np.ndarray) -> np.ndarray:
    centred = points - points.mean(axis=0)
    norm = np.linalg.norm(centred)
    if norm < 1e-12:
        raise ValueError("degenerate point set (all points coincide)")
    return centred / norm


def procrustes_dissimilarity(initial: np.ndarray, current: np.ndarray, gamma: float = 1e4):
    """D = gamma * sum |G0n_i - s R Gtn_i|^2 after centring and Frobenius normalisation."""
    g0, gt = np.asarray(initial, float), np.asarray(current, float)
    if g0.shape != gt.shape or g0.ndim != 2 or len(g0) < 3:
        raise ValueError(f"need two equal (N>=3, d) point sets, got {g0.shape} and {gt.shape}")
    if not (np.all(np.isfinite(g0)) and np.all(np.isfinite(gt))):
        raise ValueError("non-finite points")
    a, b = _normalise(g0), _normalise(gt)
    u, s, vt = np.linalg.svd(a.T @ b)
    rotation = u @ vt
    residual = a - s.sum() * (rotation @ b.T).T
    return float(gamma * np.sum(residual**2))


def scaling_factor(initial: np.ndarray, current: np.ndarray) -> float:
    g0, gt = np.asarray(initial, float), np.asarray(current, float)
    if g0.shape != gt.shape or len(g0) < 2:
        raise ValueError("need two equal point sets with >= 2 points")

    def spread(g):
        diff = g[:, None, :] - g[None, :, :]
        return math.sqrt(float(np.sum(diff**2)))

    base = spread(g0)
    if base < 1e-12:
        raise ValueError("degenerate initial point set")
    return spread(gt) / base
