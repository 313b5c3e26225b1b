"""Poses, Cartesian interpolation and camera back-projection (numpy only, ROS-free)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


def _as_vector(values, size: int, name: str) -> np.ndarray:
    array = np.asarray(values, dtype=float).reshape(-1)
    if array.size != size:
        raise ValueError(f"{name} needs {size} values, got {array.size}")
    if not np.all(np.isfinite(array)):
        raise ValueError(f"{name} has non-finite values: {array.tolist()}")
    return array


def normalize_quaternion(q) -> np.ndarray:
    """Unit quaternion (x, y, z, w); raises on a zero or non-finite quaternion."""
    q = _as_vector(q, 4, "quaternion")
    norm = float(np.linalg.norm(q))
    if norm < 1e-9:
        raise ValueError("zero quaternion")
    return q / norm


def quaternion_to_matrix(q) -> np.ndarray:
    x, y, z, w = normalize_quaternion(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def matrix_to_quaternion(rotation: np.ndarray) -> np.ndarray:
    m = np.asarray(rotation, dtype=float)
    trace = m[0, 0] + m[1, 1] + m[2, 2]
    if trace > 0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2])
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = 2.0 * math.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2])
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1])
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    return normalize_quaternion(q)


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF convention: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def yaw_of(orientation) -> float:
    """Heading of a frame's x axis about the world z axis [rad]."""
    rotation = quaternion_to_matrix(orientation)
    return math.atan2(rotation[1, 0], rotation[0, 0])


def finger_axis_on_table(hand_orientation) -> np.ndarray:
    """Unit world xy direction of the Franka Hand's finger axis (the hand's y axis)."""
    axis = quaternion_to_matrix(hand_orientation)[:2, 1]
    norm = float(np.linalg.norm(axis))
    if norm < 1e-6:
        raise ValueError("the finger axis is vertical: no closing direction on the table")
    return axis / norm


def away_from_camera_side(point_xy, hand_xy, camera_xy, fingers, distance: float) -> np.ndarray:
    """point_xy moved distance along the pads (the table direction across the finger axis)
    away from the side of the hand the camera is on; unchanged where the camera sits on the
    finger axis (no side)."""
    pads = np.array([-fingers[1], fingers[0]], float)
    side = float(np.dot(np.asarray(camera_xy, float) - np.asarray(hand_xy, float), pads))
    moved = np.asarray(point_xy, float).copy()
    if abs(side) > 1e-6:
        moved -= distance * math.copysign(1.0, side) * pads
    return moved


def turned_about_vertical(orientation, yaw: float) -> np.ndarray:
    """The orientation rotated by yaw [rad] about the world z axis."""
    turn = rpy_to_matrix(0.0, 0.0, yaw)
    return matrix_to_quaternion(turn @ quaternion_to_matrix(orientation))


def slerp(q0, q1, fraction: float) -> np.ndarray:
    q0 = normalize_quaternion(q0)
    q1 = normalize_quaternion(q1)
    dot = float(np.dot(q0, q1))
    if dot < 0.0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        return normalize_quaternion(q0 + fraction * (q1 - q0))
    theta = math.acos(min(1.0, dot))
    return (math.sin((1 - fraction) * theta) * q0 + math.sin(fraction * theta) * q1) / math.sin(
        theta
    )


@dataclass
class Pose:
    """Pose of a frame in the world: position [m] and quaternion (x, y, z, w)."""

    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    orientation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        self.position = _as_vector(self.position, 3, "position")
        self.orientation = normalize_quaternion(self.orientation)

    @classmethod
    def from_dict(cls, data: dict, default_orientation=None) -> Pose:
        if not isinstance(data, dict) or "position" not in data:
            raise ValueError(f"pose needs a 'position' entry, got {data!r}")
        orientation = data.get("orientation", default_orientation)
        if orientation is None:
            orientation = [0.0, 0.0, 0.0, 1.0]
        return cls(data["position"], orientation)

    def matrix(self) -> np.ndarray:
        transform = np.eye(4)
        transform[:3, :3] = quaternion_to_matrix(self.orientation)
        transform[:3, 3] = self.position
        return transform

    @classmethod
    def from_matrix(cls, transform: np.ndarray) -> Pose:
        return cls(transform[:3, 3], matrix_to_quaternion(transform[:3, :3]))

    def translated(self, dx: float = 0.0, dy: float = 0.0, dz: float = 0.0) -> Pose:
        return Pose(self.position + np.array([dx, dy, dz]), self.orientation.copy())

    def with_orientation(self, orientation) -> Pose:
        return Pose(self.position.copy(), orientation)

    def distance_to(self, other: Pose) -> float:
        return float(np.linalg.norm(self.position - other.position))

    def angle_to(self, other: Pose) -> float:
        dot = abs(float(np.dot(self.orientation, other.orientation)))
        return 2.0 * math.acos(min(1.0, dot))


def interpolate(start: Pose, goal: Pose, fraction: float) -> Pose:
    fraction = min(1.0, max(0.0, fraction))
    position = start.position + fraction * (goal.position - start.position)
    return Pose(position, slerp(start.orientation, goal.orientation, fraction))


def hand_pose_for_tcp(tcp_position, orientation, tcp_offset: float) -> Pose:
    """Hand pose whose grasp point (tcp_offset along the hand z axis) is at tcp_position."""
    rotation = Pose([0, 0, 0], orientation).matrix()[:3, :3]
    return Pose(np.asarray(tcp_position, float) - rotation @ [0.0, 0.0, tcp_offset], orientation)


