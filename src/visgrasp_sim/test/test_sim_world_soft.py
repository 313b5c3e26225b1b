"""Bullet world with a soft (NeoHookean FEM) object: dissimilarity vs squeeze, lift window."""

import numpy as np
import pytest
from gripper_wait import first_gripper_result
from visgrasp_sim.bench_soft import solver_products_per_step
from visgrasp_sim.catalogue import Jitter
from visgrasp_sim.groundtruth import procrustes_dissimilarity, scaling_factor
from visgrasp_sim.world import FINGER_TIP_OFFSET, World

BALL = "mozzarella"  # 6 cm ball, 125-node tetra mesh


@pytest.fixture(scope="module")
def world():
    w = World()
    yield w
    w.close()


def squeeze(world, width, seconds=0.8):
    world.reset(BALL, initial_width=0.066)
    start = world.ground_truth()
    world.set_gripper_width(width, 0.05)
    world.step_for(seconds)
    return start, world.ground_truth()


def test_dissimilarity_rises_monotonically_with_squeeze(world):
    world.reset(BALL, initial_width=0.066)
    start = world.ground_truth()
    d, d_image, compression = [], [], []
    for width in (0.058, 0.052, 0.046, 0.04):  # one continuous squeeze, measured per plateau
        world.set_gripper_width(width, 0.05)
        world.step_for(0.4)
        now = world.ground_truth()
        d.append(procrustes_dissimilarity(start.points_world, now.points_world))
        d_image.append(procrustes_dissimilarity(start.pixels, now.pixels))
        compression.append(now.compression)
    assert all(b > a * 1.2 for a, b in zip(d, d[1:], strict=False)), d
    # The same measure on the ground-truth image projections (what a tracker sees) rises too.
    assert all(b > a for a, b in zip(d_image, d_image[1:], strict=False)), d_image
    assert all(b < a for a, b in zip(compression, compression[1:], strict=False)), compression
    assert compression[-1] < 0.88  # visibly squeezed across the finger axis


def lift(world, rise=0.08, seconds=1.0):
    pos, quat = world.hand_pose()
    steps = int(seconds * 30)
    for i in range(steps):
        world.set_hand_target(pos + [0.0, 0.0, rise * (i + 1) / steps], quat)
        world.step_for(1.0 / 30)
    world.step_for(0.2)
    return world.ground_truth()


def test_soft_ball_lifts_only_inside_squeeze_window(world):
    # Below the window it slips out, inside it lifts intact, above it lifts crushed.
    start, squeezed = squeeze(world, 0.056)
    loose = lift(world)
    assert not loose.lifted and not loose.damaged
    assert scaling_factor(start.pixels, loose.pixels) < 0.85  # left behind: recedes
    start, squeezed = squeeze(world, 0.04)
    held = lift(world)
    assert held.lifted and held.height_above_table > 0.06
    assert held.in_contact and held.slip < 0.03
    assert held.compression < 0.9
    assert not held.damaged and held.peak_squeeze < world.spec.damage_squeeze
    assert scaling_factor(squeezed.pixels, held.pixels) == pytest.approx(1.0, abs=0.08)
    squeeze(world, 0.025)
    crushed = lift(world)
    assert crushed.lifted and crushed.damaged
    assert crushed.peak_squeeze >= world.spec.damage_squeeze


def test_profile_timings_count_the_fem_solve_of_each_step(world, tmp_path):
    world.reset(BALL, initial_width=0.066)
    with world.profile_timings(str(tmp_path / "timings")):
        world.step_for(4 * world.dt)
    (trace,) = tmp_path.glob("timings*.json")
    products = solver_products_per_step(str(trace))
    # Each step's implicit solve multiplies at least twice, at most its 300-iteration cap + 2.
    assert products is not None and 2 <= products <= 302


def test_damage_latches_until_reset(world):
    squeeze(world, 0.025)
    world.set_gripper_width(0.066, 0.1)  # let go: the squeeze ends, the damage stays
    world.step_for(0.6)
    released = world.ground_truth()
    assert released.damaged and not released.in_contact
    world.reset(BALL, initial_width=0.066)
    assert not world.ground_truth().damaged


