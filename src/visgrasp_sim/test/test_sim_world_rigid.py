"""Bullet world with rigid objects: squeeze threshold, wrist-camera scale, gripper, determinism."""

import numpy as np
import pytest
from gripper_wait import first_gripper_result
from visgrasp_sim.catalogue import Jitter
from visgrasp_sim.groundtruth import scaling_factor
from visgrasp_sim.world import FINGER_TIP_OFFSET, PALM_ABOVE_PADS, PALM_CLEARANCE, World

from visgrasp_sim import gripper as gl


@pytest.fixture(scope="module")
def world():
    w = World(sim_config={"gripper": {"stall_timeout": 1.0, "command_latency": 0.3}})
    yield w
    w.close()


def squeeze_and_lift(world, name, width, rise=0.1):
    world.reset(name, initial_width=0.07)
    start = world.ground_truth()
    world.set_gripper_width(width, 0.1)
    world.step_for(0.5)
    pos, quat = world.hand_pose()
    for i in range(30):  # slow lift, 0.1 m in 1 s
        world.set_hand_target(pos + [0.0, 0.0, rise * (i + 1) / 30], quat)
        world.step_for(1.0 / 30)
    world.step_for(0.3)
    return start, world.ground_truth()


def test_bottle_lifts_only_when_squeezed_past_threshold(world):
    start, loose = squeeze_and_lift(world, "bottle", 0.0605)  # 6 cm bottle: touched, not squeezed
    assert not loose.lifted and loose.height_above_table < 0.005
    # Left behind: the wrist camera rises, the bottle shrinks in the image.
    assert scaling_factor(start.pixels, loose.pixels) < 0.8
    start, tight = squeeze_and_lift(world, "bottle", 0.05)  # ~10 N per finger
    assert tight.lifted and tight.height_above_table > 0.08
    assert tight.in_contact and tight.slip < 0.02
    assert scaling_factor(start.pixels, tight.pixels) == pytest.approx(1.0, abs=0.05)
    assert tight.compression == 1.0  # rigid


def tall_seed(world, name, jitter):
    nominal = world.catalogue.get(name).height
    return next(
        s for s in range(100) if world.catalogue.get(name, s, jitter).height > 1.03 * nominal
    )


@pytest.mark.parametrize("name", ["bottle", "can"])
def test_palm_clears_a_taller_object_at_the_grasp_height(world, name):
    jitter = Jitter(size=0.05)
    spec = world.reset(name, tall_seed(world, name, jitter), jitter)
    p, robot, hand_link = world._p, world.robot, world._hand_idx
    pads_z = world.hand_pose()[0][2] - FINGER_TIP_OFFSET
    palm_z = p.getAABB(robot, hand_link)[0][2]
    assert palm_z - pads_z == pytest.approx(PALM_ABOVE_PADS, abs=0.001)
    assert palm_z >= world.table_top + spec.height + PALM_CLEARANCE - 0.001
    world.step_for(1.0)
    assert not p.getContactPoints(robot, world.object, hand_link)
    tilt = np.degrees(2 * np.arcsin(np.hypot(*world.object_pose()[1][:2])))
    assert tilt < 0.3
    # With the palm 5 mm into the top (the old fixed bottle height at this size) they touch.
    hand = world.hand_pose()[0] - [0.0, 0.0, PALM_CLEARANCE + 0.005]
    world.reset(name, tall_seed(world, name, jitter), jitter, hand_position=hand)
    world.step_for(0.5)
    assert world._p.getContactPoints(world.robot, world.object, hand_link)


def test_render_mask_and_projections_agree(world):
    world.reset("can")
    frame = world.render()
    assert frame.rgb.shape == (240, 320, 3) and frame.mask.shape == (240, 320)
    assert frame.rgb.std() > 10
    gt = world.ground_truth(frame)
    assert 4 <= gt.visible.sum() < len(gt.visible)  # the far side is hidden
    # Projections, depth buffer and mask agree: nearly every point that is not occluded (its
    # depth is not behind the rendered surface) lands on the object at its own depth.
    cols = np.clip(np.round(gt.pixels[:, 0]).astype(int), 0, 319)
    rows = np.clip(np.round(gt.pixels[:, 1]).astype(int), 0, 239)
    unoccluded = gt.points_cam[:, 2] <= frame.depth[rows, cols] + 0.006
    assert gt.visible.sum() >= 0.8 * unoccluded.sum()
    assert np.all(frame.mask[rows[gt.visible], cols[gt.visible]] == 255)


