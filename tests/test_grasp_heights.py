"""The task's per-object grasp heights keep the Franka Hand's palm off the rigid objects' tops."""

import importlib.util
import os

import pytest
import yaml

world = pytest.importorskip("visgrasp_sim.world")
catalogue = pytest.importorskip("visgrasp_sim.catalogue")

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
TASK = os.path.join(ROOT, "src", "visgrasp_control", "config", "task.yaml")
BENCH = os.path.join(ROOT, "tests", "bench", "grasp_benchmark.py")
PAD_HALF_HEIGHT = 0.01  # the pads stay on the body below the top


def benchmark_size_jitter():
    spec = importlib.util.spec_from_file_location("grasp_benchmark", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.JITTER["size_jitter"]


def test_rigid_objects_clear_the_palm_at_the_benchmark_size_jitter():
    size_jitter = benchmark_size_jitter()
    with open(TASK) as handle:
        heights = yaml.safe_load(handle)["grasp_heights"]
    objects = catalogue.load_catalogue()
    rigid = [n for n in objects.names if not objects.get(n).soft]
    assert rigid
    for name in rigid:
        height = objects.get(name).height
        palm = heights[name] + world.PALM_ABOVE_PADS
        assert palm >= (1 + size_jitter) * height + world.PALM_CLEARANCE, name
        assert heights[name] <= (1 - size_jitter) * height - PAD_HALF_HEIGHT, name
