"""Poses, interpolation, back-projection and URDF forward kinematics."""

import math
import os
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python"))

from visgrasp_task.geometry import (  # noqa: E402
    Pose,
    away_from_camera_side,
    finger_axis_on_table,
    matrix_to_quaternion,
    pixel_ray,
    quaternion_to_matrix,
    straight_line,
    triangulate_rays,
    turned_about_vertical,
    yaw_of,
)
from visgrasp_task.kinematics import KinematicsError, UrdfTree  # noqa: E402

URDF = """<robot name="carriage">
  <link name="world"/><link name="x"/><link name="y"/><link name="panda_hand"/>
  <link name="camera_link"/><link name="camera_optical_frame"/><link name="finger"/>
  <joint name="jx" type="prismatic"><parent link="world"/><child link="x"/>
    <axis xyz="1 0 0"/><limit lower="-1" upper="1"/></joint>
  <joint name="jz" type="prismatic"><parent link="x"/><child link="y"/>
    <origin xyz="0 0 0.5"/><axis xyz="0 0 1"/></joint>
  <joint name="jyaw" type="revolute"><parent link="y"/><child link="panda_hand"/>
    <origin rpy="3.141592653589793 0 0"/><axis xyz="0 0 1"/></joint>
  <joint name="cam" type="fixed"><parent link="panda_hand"/><child link="camera_link"/>
    <origin xyz="0.05 0 0.02"/></joint>
  <joint name="opt" type="fixed"><parent link="camera_link"/><child link="camera_optical_frame"/>
    <origin rpy="0 0 1.5707963267948966"/></joint>
  <joint name="f2" type="prismatic"><parent link="panda_hand"/><child link="finger"/>
    <axis xyz="0 1 0"/><mimic joint="jx" multiplier="2"/></joint>
</robot>"""


def test_quaternion_roundtrip():
    q = np.array([0.1, -0.4, 0.3, 0.8])
    q /= np.linalg.norm(q)
    back = matrix_to_quaternion(quaternion_to_matrix(q))
    assert abs(abs(np.dot(q, back)) - 1) < 1e-9


def test_pose_rejects_nan_and_zero_quaternion():
    with pytest.raises(ValueError):
        Pose([0, float("nan"), 0])
    with pytest.raises(ValueError):
        Pose([0, 0, 0], [0, 0, 0, 0])


def test_straight_line_speed_and_end():
    start, goal = Pose([0, 0, 0]), Pose([0, 0, 0.1])
    points = straight_line(start, goal, speed=0.05, rate_hz=50)
    assert len(points) == 100
    assert np.allclose(points[-1].position, goal.position)
    steps = np.diff([p.position[2] for p in points])
    assert np.allclose(steps, 0.001)
    with pytest.raises(ValueError):
        straight_line(start, goal, speed=0.0, rate_hz=50)


def speeds_along(points, start, rate_hz):
    positions = np.array([start.position] + [p.position for p in points])
    return np.linalg.norm(np.diff(positions, axis=0), axis=1) * rate_hz


def test_straight_line_starts_and_ends_at_rest_within_its_acceleration():
    start, goal = Pose([0, 0, 0]), Pose([0, 0.12, 0])
    points = straight_line(start, goal, speed=0.1, rate_hz=50, acceleration=0.25)
    assert np.allclose(points[-1].position, goal.position)
    speeds = speeds_along(points, start, 50)
    assert speeds.max() == pytest.approx(0.1)
    # 0.4 s up to speed and 0.4 s down: 1.2 s at 0.1 m/s plus 0.4 s.
    assert len(points) == 80
    changes = np.abs(np.diff(np.concatenate([[0.0], speeds, [0.0]]))) * 50
    assert changes.max() <= 0.25 + 1e-9
    assert speeds[0] < 0.01 and speeds[-1] < 0.01
    # Constant speed (the old profile) jumps to 0.1 m/s in one 20 ms step: 5 m/s^2.
    flat = speeds_along(straight_line(start, goal, 0.1, 50), start, 50)
    assert flat[0] == pytest.approx(0.1) and len(flat) == 60