def test_grasp_action_on_bullet_fingers(world):
    world.reset("bottle", timing_model="ideal")
    world.gripper.submit("g", "grasp", gl.GraspGoal(0.06, 0.1, 20.0, 0.005, 0.005), world.time)
    done = first_gripper_result(world, 3.0)
    assert done is not None and done[0].success, done
    assert world.gripper_width() == pytest.approx(0.06, abs=0.005)


def test_franka_move_blocked_by_object_stalls(world):
    world.reset("bottle", timing_model="franka")
    t0 = world.time
    world.gripper.submit("m", "move", gl.MoveGoal(0.02, 0.1), t0)
    done = first_gripper_result(world, 5.0)
    assert done is not None
    event, elapsed = done
    assert not event.success and "stalled" in event.error
    assert 1.0 <= elapsed < 1.5  # latency 0.3 s, then stalls until the 1.0 s timeout


def trajectory(name, seed, jitter, seconds):
    with World() as w:
        w.reset(name, seed=seed, jitter=jitter)
        w.set_gripper_width(0.03, 0.1)
        out = []
        for _ in range(int(seconds / 0.1)):
            w.step_for(0.1)
            out.append(w.ground_truth().points_world)
        return np.array(out)


def test_same_seed_same_trajectory():
    jitter = Jitter(pose=0.5, size=0.1, friction=0.2)
    a = trajectory("can", 4, jitter, 0.6)
    b = trajectory("can", 4, jitter, 0.6)
    c = trajectory("can", 5, jitter, 0.6)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


def test_bad_commands_rejected(world):
    world.reset("can")
    with pytest.raises(ValueError):
        world.set_hand_target([np.nan, 0, 0.3])
    with pytest.raises(ValueError):
        world.set_hand_target([0.5, 0, 0.3], [0, 0, 0, 0])
    with pytest.raises(ValueError):
        world.set_gripper_width(np.nan)
    world.set_gripper_width(0.5)  # clipped to the range
    assert world.fingers.target == pytest.approx(0.08)
    with pytest.raises(KeyError):
        world.reset("anvil")
    with pytest.raises(ValueError):
        world.reset("can", initial_width=0.2)
    with pytest.raises(ValueError):  # size jitter could make it wider than the open hand
        for seed in range(20):
            world.reset("can", seed=seed, jitter=Jitter(size=0.5))


def test_elongated_object_yaw_fits_the_hand():
    from visgrasp_sim.catalogue import load_catalogue
    from visgrasp_sim.world import MAX_OBJECT_WIDTH, fit_between_fingers, width_across_fingers

    catalogue = load_catalogue()
    for seed in range(30):
        spec = fit_between_fingers(catalogue.get("croissant", seed, Jitter(pose=1.0)))
        assert width_across_fingers(spec) <= MAX_OBJECT_WIDTH


def test_tf_chain_and_robot_description(world):
    from xml.etree import ElementTree

    from visgrasp_sim.groundtruth import pose_matrix

    world.reset("can")
    transforms = {
        child: (parent, pose_matrix(p, q)) for parent, child, p, q in world.link_transforms()
    }
    frame, chain = "camera_optical_frame", np.eye(4)
    while frame != "world":
        parent, rel = transforms[frame]
        chain = rel @ chain
        frame = parent
    np.testing.assert_allclose(chain, world.camera_pose(), atol=1e-6)
    names, positions, _ = world.joint_state()
    assert len(names) == 9 and names[-2:] == ["panda_finger_joint1", "panda_finger_joint2"]
    assert sum(positions[-2:]) == pytest.approx(world.gripper_width())
    root = ElementTree.fromstring(world.robot_description())
    links = {link.get("name") for link in root.findall("link")}
    assert {"panda_link0", "panda_hand", "camera_link", "camera_optical_frame"} <= links
    meshes = [m.get("filename") for m in root.iter("mesh")]
    assert meshes and all(m.startswith("file:///") for m in meshes)
    # The camera looks down between the fingers at the object.
    assert world.camera_pose()[2, 2] < -0.5


def test_object_surface_moves_with_the_body(world):
    world.reset("bottle", initial_width=0.07)
    vertices, faces = world.object_surface()
    assert faces.ndim == 2 and faces.shape[1] == 3 and len(faces) > 50
    assert faces.min() >= 0 and faces.max() < len(vertices)
    start = world.ground_truth()
    radial = np.linalg.norm(vertices[:, :2] - start.position[:2], axis=1)
    assert radial.max() <= 0.03 + 1e-4  # the bottle's radius
    assert vertices[:, 2].min() == pytest.approx(0.0, abs=0.003)  # standing on the table
    _, held = squeeze_and_lift(world, "bottle", 0.05)
    lifted, _ = world.object_surface()
    rise = held.height_above_table - start.height_above_table
    assert rise > 0.08
    assert lifted[:, 2].min() == pytest.approx(rise, abs=0.003)
