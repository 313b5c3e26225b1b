"""Accuracy of the task's object centring (center_on_object) in the simulator, without ROS.

    python3 tests/bench/locate_accuracy.py [--cases bottle:0:0,bottle:18:1,...]

Each case (object:seed:pose_jitter) resets the Bullet world, puts the hand at the task's approach
pose above the pick pose, starts the offline perception (sim_gt box, GrabCut, LK), moves the hand
locate_baseline along the finger axis as the task does (world x: the hand is not turned), and
locates the object with the task's locate_from_two_views. Prints the error of the located point
against the object's true axis, along the finger closing axis (world x) and along the pads
(world y). Figures only, never fails.
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np
import yaml

ROOT = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..")
for package in ("visgrasp_sim/src", "visgrasp_perception/src", "visgrasp_control/python"):
    sys.path.insert(0, os.path.join(ROOT, "src", package))

from visgrasp_perception.datatypes import GroundTruth  # noqa: E402
from visgrasp_perception.factory import build_pipeline  # noqa: E402
from visgrasp_sim.catalogue import Jitter  # noqa: E402
from visgrasp_sim.world import World  # noqa: E402
from visgrasp_task.config import config_from_node_params  # noqa: E402
from visgrasp_task.geometry import hand_pose_for_tcp, locate_from_two_views  # noqa: E402

from visgrasp_perception.config import make_config  # noqa: E402

TASK_YAML = os.path.join(ROOT, "src", "visgrasp_control", "config", "task.yaml")
DEFAULT_CASES = "bottle:0:0,can:0:0,lettuce:0:0,mozzarella:0:0,bottle:18:1,mozzarella:6:1"


def locate(world, pipeline, config, name, seed, jitter):
    world.reset(name, seed=seed, jitter=Jitter(pose=jitter))
    truth = world.ground_truth().position
    tcp = config.pick_pose.position + [0, 0, config.grasp_height_for(name) + config.approach_height]
    approach = hand_pose_for_tcp(tcp, config.hand_orientation, config.tcp_offset).position
    world.set_hand_target(approach + [0, 0, 0.05], config.hand_orientation)
    world.step_for(1.5)  # from above, as the task comes
    world.set_hand_target(approach, config.hand_orientation)
    world.step_for(1.5)
    frame = world.render()
    truth_view = world.ground_truth(frame)
    started = pipeline.start(
        frame.rgb,
        name,
        GroundTruth(frame.mask, truth_view.pixels, truth_view.visible, frame.depth),
    )
    k = world.camera.K()
    first = (started.points, np.ones(len(started.points), bool), k, world.camera_pose())
    rate = 30.0
    steps = int(np.ceil(config.locate_baseline / config.speeds.approach * rate))
    settle = int(np.ceil(config.dwell_settle * rate))
    for i in range(steps + settle):
        dx = config.locate_baseline * min(1.0, (i + 1) / steps)
        world.set_hand_target(approach + [dx, 0, 0], config.hand_orientation)
        world.step_for(1.0 / rate)
        track = pipeline.step(world.render().rgb).track
    second = (track.points, track.visible, k, world.camera_pose())
    z_range = (-config.position_tolerance, second[3][2, 3])
    centre, points = locate_from_two_views(first, second, config.locate_min_parallax, z_range)
    return truth, centre, len(points)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", default=DEFAULT_CASES, help="object:seed:pose_jitter,...")
    args = parser.parse_args(argv)
    with open(TASK_YAML) as handle:
        config = config_from_node_params(yaml.safe_load(handle))
    perception = {"detector": {"backend": "sim_gt"}, "segmenter": {"backend": "grabcut"}}
    perception["tracker"] = {"backend": "lk"}
    rows = []
    with World() as world:
        for case in args.cases.split(","):
            name, seed, jitter = case.split(":")
            pipeline = build_pipeline(make_config(perception))
            truth, centre, count = locate(world, pipeline, config, name, int(seed), float(jitter))
            rows.append((name, int(seed), float(jitter), truth, centre, count))
    print("### Object centring from two views (tests/bench/locate_accuracy.py)\n")
    print(
        "| object | seed | pose jitter | off pick pose [mm] | points | error x (closing) [mm] "
        "| error y (pads) [mm] |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, seed, jitter, truth, centre, count in rows:
        off = 1000 * np.hypot(*(truth[:2] - config.pick_pose.position[:2]))
        if centre is None:
            print(f"| {name} | {seed} | {jitter} | {off:.1f} | 0 | - | - |")
            continue
        error = 1000 * (centre[:2] - truth[:2])
        print(
            f"| {name} | {seed} | {jitter} | {off:.1f} | {count} | {error[0]:+.1f} "
            f"| {error[1]:+.1f} |"
        )


if __name__ == "__main__":
    main()
