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
table at the end, the peak squeeze (damage at the catalogue's damage_squeeze) and the largest
turn of the object about the finger axis from the closed grasp to the end of the lift's hold
(`roll_deg`). `--pad-offsets` closes the fingers that far along the pads (world x) off the
object's centre: a ball held off its centre there turns about the finger axis as it is lifted.
~30 s per soft run on 2 cores.

    python3 tests/bench/hold_window.py [--objects croissant] [--trials 0,7,8]
                                       [--widths 0.044,0.040,0.036] [--pad-offsets 0,0.005]
Trial k uses the grasp benchmark's seed 1000 k + 17.
"""

from __future__ import annotations

import argparse
import json
import math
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
from visgrasp_task.geometry import Pose, quaternion_to_matrix, straight_line  # noqa: E402


def benchmark_jitter() -> Jitter:
    return Jitter(
        pose=JITTER["pose_jitter"],
        size=JITTER["size_jitter"],
        friction=JITTER["friction_jitter"],
        stiffness=JITTER["stiffness_jitter"],
    )


def follow(
    sim: World, start: np.ndarray, goal: np.ndarray, speed: float, task, each_waypoint=None
) -> np.ndarray:
    """Hand target streamed along the task's profiled line at its rate, each_waypoint() called
    after each; returns the goal."""
    line = straight_line(Pose(start), Pose(goal), speed, task.rate_hz, task.acceleration)
    begin = sim.time
    for k, waypoint in enumerate(line, 1):
        sim.set_hand_target(waypoint.position)
        sim.step_for(begin + k / task.rate_hz - sim.time)  # on the rate's clock, not rounded steps
        if each_waypoint is not None:
            each_waypoint()
    return np.asarray(goal, float)


def turn_about_fingers(sim: World, closed_quat) -> float:
    """[deg] the object's turn about the finger axis (world y here) since closed_quat."""
    turn = quaternion_to_matrix(sim.object_pose()[1]) @ quaternion_to_matrix(closed_quat).T
    angle = math.acos(max(-1.0, min(1.0, (np.trace(turn) - 1.0) / 2.0)))
    if angle < 1e-9:
        return 0.0
    axis_y = (turn[0, 2] - turn[2, 0]) / (2.0 * math.sin(angle))
    return abs(math.degrees(angle * axis_y))


def hold_run(
    sim: World,
    name: str,
    seed: int,
    width: float,
    jitter,
    task,
    close_time: float,
    pad_offset: float = 0.0,
):
    sim.reset(name, seed, jitter)
    position, _ = sim.object_pose()
    pads = task.grasp_height_for(name)
    hand = np.array(
        [position[0] + pad_offset, position[1], sim.table_top + pads + FINGER_TIP_OFFSET]
    )
    sim.reset(name, seed, jitter, hand_position=hand)
    sim.set_hand_target(hand)
    sim.set_gripper_width(width, 0.02)
    sim.step_for(close_time)
    closed, closed_width = sim.ground_truth(), sim.gripper_width()
    closed_quat = sim.object_pose()[1]
    turns = [0.0]

    def read_turn():
        turns.append(turn_about_fingers(sim, closed_quat))

    slow_lift = [0, 0, task.min_converge_lift]
    hand = follow(sim, hand, hand + slow_lift, task.speeds.grasp_lift, task, read_turn)
    slow_lift_slip = sim.ground_truth().slip
    lift = task.lift_height - task.min_converge_lift
    hand = follow(sim, hand, hand + [0, 0, lift], task.speeds.lift, task, read_turn)
    sim.step_for(task.lift_hold)
    read_turn()
    roll = max(turns)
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
        "pad_offset": pad_offset,
        "closed_width": round(closed_width, 4),
        "squeeze_closed": round(closed.peak_squeeze, 3),
        "slow_lift_slip": round(slow_lift_slip, 4),
        "slip": round(end.slip, 4),
        "height": round(end.height_above_table, 4),
        "held": bool(end.lifted),
        "peak_squeeze": round(end.peak_squeeze, 3),
        "damaged": bool(end.damaged),
        "roll_deg": round(roll, 1),
    }


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="croissant")
    parser.add_argument("--trials", default="0,7,8")
    parser.add_argument("--widths", default="0.044,0.040,0.036")
    parser.add_argument("--close-time", type=float, default=2.5, help="[s] fingers closing")
    parser.add_argument("--pad-offsets", default="0", help="[m] hand off the object along the pads")
    args = parser.parse_args(argv)
    with open(TASK_YAML) as handle:
        task = config_from_node_params(yaml.safe_load(handle))
    jitter = benchmark_jitter()
    trials = [int(t) for t in args.trials.split(",")]
    widths = [float(w) for w in args.widths.split(",")]
    offsets = [float(o) for o in args.pad_offsets.split(",")]
    held: dict[tuple[str, float, float], list[bool]] = {}
    with World(camera_config={"width": 160, "height": 120, "rate": 30.0}) as sim:
        for name in args.objects.split(","):
            for trial in trials:
                for width in widths:
                    for offset in offsets:
                        row = hold_run(
                            sim,
                            name,
                            1000 * trial + 17,
                            width,
                            jitter,
                            task,
                            args.close_time,
                            offset,
                        )
                        print(json.dumps(row), flush=True)
                        runs = held.setdefault((name, width, offset), [])
                        runs.append(row["held"] and not row["damaged"])
    print("object, width [mm], pad offset [mm]: held intact / runs")
    for (name, width, offset), runs in held.items():
        print(f"  {name}, {width * 1000:.1f}, {offset * 1000:.1f}: {sum(runs)}/{len(runs)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
