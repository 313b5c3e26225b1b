"""Perception configuration: defaults, YAML loading, validation."""

from __future__ import annotations

import copy

import yaml

from .errors import ConfigError

DETECTORS = ("yolo_world", "box", "sim_gt")
SEGMENTERS = ("sam2", "grabcut", "sim_gt")
TRACKERS = ("tapir", "lk", "sim_gt")
DEPTHS = ("depth_anything_v2", "none", "sim_gt")

DEFAULTS = {
    "device": "auto",
    "detector": {
        "backend": "yolo_world",
        "c": 5.0,
        "box": None,
        "click": None,
        "yolo_world": {
            "weights": "$MODELS/yolov8x-worldv2.pt",
            "clip_weights": "$MODELS/open_clip_vit_b32_openai.bin",
            "imgsz": 640,
            "conf": 0.05,
            "iou": 0.5,
        },
    },
    "segmenter": {
        "backend": "sam2",
        "sam2": {
            "checkpoint": "$MODELS/sam2.1_hiera_tiny.pt",
            "config": "configs/sam2.1/sam2.1_hiera_t.yaml",
            "image_size": 1024,
            "use_box": False,
        },
        "grabcut": {"iterations": 3, "margin": 10, "seed_radius": 3},
    },
    "assignment": {"k": 4, "seed": 0, "max_iter": 100},
    "tracker": {
        "backend": "tapir",
        "tapir": {
            "checkpoint": "$MODELS/causal_bootstapir_checkpoint.pt",
            "resolution": 256,
            "visibility_threshold": 0.5,
            "num_pips_iter": 4,
            "pyramid_level": 1,
            "extra_convs": True,
        },
        "lk": {"win_size": 31, "max_level": 3, "fb_threshold": 1.0},
        "sim_gt": {"max_snap_px": 20.0},
    },
    "depth": {
        "backend": "none",
        "depth_anything_v2": {
            "model_dir": "$MODELS/Depth-Anything-V2-Metric-Indoor-Small-hf",
            "input_size": 518,
        },
    },
}


def merge(base: dict, override: dict, where: str = "") -> dict:
    """Deep merge; unknown keys are an error (catches typos)."""
    out = copy.deepcopy(base)
    for key, value in (override or {}).items():
        if key not in base:
            raise ConfigError(f"unknown perception parameter '{where}{key}'")
        if isinstance(base[key], dict) and isinstance(value, dict):
            out[key] = merge(base[key], value, f"{where}{key}.")
        else:
            out[key] = value
    return out


def _choice(cfg, section, allowed):
    backend = cfg[section]["backend"]
    if backend not in allowed:
        raise ConfigError(f"{section}.backend '{backend}' is not one of {allowed}")


def validate(cfg: dict) -> dict:
    _choice(cfg, "detector", DETECTORS)
    _choice(cfg, "segmenter", SEGMENTERS)
    _choice(cfg, "tracker", TRACKERS)
    _choice(cfg, "depth", DEPTHS)
    a = cfg["assignment"]
    if not isinstance(a["k"], int) or isinstance(a["k"], bool) or not 1 <= a["k"] <= 1024:
        raise ConfigError(f"assignment.k must be an integer in [1, 1024], got {a['k']!r}")
    if not isinstance(a["seed"], int) or a["seed"] < 0:
        raise ConfigError(f"assignment.seed must be a non-negative integer, got {a['seed']!r}")
    c = cfg["detector"]["c"]
    if not isinstance(c, int | float) or not 0 <= c < 1e4:
        raise ConfigError(f"detector.c must be a number >= 0, got {c!r}")
    return cfg


def make_config(override: dict | None = None) -> dict:
    return validate(merge(DEFAULTS, override or {}))


def make_node_config(params: dict, node_keys) -> dict:
    """Pipeline config from a node's private parameters: node_keys are the node's own, every
    other key must be a pipeline section (a misspelt one is an error, as in merge)."""
    return make_config({k: v for k, v in (params or {}).items() if k not in node_keys})


def load_config(path: str) -> dict:
    try:
        with open(path) as f:
            data = yaml.safe_load(f) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"cannot read perception config {path}: {exc}") from exc
    if not isinstance(data, dict):
        raise ConfigError(f"perception config {path} must be a mapping")
    return make_config(data.get("perception", data))
