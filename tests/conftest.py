"""Shared fixtures for the workspace-level tests."""

import importlib.util
import os

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
GRASP_BENCHMARK = os.path.join(ROOT, "tests", "bench", "grasp_benchmark.py")


@pytest.fixture(scope="session")
def grasp_benchmark():
    """tests/bench/grasp_benchmark.py as a module (a script, not on the path)."""
    spec = importlib.util.spec_from_file_location("grasp_benchmark", GRASP_BENCHMARK)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
