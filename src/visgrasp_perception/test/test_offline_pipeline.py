"""Offline backends (box, sim_gt, grabcut, lk, none/sim_gt depth), config and the Pipeline."""

import cv2
import numpy as np
import pytest
from synthetic import texture
from visgrasp_perception.datatypes import Box, CameraIntrinsics, GroundTruth
from visgrasp_perception.depth import lift_points
from visgrasp_perception.detection import BoxDetector, SimGtDetector, grasp_point
from visgrasp_perception.errors import ConfigError, PerceptionError
from visgrasp_perception.factory import build_pipeline
from visgrasp_perception.overlay import draw_debug
from visgrasp_perception.segmentation import GrabCutSegmenter

from visgrasp_perception.config import make_config, make_node_config


def scene(shift=(0, 0)):
    """Grey-blue textured background with a red textured ellipse (the object); and its mask."""
    h, w = 240, 320
    bg = (texture(h, w, 5) * 0.3 + np.array([40, 60, 120]) * 0.7).astype(np.uint8)
    obj = (texture(h, w, 9) * 0.3 + np.array([200, 40, 30]) * 0.7).astype(np.uint8)
    obj = np.roll(obj, (shift[1], shift[0]), axis=(0, 1))  # the object's texture moves with it
    mask = np.zeros((h, w), np.uint8)
    cv2.ellipse(mask, (150 + shift[0], 120 + shift[1]), (50, 35), 0, 0, 360, 1, -1)
    img = np.where(mask[..., None] > 0, obj, bg)
    return np.ascontiguousarray(img), mask > 0


def test_grasp_point_paper_formula():
    np.testing.assert_allclose(grasp_point(Box(10, 20, 110, 60), c=5), [105, 40])
    np.testing.assert_allclose(grasp_point(Box(10, 20, 12, 60), c=5), [10, 40])  # stays in box
    with pytest.raises(PerceptionError):
        grasp_point(Box(10, 20, 110, 60), c=float("nan"))


def test_box_and_sim_gt_detectors():
    img, mask = scene()
    b = BoxDetector(box=[90, 80, 400, 160]).detect(img, "ball")
    assert b.as_array().tolist() == [90, 80, 319, 160]
    b = BoxDetector(click=[150, 120]).detect(img, "ball")
    assert (b.x1, b.y2) == (130, 140)
    with pytest.raises(PerceptionError, match="empty prompt"):
        BoxDetector(click=[150, 120]).detect(img, "")
    b = SimGtDetector().detect(img, "ball", GroundTruth(mask=mask))
    assert (b.x1, b.y1, b.x2, b.y2) == (100, 85, 201, 156)
    with pytest.raises(PerceptionError, match="not in view"):
        SimGtDetector().detect(img, "ball", GroundTruth(mask=np.zeros_like(mask)))


def test_grabcut_recovers_object():
    img, mask = scene()
    box = Box(95, 80, 206, 160)
    seg = GrabCutSegmenter().segment(img, grasp_point(box), box)
    iou = (seg & mask).sum() / (seg | mask).sum()
    assert iou > 0.85, iou


def test_grabcut_with_o_c_off_the_object_keeps_the_largest_component():
    img, mask = scene()
    box = Box(95, 80, 206, 160)
    point = np.array([203.0, 86.0])  # inside the box, outside the ellipse
    assert not mask[86, 203]
    seg = GrabCutSegmenter().segment(img, point, box)
    assert (seg & mask).sum() / (seg | mask).sum() > 0.85


def test_config_validation():
    cfg = make_config({"assignment": {"k": 16}})
    assert cfg["assignment"]["k"] == 16 and cfg["detector"]["c"] == 5.0
    with pytest.raises(ConfigError, match="unknown"):
        make_config({"assignment": {"kk": 3}})
    with pytest.raises(ConfigError, match="tracker.backend"):
        make_config({"tracker": {"backend": "magic"}})
    with pytest.raises(ConfigError, match="assignment.k"):
        make_config({"assignment": {"k": 0}})
    node = {"image_topic": "/camera/image_raw", "tracker": {"backend": "lk"}}
    assert make_node_config(node, ("image_topic",))["tracker"]["backend"] == "lk"
    with pytest.raises(ConfigError, match="unknown perception parameter 'trackr'"):
        make_node_config({"trackr": {"backend": "lk"}}, ("image_topic",))  # not silently ignored


