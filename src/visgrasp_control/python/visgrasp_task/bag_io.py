"""Reads a recorded run (rosbag) into TrialRecords, one per PickAndPlace goal."""

from __future__ import annotations

import numpy as np
import rosbag

from visgrasp_task.metrics import (
    ObjectSample,
    PointsSample,
    StateSample,
    TrialRecord,
    WidthCommand,
)

TOPICS = {
    "goal": "/pick_and_place/goal",
    "feedback": "/pick_and_place/feedback",
    "result": "/pick_and_place/result",
    "state": "/grasp_controller/state",
    "object": "/sim/object_state",
    "move": "/franka_gripper/move/goal",
    "grasp": "/franka_gripper/grasp/goal",
    "points": "/perception/tracked_points",
    # The arm controller's commanded pose: the hand in the simulator; on the robot (robot.launch)
    # /cartesian_impedance_example_controller/equilibrium_pose, Desk's end-effector frame
    # arm_ee_offset past the hand along its z (heights differ by a constant there).
    "arm_pose": "/equilibrium_pose",
}


def topic_names(overrides: dict[str, str] | None = None) -> dict[str, str]:
    """TOPICS with some names replaced; ValueError when two keys then share a topic."""
    names = TOPICS | (overrides or {})
    if len(set(names.values())) < len(names):
        raise ValueError(f"two kinds of message on one topic ({names})")
    return names


def topic_overrides(values: list[str]) -> dict[str, str]:
    """{key: topic} from KEY=TOPIC strings (a script's --topic); ValueError names a bad one."""
    overrides = {}
    for value in values:
        key, _, topic = value.partition("=")
        if key not in TOPICS or not topic.startswith("/"):
            raise ValueError(
                f"--topic {value!r}: want KEY=/topic with KEY one of {', '.join(TOPICS)}"
            )
        overrides[key] = topic
    topic_names(overrides)
    return overrides


def state_sample(t: float, msg) -> StateSample:
    return StateSample(
        t,
        msg.phase,
        msg.scaling_factor,
        msg.dissimilarity,
        msg.reference_dissimilarity,
        msg.commanded_width,
        msg.measured_width,
        bool(msg.squeeze_limited),
    )


def points_sample(t: float, msg) -> PointsSample:
    pixels = np.array([[p.x, p.y] for p in msg.points], dtype=float).reshape(-1, 2)
    visible = np.array(msg.visible, dtype=bool)
    if visible.shape != (len(pixels),):  # malformed: no point counts as seen
        visible = np.zeros(len(pixels), dtype=bool)
    return PointsSample(t, pixels, visible, msg.epoch)


def object_sample(t: float, msg) -> ObjectSample:
    p = msg.pose.position
    return ObjectSample(
        t,
        (p.x, p.y, p.z),
        msg.height_above_table,
        msg.lifted,
        msg.compression,
        msg.slip,
        msg.in_contact,
        msg.damaged,
        msg.peak_squeeze,
    )


def read_bag(path: str, topics: dict[str, str] | None = None) -> list[tuple[TrialRecord, dict]]:
    """[(record, info)] per goal; info has prompt, mode and reason when the result was recorded.
    `topics` replaces some of TOPICS' names (a robot's gripper namespace or arm pose topic)."""
    key_of = {topic: key for key, topic in topic_names(topics).items()}
    episodes: list[tuple[TrialRecord, dict]] = []
    current: tuple[TrialRecord, dict] | None = None
    with rosbag.Bag(path) as bag:
        for topic, msg, stamp in bag.read_messages(topics=list(key_of)):
            key = key_of[topic]
            t = stamp.to_sec()
            if key == "goal":
                current = (TrialRecord(msg.goal.prompt), {"prompt": msg.goal.prompt})
                episodes.append(current)
                continue
            if current is None:
                continue
            record, info = current
            if key == "feedback":
                phase = msg.feedback.phase
                if not record.phases or record.phases[-1][0] != phase:
                    record.phases.append((phase, t))
            elif key == "result":
                info.update(
                    mode=msg.result.mode,
                    reason=msg.result.reason,
                    success=msg.result.success,
                    final_width=msg.result.final_width,
                )
            elif key == "state":
                record.states.append(state_sample(t, msg))
            elif key == "object":
                record.object_samples.append(object_sample(t, msg))
            elif key == "move":
                record.commands.append(WidthCommand(t, "move", msg.goal.width))
            elif key == "grasp":
                record.commands.append(WidthCommand(t, "grasp", msg.goal.width))
            elif key == "points":
                record.points.append(points_sample(t, msg))
            elif key == "arm_pose":
                record.hand_heights.append((t, msg.pose.position.z))
    return episodes