def test_short_straight_line_is_a_triangle_below_its_speed():
    start, goal = Pose([0, 0, 0]), Pose([0.01, 0, 0])
    points = straight_line(start, goal, speed=0.1, rate_hz=50, acceleration=0.25)
    assert np.allclose(points[-1].position, goal.position)
    assert speeds_along(points, start, 50).max() <= np.sqrt(0.25 * 0.01) + 1e-9
    assert len(straight_line(start, start, 0.1, 50, 0.25)) == 1  # already there


@pytest.mark.parametrize("acceleration", [0.0, -1.0, float("nan")])
def test_straight_line_rejects_bad_acceleration(acceleration):
    with pytest.raises(ValueError, match="acceleration"):
        straight_line(Pose([0, 0, 0]), Pose([0, 0, 0.1]), 0.05, 50, acceleration)


def looking_down_from(position):
    camera = np.eye(4)
    camera[:3, :3] = quaternion_to_matrix([1, 0, 0, 0])  # optical z pointing down
    camera[:3, 3] = position
    return camera


K = np.array([[500.0, 0, 320], [0, 500, 240], [0, 0, 1]])


def project(point, camera):
    local = np.linalg.inv(camera) @ np.append(point, 1.0)
    return (K @ local[:3])[:2] / local[2]


def test_pixel_ray_points_through_the_pixel():
    origin, direction = pixel_ray([320 + 50, 240], K, looking_down_from([0.5, 0.0, 0.5]))
    assert np.allclose(origin, [0.5, 0.0, 0.5])
    assert np.linalg.norm(direction) == pytest.approx(1.0)
    assert np.allclose(direction / -direction[2], [0.1, 0.0, -1.0])  # 50 px / f = 0.1
    with pytest.raises(ValueError, match="focal"):
        pixel_ray([0, 0], np.zeros((3, 3)), np.eye(4))
    with pytest.raises(ValueError, match="pixel"):
        pixel_ray([np.nan, 0], K, np.eye(4))
    with pytest.raises(ValueError, match="4x4"):
        pixel_ray([0, 0], K, np.full((4, 4), np.nan))


def test_triangulation_recovers_a_point_seen_from_two_poses():
    point = np.array([0.52, -0.01, 0.15])
    cameras = [looking_down_from([0.5, 0.0, 0.4]), looking_down_from([0.54, 0.0, 0.4])]
    rays = [pixel_ray(project(point, camera), K, camera) for camera in cameras]
    assert np.allclose(triangulate_rays(*rays[0], *rays[1], min_angle=0.02), point)
    # One pixel of tracking error moves it by millimetres, not centimetres, at this baseline.
    noisy = pixel_ray(project(point, cameras[1]) + [1.0, 0.0], K, cameras[1])
    error = triangulate_rays(*rays[0], *noisy, min_angle=0.02) - point
    assert np.linalg.norm(error[:2]) < 0.002 and abs(error[2]) < 0.015


def test_triangulation_refuses_parallel_rays_and_points_behind():
    down = np.array([0.0, 0.0, -1.0])
    assert triangulate_rays([0, 0, 1], down, [0.04, 0, 1], down, min_angle=0.02) is None
    tilted = np.array([0.1, 0.0, -1.0]) / np.linalg.norm([0.1, 0.0, -1.0])
    # Rays that meet only behind the cameras (above them).
    assert triangulate_rays([0, 0, 1], tilted, [0.2, 0, 1], -tilted * [-1, 1, 1], 0.02) is None


