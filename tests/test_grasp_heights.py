"""The task's per-object grasp heights keep the Franka Hand's palm off the objects' tops."""

import os

import pytest
import yaml

world = pytest.importorskip("visgrasp_sim.world")
catalogue = pytest.importorskip("visgrasp_sim.catalogue")

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
TASK = os.path.join(ROOT, "src", "visgrasp_control", "config", "task.yaml")


def test_objects_grasped_above_their_middle_clear_the_palm_at_the_benchmark_size_jitter(
    grasp_benchmark,
):
    # A round object is held at or below its middle, where the palm is at or near its top by
    # geometry (lettuce: pads at 0.025 m, palm at its 0.06 m top): see the next test.
    size_jitter = grasp_benchmark.JITTER["size_jitter"]
    with open(TASK) as handle:
        heights = yaml.safe_load(handle)["grasp_heights"]
    objects = catalogue.load_catalogue()
    above_middle = [n for n in objects.names if heights[n] > objects.get(n).height / 2]
    assert {"bottle", "can", "paper_towel_roll"} <= set(above_middle)
    for name in above_middle:
        height = objects.get(name).height
        palm = heights[name] + world.PALM_ABOVE_PADS
        assert palm >= (1 + size_jitter) * height + world.PALM_CLEARANCE, name
        assert heights[name] <= (1 - size_jitter) * height - world.PADS_BELOW_TOP, name


def tallest_stiffest_seed(objects, name, jitter):
    """A seed near the jitter's largest size and stiffness: the least sag under its own weight."""
    nominal = objects.get(name)
    for seed in range(2000):
        spec = objects.get(name, seed, jitter)
        if (
            spec.height > (1 + 0.9 * jitter.size) * nominal.height
            and spec.youngs_modulus > (1 + 0.75 * jitter.stiffness) * nominal.youngs_modulus
        ):
            return seed
    raise AssertionError(f"no seed below 2000 near the largest, stiffest {name}")


@pytest.mark.parametrize("name", ["lettuce", "mozzarella"])
def test_round_soft_objects_sag_clear_of_the_palm_at_their_grasp_height(name, grasp_benchmark):
    # By geometry the palm is at (lettuce) or just above (mozzarella) a nominal top, and inside a
    # 5 % taller one; settled on the table, the balls' own weight lowers their tops by ~5-6 mm.
    with open(TASK) as handle:
        pads_height = yaml.safe_load(handle)["grasp_heights"][name]
    bench = grasp_benchmark.JITTER
    jitter = catalogue.Jitter(size=bench["size_jitter"], stiffness=bench["stiffness_jitter"])
    with world.World(camera_config={"width": 160, "height": 120, "rate": 30.0}) as sim:
        seed = tallest_stiffest_seed(sim.catalogue, name, jitter)
        sim.reset(name, seed, jitter)
        x, y = sim.object_pose()[0][:2]
        hand_z = sim.table_top + pads_height + world.FINGER_TIP_OFFSET
        robot, hand_link = sim.robot, sim._hand_idx
        for lowered, touches in ((0.0, False), (0.008, True)):
            sim.reset(name, seed, jitter, hand_position=[x, y, hand_z - lowered])
            sim.step_for(1.0)
            palm = sim._p.getAABB(robot, hand_link)[0][2]
            top = sim.object_surface()[0][:, 2].max()
            contact = bool(sim._p.getContactPoints(robot, sim.object, hand_link))
            assert contact == touches, (name, lowered, palm, top)
            if not touches:
                assert palm - top >= 0.002, (name, palm, top)
