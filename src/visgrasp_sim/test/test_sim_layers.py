"""Layered wrist-camera frames: window, composite and kept-layer logic, the off-centre window
projection against TinyRenderer, and layered frames against one TinyRenderer pass."""

import copy

import numpy as np
import pybullet
import pytest
from visgrasp_sim.groundtruth import PinholeCamera
from visgrasp_sim.layers import KeptLayer, composite, window_around
from visgrasp_sim.world import World, load_yaml_config


def test_window_around_clips_pads_and_gives_up_behind_the_camera():
    pixels = np.array([[10.2, 20.7], [30.4, 25.0]])
    front = np.ones(2, bool)
    assert window_around(pixels, front, 64, 48, margin=2) == (8, 19, 25, 9)
    # Clipped to the image.
    assert window_around(pixels + [40, 0], front, 64, 48, margin=2) == (48, 19, 16, 9)
    assert window_around(pixels + [100, 0], front, 64, 48) is None
    assert window_around(np.zeros((0, 2)), np.zeros(0, bool), 64, 48) is None
    # A point behind the camera projects to nonsense: draw the whole image.
    assert window_around(pixels, np.array([True, False]), 64, 48) == (0, 0, 64, 48)
    assert window_around([[np.nan, 1.0]], [True], 64, 48) == (0, 0, 64, 48)


def test_composite_draws_nearer_pixels_only():
    rgb = np.zeros((4, 6, 3), np.uint8)
    zbuf = np.ones((4, 6))
    zbuf[:, :3] = 0.2
    layer_rgb = np.full((2, 4, 3), 200, np.uint8)
    layer_z = np.full((2, 4), 0.5)
    won = composite(rgb, zbuf, layer_rgb, layer_z, (1, 1, 4, 2))
    assert won.tolist() == [[False, False, True, True]] * 2
    assert np.all(rgb[1:3, 3:5] == 200) and np.all(rgb[1:3, 1:3] == 0) and rgb[0].max() == 0
    np.testing.assert_array_equal(zbuf[1:3, 1:5], [[0.2, 0.2, 0.5, 0.5]] * 2)
    with pytest.raises(ValueError, match="window"):
        composite(rgb, zbuf, layer_rgb, layer_z, (0, 0, 3, 2))


def test_kept_layer_tolerances_and_settling():
    layer = KeptLayer({"fingers": 1e-3, "rotation": 1e-2})
    state = {"fingers": [0.01, 0.01], "rotation": np.eye(3)}
    assert not layer.current(state) and not layer.settled(state)
    assert layer.settled(state)  # the same state twice in a row
    layer.store(state, "drawing")
    assert layer.current(state) and layer.drawing == "drawing" and layer.draws == 1
    assert layer.current({**state, "fingers": [0.0105, 0.0095]})
    assert not layer.current({**state, "fingers": [0.012, 0.01]})
    turned = pybullet.getMatrixFromQuaternion(pybullet.getQuaternionFromEuler([0, 0, 0.02]))
    assert not layer.current({**state, "rotation": np.reshape(turned, (3, 3))})
    assert not layer.settled({**state, "fingers": [0.02, 0.01]})
    assert not layer.current({**state, "fingers": [0.01]})  # another shape never matches
    layer.clear()
    assert not layer.current(state)
    with pytest.raises(RuntimeError, match="nothing drawn"):
        _ = layer.drawing
    with pytest.raises(ValueError, match="state needs"):
        layer.store({"fingers": [0.0]}, None)
    with pytest.raises(ValueError, match="tolerance"):
        KeptLayer({"fingers": -1.0})
    with pytest.raises(ValueError, match="tolerance"):
        KeptLayer({"fingers": float("nan")})


def test_window_projection_renders_the_same_pixels_as_a_crop():
    camera = PinholeCamera(96, 72, 58.0, 0.01, 1.5)
    client = pybullet.connect(pybullet.DIRECT)
    try:
        box = pybullet.createVisualShape(
            pybullet.GEOM_BOX, halfExtents=[0.02, 0.03, 0.01], physicsClientId=client
        )
        ball = pybullet.createVisualShape(
            pybullet.GEOM_SPHERE, radius=0.015, rgbaColor=[0.2, 0.8, 0.3, 1], physicsClientId=client
        )
        pybullet.createMultiBody(0, -1, box, [0.01, 0.0, 0.0], physicsClientId=client)
        pybullet.createMultiBody(0, -1, ball, [-0.02, 0.02, 0.03], physicsClientId=client)
        pose = np.eye(4)
        pose[:3, :3] = np.diag([1.0, -1.0, -1.0])
        pose[:3, 3] = [0.0, 0.0, 0.15]

        def draw(window=None):
            width, height = (window or (0, 0, camera.width, camera.height))[2:]
            _, _, rgba, zbuf, _ = pybullet.getCameraImage(
                width,
                height,
                viewMatrix=camera.view_matrix(pose),
                projectionMatrix=camera.projection_matrix(window),
                renderer=pybullet.ER_TINY_RENDERER,
                shadow=0,
                physicsClientId=client,
            )
            shape = (height, width)
            return np.reshape(rgba, shape + (4,))[..., :3], np.reshape(zbuf, shape)

        rgb, zbuf = draw()
        assert (zbuf < 1).mean() > 0.2  # the bodies fill part of the view
        for u0, v0, w, h in [(0, 0, 96, 72), (10, 7, 50, 41), (47, 30, 49, 42), (3, 60, 17, 12)]:
            part_rgb, part_z = draw((u0, v0, w, h))
            crop = np.s_[v0 : v0 + h, u0 : u0 + w]
            assert np.count_nonzero(np.any(part_rgb != rgb[crop], axis=2)) <= 2  # edge rounding
            np.testing.assert_allclose(part_z, zbuf[crop], atol=1e-5)
        with pytest.raises(ValueError, match="window"):
            camera.projection_matrix((90, 0, 10, 10))
        with pytest.raises(ValueError, match="window"):
            camera.projection_matrix((0, 0, 0, 10))
    finally:
        pybullet.disconnect(client)