def test_lift_points():
    cam = CameraIntrinsics.from_k([200, 0, 160, 0, 200, 120, 0, 0, 1], 320, 240)
    depth = np.full((240, 320), 0.5)
    depth[0, 0] = np.nan
    xyz = lift_points(np.array([[160, 120], [360, 120], [0, 0], [-5, 3]]), depth, cam)
    np.testing.assert_allclose(xyz[0], [0, 0, 0.5])
    assert np.isnan(xyz[1]).all() and np.isnan(xyz[2]).all() and np.isnan(xyz[3]).all()


@pytest.mark.parametrize("seg", ["grabcut", "sim_gt"])
def test_pipeline_box_segment_assign_lk(seg):
    cfg = make_config(
        {
            "detector": {"backend": "box", "box": [95, 80, 206, 160]},
            "segmenter": {"backend": seg},
            "tracker": {"backend": "lk"},
            "depth": {"backend": "sim_gt"},
            "assignment": {"k": 8},
        }
    )
    p = build_pipeline(cfg)
    img, mask = scene()
    gt = GroundTruth(mask=mask, depth=np.full(mask.shape, 0.4))
    with pytest.raises(PerceptionError, match="empty prompt"):
        p.start(img, " ", gt)
    s = p.start(img, "red ball", gt)
    assert s.epoch == 1 and s.points.shape == (8, 2)
    assert mask[s.points[:, 1].round().astype(int), s.points[:, 0].round().astype(int)].all()
    cam = CameraIntrinsics(200, 200, 160, 120, 320, 240)
    img2, mask2 = scene(shift=(3, 2))
    r = p.step(img2, GroundTruth(mask=mask2, depth=np.full(mask.shape, 0.4)), cam)
    assert r.epoch == 1 and r.track.visible.mean() > 0.7
    err = np.linalg.norm(r.track.points - (s.points + [3, 2]), axis=1)[r.track.visible]
    assert err.mean() < 1.0
    assert r.points_3d.shape == (8, 3) and np.allclose(r.points_3d[:, 2], 0.4)
    assert set(r.timings) == {"track", "depth"}
    assert p.start(img, "red ball", gt).epoch == 2
    dbg = draw_debug(img2, s, r.track, "D=1.0 s_f=0.99", "epoch 2")
    assert dbg.shape == img.shape and (dbg != img2).any()
    with pytest.raises(PerceptionError, match="size changed"):
        p.step(img2[:100])
    p.stop()
    with pytest.raises(PerceptionError, match="not started"):
        p.step(img2)


def test_shipped_configs_load_and_map_onto_backends(monkeypatch, tmp_path):
    import os

    from visgrasp_perception.errors import BackendUnavailable, ModelFileMissing

    from visgrasp_perception import factory
    from visgrasp_perception.config import load_config

    cfg_dir = os.path.join(os.path.dirname(__file__), "..", "config")
    offline = load_config(os.path.join(cfg_dir, "perception_offline.yaml"))
    assert offline["tracker"]["backend"] == "lk"
    factory.build_pipeline(offline)
    paper = load_config(os.path.join(cfg_dir, "perception.yaml"))
    assert paper["detector"]["c"] == 5.0 and paper["assignment"]["k"] == 4
    monkeypatch.setenv("VISGRASP_MODEL_DIR", str(tmp_path))  # empty: every model is missing
    for build, name in [
        (factory.build_detector, "yolov8x-worldv2.pt"),
        (factory.build_segmenter, "sam2.1_hiera_tiny.pt"),
        (factory.build_depth, None),
    ]:
        cfg = paper
        if build is factory.build_depth:
            cfg = load_config(os.path.join(cfg_dir, "perception.yaml"))
            cfg["depth"]["backend"] = "depth_anything_v2"
            name = "Depth-Anything-V2-Metric-Indoor-Small-hf"
        with pytest.raises(ModelFileMissing, match=name):
            build(cfg)
    with pytest.raises((BackendUnavailable, ModelFileMissing), match="tapnet|causal_bootstapir"):
        factory.build_tracker(paper)