def test_urdf_chain_and_mimic():
    tree = UrdfTree(URDF)
    hand = tree.transform("world", "panda_hand", {"jx": 0.2, "jz": 0.1, "jyaw": 0.0})
    assert np.allclose(hand[:3, 3], [0.2, 0, 0.6])
    assert np.allclose(hand[:3, 2], [0, 0, -1])  # hand z axis points down
    camera = tree.transform("panda_hand", "camera_optical_frame")
    assert np.allclose(camera[:3, 3], [0.05, 0, 0.02])
    finger = tree.transform("panda_hand", "finger", {"jx": 0.01})
    assert np.allclose(finger[:3, 3], [0, 0.02, 0])
    yawed = tree.transform("world", "panda_hand", {"jx": 0, "jz": 0, "jyaw": math.pi / 2})
    assert np.allclose(yawed[:3, 0], [0, -1, 0], atol=1e-9)
    assert tree.movable_joints("world", "panda_hand") == ["jx", "jz", "jyaw"]


def test_urdf_errors():
    tree = UrdfTree(URDF)
    with pytest.raises(KinematicsError):
        tree.transform("world", "panda_hand", {"jx": 0.0})
    with pytest.raises(KinematicsError):
        tree.transform("world", "panda_hand", {"jx": 0, "jz": float("nan"), "jyaw": 0})
    with pytest.raises(KinematicsError):
        tree.chain("camera_link", "world")
    with pytest.raises(KinematicsError):
        UrdfTree("")
    with pytest.raises(KinematicsError):
        UrdfTree("<robot><joint")


def test_heading_and_turn_about_the_vertical():
    heading = [0.0, 0.0, math.sin(0.15), math.cos(0.15)]  # 0.3 rad about z
    assert yaw_of(heading) == pytest.approx(0.3)
    hand_down = [1.0, 0.0, 0.0, 0.0]  # 180 deg about x: no heading
    assert yaw_of(hand_down) == pytest.approx(0.0)
    turned = quaternion_to_matrix(turned_about_vertical(hand_down, math.pi / 2))
    assert turned[:, 0] == pytest.approx([0.0, 1.0, 0.0], abs=1e-9)  # x axis now along world y
    assert turned[:, 2] == pytest.approx([0.0, 0.0, -1.0], abs=1e-9)  # still pointing down
    assert yaw_of(turned_about_vertical(hand_down, 2.0)) == pytest.approx(2.0)


def test_finger_axis_on_the_table():
    # task.yaml's hand: z down, fingers (hand y) along world x.
    fingers_along_x = [0.7071068, 0.7071068, 0.0, 0.0]
    assert finger_axis_on_table(fingers_along_x) == pytest.approx([1.0, 0.0], abs=1e-6)
    turned = turned_about_vertical(fingers_along_x, math.pi / 2)
    assert finger_axis_on_table(turned) == pytest.approx([0.0, 1.0], abs=1e-6)
    tilted = turned_about_vertical(fingers_along_x, math.pi / 4)
    assert finger_axis_on_table(tilted) == pytest.approx([0.5**0.5, 0.5**0.5], abs=1e-6)
    pointing_along_y = [math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4)]  # hand y up
    with pytest.raises(ValueError, match="vertical"):
        finger_axis_on_table(pointing_along_y)


def test_a_point_is_moved_along_the_pads_away_from_the_camera_side():
    fingers = np.array([1.0, 0.0])  # pads along world y
    hand = [0.5, 0.0]
    # the camera 8 cm beside the fingers on +y (and 1 cm along them, which does not count)
    moved = away_from_camera_side([0.51, 0.02], hand, [0.51, 0.08], fingers, 0.009)
    assert moved == pytest.approx([0.51, 0.011])
    moved = away_from_camera_side([0.51, 0.02], hand, [0.5, -0.08], fingers, 0.009)
    assert moved == pytest.approx([0.51, 0.029])
    # a camera on the finger axis has no side: unchanged
    assert away_from_camera_side([0.51, 0.02], hand, [0.58, 0.0], fingers, 0.009) == pytest.approx(
        [0.51, 0.02]
    )