def test_elongated_object_compression_counts_only_what_is_between_the_pads(world):
    # A croissant is longer than the pads: its ends beside them must not hide the squeeze.
    world.reset("croissant", initial_width=0.07)
    world.set_gripper_width(0.04, 0.05)
    world.step_for(1.0)
    state = world.ground_truth()
    squeeze_by_gap = 1.0 - world.gripper_width() / world._rest_extent
    assert state.in_contact and squeeze_by_gap > 0.15
    assert 1.0 - state.compression == pytest.approx(squeeze_by_gap, abs=0.05)
    assert state.peak_squeeze == pytest.approx(squeeze_by_gap, abs=0.05)


def test_pads_pressing_from_above_are_not_a_squeeze(world):
    # Closed narrower than the croissant and lowered onto it (as onto one that fell out of the
    # hand): both pads touch its top, but nothing is squeezed between them.
    world.reset("croissant", initial_width=0.07)
    start, quat = world.hand_pose()
    for i in range(30):
        world.set_hand_target(start + [0.0, 0.0, 0.06 * (i + 1) / 30], quat)
        world.step_for(1.0 / 30)
    world.set_gripper_width(0.038, 0.1)
    world.step_for(0.6)
    touched = False
    for i in range(60):
        world.set_hand_target(start + [0.0, 0.0, 0.06 - 0.07 * (i + 1) / 60], quat)
        world.step_for(1.0 / 30)
        touched |= world.ground_truth().in_contact
    state = world.ground_truth()
    assert touched and world.gripper_width() < world._rest_extent - 0.008
    assert state.peak_squeeze < 0.1 and not state.damaged


def test_soft_same_seed_same_trajectory():
    def run(seed):
        with World() as w:
            w.reset(BALL, seed=seed, jitter=Jitter(pose=0.3, stiffness=0.2), initial_width=0.066)
            w.set_gripper_width(0.045, 0.05)
            w.step_for(0.3)
            return w.ground_truth().points_world

    a, b, c = run(2), run(2), run(3)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)


@pytest.mark.parametrize("name,target", [(BALL, 0.034), ("lettuce", 0.046)])
def test_franka_move_into_soft_object_ends_when_fingers_rest(world, name, target):
    # The finger springs settle short of the target on the object; the franka model reports the
    # move reached once they rest instead of stalling for the 5 s timeout (see gripper.py).
    # Pressed into the lettuce the fingers chatter at ~1 cm/s while their width holds.
    from visgrasp_sim import gripper as gl

    world.reset(name, initial_width=0.074, timing_model="franka")
    hand, quat = world.hand_pose()
    hand[2] = world.table_top + 0.025 + FINGER_TIP_OFFSET  # pads at the task's lettuce height
    world.set_hand_target(hand, quat)
    world.step_for(0.5)
    t0 = world.time
    world.gripper.submit("m", "move", gl.MoveGoal(target, 0.1), t0)
    done = first_gripper_result(world, 4.0)
    assert done is not None
    event, elapsed = done
    assert event.success and event.error == ""
    assert world.gripper_width() > target + 0.002  # spring short of the target: a soft contact
    assert elapsed < 3.0  # 0.8 s latency + 0.5 s ramp + settling, not the 5 s stall


def test_soft_ball_left_alone_stays_put(world):
    world.reset(BALL)
    start = world.object_pose()[0]
    world.step_for(1.5)
    drift = np.linalg.norm((world.object_pose()[0] - start)[:2])
    assert drift < 3e-4, f"soft ball drifted {1e3 * drift:.2f} mm on the table untouched"


def test_object_surface_shows_the_squeeze(world):
    world.reset(BALL, initial_width=0.066)
    rest, faces = world.object_surface()
    assert faces.shape[1] == 3 and faces.min() >= 0 and faces.max() < len(rest)
    _, now = squeeze(world, 0.04)
    squeezed, _ = world.object_surface()
    ratio = np.ptp(squeezed[:, :2], axis=0) / np.ptp(rest[:, :2], axis=0)
    assert ratio.min() < 0.9, ratio  # narrower across the fingers
    assert np.all(np.isfinite(squeezed))