def squeeze_and_lift(world, name, frames=45):
    spec = world.reset(name, seed=5)
    world.set_gripper_width(max(0.0, float(spec.extents()[1]) - 0.02), 0.05)
    out = []
    for i in range(frames):
        if i == frames // 2:
            pos, quat = world.hand_pose()
            world.set_hand_target(pos + [0.0, 0.0, 0.05], quat)
        world.step_for(1.0 / 30.0)
        out.append(world.render())
    return out


def single_pass_world():
    config = copy.deepcopy(load_yaml_config(None, "sim.yaml"))
    config["render"]["layered"] = False
    return World(sim_config=config)


def assert_frames_agree(a, b):
    assert a.stamp == b.stamp
    assert np.count_nonzero(a.mask != b.mask) <= 0.001 * a.mask.size  # ties where fingers touch
    colour = np.abs(a.rgb.astype(int) - b.rgb.astype(int)).max(axis=2)
    # A kept layer is up to the tolerance (0.04 px) off: texel edges flip.
    assert np.mean(colour > 2) < 0.02 and np.median(colour) == 0
    assert np.mean(np.abs(a.depth - b.depth) > 1e-3) < 0.001
    assert np.isfinite(a.depth).all()


@pytest.mark.parametrize("name, layered_share", [("bottle", 0.4), ("mozzarella", 0.25)])
def test_layered_frames_match_one_tinyrenderer_pass(name, layered_share):
    with World() as layered, single_pass_world() as single:
        ours = squeeze_and_lift(layered, name)
        theirs = squeeze_and_lift(single, name)
        robot_draws, object_draws = layered._robot_layer.draws, layered._object_layer.draws
        counts = layered.render_counts
        # A second reset of the same object at the same pose respawns it: nothing kept shows.
        again = squeeze_and_lift(layered, name, frames=6)
        again_single = squeeze_and_lift(single, name, frames=6)
    assert single.render_counts["layered"] == 0
    assert counts["layered"] >= layered_share * len(ours)  # measured 20 and 14 of 45
    assert 0 < robot_draws < len(ours) / 4  # the fingers hold still once closed
    if name == "bottle":
        assert object_draws < len(ours) / 2  # the held bottle does not move in the image
    for a, b in zip(ours + again, theirs + again_single, strict=True):
        assert_frames_agree(a, b)


def test_object_out_of_view_and_without_segmentation():
    with World() as layered, single_pass_world() as single:
        frames = []
        for world in (layered, single):
            world.reset("can", seed=2)
            pos, quat = world.hand_pose()
            world.set_hand_target(pos + [0.0, 0.25, 0.05], quat)  # away from the can
            world.step_for(1.5)
            world.render()
            frames.append((world.render(), world.render(segmentation=False)))
        assert layered.render_counts["layered"] >= 1
    (ours, ours_plain), (theirs, _) = frames
    assert not theirs.mask.any()  # the can is out of view
    assert_frames_agree(ours, theirs)
    np.testing.assert_array_equal(ours_plain.rgb, ours.rgb)
    assert not ours_plain.mask.any()


def test_held_rigid_object_frames_are_reused_exactly():
    with World() as world, single_pass_world() as single:
        squeeze_and_lift(world, "can", frames=40)
        squeeze_and_lift(single, "can", frames=40)
        for w in (world, single):
            w.step_for(1.0 / 30.0)
        first = world.render()
        robot_draws, object_draws = world._robot_layer.draws, world._object_layer.draws
        layered_frames = world.render_counts["layered"]
        second = world.render()  # nothing moved since the first
        assert world.render_counts["layered"] == layered_frames + 1
        assert (world._robot_layer.draws, world._object_layer.draws) == (robot_draws, object_draws)
        reference = single.render()
    np.testing.assert_array_equal(second.rgb, first.rgb)
    np.testing.assert_array_equal(second.mask, first.mask)
    assert second.mask.any()
    assert_frames_agree(second, reference)


def test_bad_render_settings_rejected():
    with pytest.raises(ValueError, match="tolerance"):
        World(sim_config={"render": {"finger_tolerance": -1.0}})
    with pytest.raises(ValueError, match="layered"):
        World(sim_config={"render": {"layered": "yes"}})
    camera = PinholeCamera(64, 48)
    with pytest.raises(ValueError, match="integers"):
        camera.projection_matrix((0, 0, 10.5, 10))
    with pytest.raises(ValueError, match="integers"):
        camera.projection_matrix((0, 0, 10))
