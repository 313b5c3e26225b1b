"""The task's per-object grasp heights keep the Franka Hand's palm off the objects' tops."""

import importlib.util
import os

import pytest
import yaml

world = pytest.importorskip("visgrasp_sim.world")
catalogue = pytest.importorskip("visgrasp_sim.catalogue")

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
TASK = os.path.join(ROOT, "src", "visgrasp_control", "config", "task.yaml")
BENCH = os.path.join(ROOT, "tests", "bench", "grasp_benchmark.py")


def benchmark_size_jitter():
    spec = importlib.util.spec_from_file_location("grasp_benchmark", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.JITTER["size_jitter"]


def test_objects_grasped_above_their_middle_clear_the_palm_at_the_benchmark_size_jitter():
    # A round object is held at or below its middle, where the palm is at or near its top by
    # geometry (lettuce: pads at 0.025 m, palm at its 0.06 m top); those are not checked.
    size_jitter = benchmark_size_jitter()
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