def tcp_of_hand(hand: Pose, tcp_offset: float) -> np.ndarray:
    """Grasp-point position of a hand pose (the inverse of hand_pose_for_tcp)."""
    return hand.position + hand.matrix()[:3, :3] @ [0.0, 0.0, tcp_offset]


def straight_line(
    start: Pose, goal: Pose, speed: float, rate_hz: float, acceleration: float = math.inf
) -> list[Pose]:
    """Waypoints from start (excluded) to goal (included), sampled at rate_hz, with a trapezoidal
    speed profile: from rest up to `speed` [m/s] at `acceleration` [m/s^2], and back to rest at
    the goal (a triangle where the line is too short to reach `speed`; inf = constant speed)."""
    if not (speed > 0 and math.isfinite(speed)):
        raise ValueError(f"speed must be positive, got {speed}")
    if not (rate_hz > 0 and math.isfinite(rate_hz)):
        raise ValueError(f"rate must be positive, got {rate_hz}")
    if not acceleration > 0:  # also NaN
        raise ValueError(f"acceleration must be positive, got {acceleration}")
    # Rotation is paced as if 1 rad took as long as 0.1 m.
    length = max(start.distance_to(goal), 0.1 * start.angle_to(goal))
    if length <= 0:
        return [interpolate(start, goal, 1.0)]
    peak = min(speed, math.sqrt(acceleration * length))
    ramp_time = peak / acceleration  # 0 for an infinite acceleration
    ramp_length = 0.5 * peak * ramp_time
    cruise_time = (length - 2.0 * ramp_length) / peak
    duration = 2.0 * ramp_time + cruise_time
    steps = max(1, int(math.ceil(duration * rate_hz - 1e-9)))

    def travelled(t: float) -> float:
        if t >= duration:
            return length
        if t < ramp_time:
            return 0.5 * acceleration * t * t
        if t <= ramp_time + cruise_time:
            return ramp_length + peak * (t - ramp_time)
        remaining = duration - t
        return length - 0.5 * acceleration * remaining * remaining

    fractions = [travelled(duration * (i + 1) / steps) / length for i in range(steps)]
    return [interpolate(start, goal, fraction) for fraction in fractions]


def pixel_ray(pixel_xy, camera_matrix: np.ndarray, camera_in_world: np.ndarray):
    """World viewing ray (origin, unit direction) of a pixel.

    camera_matrix is the 3x3 K of an optical frame (z forward, x right, y down); camera_in_world
    is the 4x4 world <- optical frame transform.
    """
    u, v = _as_vector(pixel_xy, 2, "pixel")
    k = np.asarray(camera_matrix, dtype=float)
    if k.shape != (3, 3) or abs(k[0, 0]) < 1e-9 or abs(k[1, 1]) < 1e-9:
        raise ValueError("camera matrix must be 3x3 with non-zero focal lengths")
    transform = np.asarray(camera_in_world, dtype=float)
    if transform.shape != (4, 4) or not np.all(np.isfinite(transform)):
        raise ValueError("camera pose must be a finite 4x4 transform")
    direction_cam = np.array([(u - k[0, 2]) / k[0, 0], (v - k[1, 2]) / k[1, 1], 1.0])
    direction = transform[:3, :3] @ direction_cam
    return transform[:3, 3].copy(), direction / np.linalg.norm(direction)


def triangulate_rays(origin_a, direction_a, origin_b, direction_b, min_angle: float):
    """Midpoint of the closest points of two viewing rays (unit directions).

    None when the rays meet at less than min_angle [rad] (no depth from so little parallax) or
    the point lies behind either camera.
    """
    origin_a, origin_b = np.asarray(origin_a, float), np.asarray(origin_b, float)
    direction_a, direction_b = np.asarray(direction_a, float), np.asarray(direction_b, float)
    cosine = float(np.clip(direction_a @ direction_b, -1.0, 1.0))
    if math.acos(abs(cosine)) < min_angle:
        return None
    # Closest points origin_a + s * direction_a and origin_b + t * direction_b.
    offset = origin_b - origin_a
    denominator = 1.0 - cosine * cosine
    s = (offset @ direction_a - cosine * (offset @ direction_b)) / denominator
    t = (cosine * (offset @ direction_a) - offset @ direction_b) / denominator
    if s <= 0 or t <= 0:
        return None
    return 0.5 * (origin_a + s * direction_a + origin_b + t * direction_b)


def locate_from_two_views(first, second, min_parallax: float, z_range: tuple[float, float]):
    """Object point from the same tracked points in two views.

    first, second: (pixels (N, 2), visible (N,), camera_matrix, camera_in_world). Each point
    seen in both is triangulated and kept when z_range[0] < z < z_range[1]. Returns (centre,
    kept points (M, 3)); centre is the middle of their extent in x and y (the points sit near
    the object's outline with boundary-weighted assignment, so this is nearer its axis than
    their median) and their median z; None when no point is kept.
    """
    (pixels_a, visible_a, k_a, camera_a), (pixels_b, visible_b, k_b, camera_b) = first, second
    points = []
    for index in np.flatnonzero(np.asarray(visible_a) & np.asarray(visible_b)):
        rays = pixel_ray(pixels_a[index], k_a, camera_a) + pixel_ray(pixels_b[index], k_b, camera_b)
        point = triangulate_rays(*rays, min_parallax)
        if point is not None and z_range[0] < point[2] < z_range[1]:
            points.append(point)
    points = np.array(points).reshape(-1, 3)
    if len(points) == 0:
        return None, points
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    centre[2] = np.median(points[:, 2])
    return centre, points
