"""Ray-cast table: geometry on synthetic views, and agreement with TinyRenderer's own table."""

import copy

import numpy as np
import pytest
from visgrasp_sim.backdrop import TableBackdrop
from visgrasp_sim.groundtruth import PinholeCamera
from visgrasp_sim.world import World, load_yaml_config

CAMERA = PinholeCamera(64, 48, 58.0, 0.01, 1.5)
RED, GREEN = [200, 30, 60], [20, 200, 90]


def looking_down(x, y, height):
    pose = np.eye(4)
    pose[:3, :3] = np.diag([1.0, -1.0, -1.0])  # optical z down, image x along world x
    pose[:3, 3] = [x, y, height]
    return pose


def quadrant_texture(size=8):
    """Red where world x < 0 and y > 0 (top-left of the texture), green elsewhere."""
    texture = np.zeros((size, size, 3), np.uint8)
    texture[...] = GREEN
    texture[: size // 2, : size // 2] = RED
    return texture


def empty_frame():
    rgb = np.zeros((CAMERA.height, CAMERA.width, 3), np.uint8)
    depth = np.full((CAMERA.height, CAMERA.width), CAMERA.far)
    zbuffer = np.ones((CAMERA.height, CAMERA.width))
    return rgb, depth, zbuffer


def test_depth_and_texture_orientation_looking_down():
    table = TableBackdrop(quadrant_texture(), [0.0, 0.0], [1.0, 1.0], 0.0, 2.0, CAMERA)
    rgb, depth, zbuffer = empty_frame()
    table.fill(rgb, depth, zbuffer, looking_down(-0.5, 0.5, 0.3))
    np.testing.assert_allclose(depth, 0.3, rtol=1e-9)  # a plane parallel to the image
    assert np.all(rgb == RED)  # the camera sits over the red quadrant


def test_pixels_already_drawn_and_beyond_the_table_are_left_alone():
    table = TableBackdrop(quadrant_texture(), [0.0, 0.0], [0.1, 0.05], 0.0, 0.2, CAMERA)
    rgb, depth, zbuffer = empty_frame()
    zbuffer[20:24] = 0.5  # something TinyRenderer drew, in front of the table band
    table.fill(rgb, depth, zbuffer, looking_down(0.0, 0.0, 0.3))
    assert np.all(rgb[20:24] == 0) and np.all(depth[20:24] == CAMERA.far)
    assert np.all(depth[[18, 25], 20:44] < CAMERA.far)  # the table band around them
    # 0.3 m up, the view spans about +-0.22 x +-0.17 m: the table's +-0.05 m in y is a band.
    drawn = (depth < CAMERA.far) | (zbuffer < 1.0)
    rows = np.flatnonzero(drawn.any(axis=1))
    half_band = 0.05 / 0.3 * CAMERA.fy
    assert abs(rows.min() - (CAMERA.cy - half_band)) <= 1.5
    assert abs(rows.max() - (CAMERA.cy + half_band)) <= 1.5
    assert np.isfinite(depth).all()


def test_nothing_drawn_when_the_camera_looks_away_or_sits_below():
    table = TableBackdrop(quadrant_texture(), [0.0, 0.0], [1.0, 1.0], 0.0, 2.0, CAMERA)
    up = looking_down(0.0, 0.0, 0.3)
    up[:3, :3] = np.diag([1.0, 1.0, 1.0])  # optical z up
    for pose in (up, looking_down(0.0, 0.0, -0.2), looking_down(0.0, 0.0, 0.0)):
        rgb, depth, zbuffer = empty_frame()
        table.fill(rgb, depth, zbuffer, pose)
        assert np.all(rgb == 0) and np.all(depth == CAMERA.far)


def test_gain_fit_recovers_a_known_shading():
    table = TableBackdrop(quadrant_texture(), [0.0, 0.0], [1.0, 1.0], 0.0, 2.0, CAMERA)
    pose = looking_down(0.0, 0.0, 0.5)
    rgb, depth, zbuffer = empty_frame()
    table.fill(rgb, depth, zbuffer, pose)
    shaded = np.rint(rgb * np.array([0.9, 0.5, 1.0])).astype(np.uint8)
    gain = table.fit_gain(shaded, np.ones(rgb.shape[:2], bool), pose)
    np.testing.assert_allclose(gain, [0.9, 0.5, 1.0], atol=0.01)
    with pytest.raises(ValueError, match="table pixels"):
        table.fit_gain(shaded, np.zeros(rgb.shape[:2], bool), pose)


def test_bad_parameters_rejected():
    with pytest.raises(ValueError, match="texture"):
        TableBackdrop(np.zeros((4, 4)), [0, 0], [1, 1], 0.0, 2.0, CAMERA)
    with pytest.raises(ValueError, match="tile"):
        TableBackdrop(quadrant_texture(), [0, 0], [1, 1], 0.0, 1.0, CAMERA)
    with pytest.raises(ValueError, match="half extents"):
        TableBackdrop(quadrant_texture(), [0, 0], [0, 1], 0.0, 2.0, CAMERA)
    with World(sim_config={"table": {"draw": "opengl"}}) as world:
        with pytest.raises(ValueError, match="table.draw"):
            world.reset("bottle")


@pytest.mark.parametrize("name", ["bottle", "mozzarella"])
def test_ray_cast_table_matches_tinyrenderer(name):
    bullet_config = copy.deepcopy(load_yaml_config(None, "sim.yaml"))
    bullet_config["table"]["draw"] = "bullet"
    with World() as raycast, World(sim_config=bullet_config) as bullet:
        for world in (raycast, bullet):
            world.reset(name, seed=3)
            world.step_for(0.1)
        ours, theirs = raycast.render(), bullet.render()
    np.testing.assert_array_equal(ours.mask, theirs.mask)
    table = theirs.depth < 1.4
    assert table.mean() > 0.2
    colour = np.abs(ours.rgb.astype(int) - theirs.rgb.astype(int)).max(axis=2)
    assert np.median(colour[table]) <= 1 and np.mean(colour > 20) < 0.01  # texel edges differ
    depth = np.abs(ours.depth - theirs.depth) / theirs.depth
    assert np.mean(depth > 0.01) < 0.001  # TinyRenderer leaves the odd pixel gap
