#!/usr/bin/env python3
"""Which fixed finger widths hold a soft object through the task's lifts and transport (figures).

Open loop, no perception: for each benchmark trial seed and width, the sim's object (with the
grasp benchmark's jitter) is closed on at its task grasp height, the fingers along world y (the
sim's reset orientation: across the croissant, as its SIM_PICK_YAW turns the task's hand; the
round and upright objects are symmetric about the vertical). Then the hand follows the task's
motions from `config/task.yaml` with the trapezoidal speed profile: the slow lift for
`min_converge_lift`, the lift to `lift_height`, `lift_hold` still, and the transport across
to the place pose rising to the approach height. Prints, per run, the squeeze at the closed
width, the ground-truth slip in the slow lift and at the end, the object's height above the
table at the end and the peak squeeze (damage at the catalogue's damage_squeeze). ~30 s per
soft run on 2 cores.

    python3 tests/bench/hold_window.py [--objects croissant] [--trials 0,7,8]
                                       [--widths 0.044,0.040,0.036]
Trial k uses the grasp benchmark's seed 1000 k + 17.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import numpy as np
import yaml

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "src", "visgrasp_control", "python"))
TASK_YAML = os.path.join(ROOT, "src", "visgrasp_control", "config", "task.yaml")

from grasp_benchmark import JITTER  # noqa: E402  (beside this file)
from visgrasp_sim.catalogue import Jitter  # noqa: E402
from visgrasp_sim.world import FINGER_TIP_OFFSET, World  # noqa: E402
from visgrasp_task.config import config_from_node_params  # noqa: E402
from visgrasp_task.geometry import Pose, straight_line  # noqa: E402


def benchmark_jitter() -> Jitter:
    return Jitter(
        pose=JITTER["pose_jitter"],
        size=JITTER["size_jitter"],
        friction=JITTER["friction_jitter"],
        stiffness=JITTER["stiffness_jitter"],
    )


def follow(sim: World, start: np.ndarray, goal: np.ndarray, speed: float, task) -> np.ndarray:
    """Hand target streamed along the task's profiled line at its rate; returns the goal."""
    line = straight_line(Pose(start), Pose(goal), speed, task.rate_hz, task.acceleration)
    begin = sim.time
    for k, waypoint in enumerate(line, 1):
        sim.set_hand_target(waypoint.position)
        sim.step_for(begin + k / task.rate_hz - sim.time)  # on the rate's clock, not rounded steps
    return np.asarray(goal, float)


def hold_run(sim: World, name: str, seed: int, width: float, jitter, task, close_time: float):
    sim.reset(name, seed, jitter)
    position, _ = sim.object_pose()
    pads = task.grasp_height_for(name)
    hand = np.array([position[0], position[1], sim.table_top + pads + FINGER_TIP_OFFSET])
    sim.reset(name, seed, jitter, hand_position=hand)
    sim.set_hand_target(hand)
    sim.set_gripper_width(width, 0.02)
    sim.step_for(close_time)
    closed, closed_width = sim.ground_truth(), sim.gripper_width()
    hand = follow(sim, hand, hand + [0, 0, task.min_converge_lift], task.speeds.grasp_lift, task)
    slow_lift_slip = sim.ground_truth().slip
    lift = task.lift_height - task.min_converge_lift
    hand = follow(sim, hand, hand + [0, 0, lift], task.speeds.lift, task)
    sim.step_for(task.lift_hold)
    # The task's transport: across to above the place pose, rising to the approach height.
    across = task.place_pose.position[1] - task.pick_pose.position[1]
    rise = max(task.approach_height, task.lift_height) - task.lift_height
    follow(sim, hand, hand + [0, across, rise], task.speeds.transport, task)
    sim.step_for(1.0)
    end = sim.ground_truth()
    return {
        "object": name,
        "seed": seed,
        "width": width,
        "closed_width": round(closed_width, 4),
        "squeeze_closed": round(closed.peak_squeeze, 3),
        "slow_lift_slip": round(slow_lift_slip, 4),
        "slip": round(end.slip, 4),
        "height": round(end.height_above_table, 4),
        "held": bool(end.lifted),
        "peak_squeeze": round(end.peak_squeeze, 3),
        "damaged": bool(end.damaged),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="croissant")
    parser.add_argument("--trials", default="0,7,8")
    parser.add_argument("--widths", default="0.044,0.040,0.036")
    parser.add_argument("--close-time", type=float, default=2.5, help="[s] fingers closing")
    args = parser.parse_args(argv)
    with open(TASK_YAML) as handle:
        task = config_from_node_params(yaml.safe_load(handle))
    jitter = benchmark_jitter()
    trials = [int(t) for t in args.trials.split(",")]
    widths = [float(w) for w in args.widths.split(",")]
    held: dict[tuple[str, float], list[bool]] = {}
    with World(camera_config={"width": 160, "height": 120, "rate": 30.0}) as sim:
        for name in args.objects.split(","):
            for trial in trials:
                for width in widths:
                    row = hold_run(
                        sim, name, 1000 * trial + 17, width, jitter, task, args.close_time
                    )
                    print(json.dumps(row), flush=True)
                    held.setdefault((name, width), []).append(row["held"] and not row["damaged"])
    print("object, width [mm]: held intact / runs")
    for (name, width), runs in held.items():
        print(f"  {name}, {width * 1000:.1f}: {sum(runs)}/{len(runs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
