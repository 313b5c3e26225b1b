"""Runs one simulated pick-and-place trial over ROS and records what happened (demo, tests, bench).

Ground truth (/sim/object_state) is used here only to score a trial, never by the task itself.
"""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

import actionlib
import numpy as np
import rospy
from actionlib_msgs.msg import GoalStatus
from sensor_msgs.msg import Image

from visgrasp_msgs.msg import (
    GraspActionGoal,
    GraspState,
    MoveActionGoal,
    PickAndPlaceAction,
    PickAndPlaceGoal,
    SimObjectState,
)
from visgrasp_msgs.srv import ResetSim
from visgrasp_task.bag_io import object_sample, state_sample
from visgrasp_task.metrics import TrialRecord, WidthCommand, audit_widths, summary_entry

# Pick heading [rad] per simulated object: the croissant lies along world x, across which the
# task's hand closes by default (its 10 cm length does not fit the 8 cm opening).
SIM_PICK_YAW = {"croissant": math.pi / 2}


@dataclass
class TrialOutcome:
    object_name: str
    success: bool
    reason: str
    mode: str
    d_min: float
    d_min_source: str
    final_width: float
    record: TrialRecord
    summary: dict
    width_problems: list[str] = field(default_factory=list)
    frames: list[np.ndarray] = field(default_factory=list)
    wall_time: float = 0.0
    sim_time: float = 0.0


def image_to_array(msg: Image) -> np.ndarray | None:
    channels = {"rgb8": 3, "bgr8": 3, "mono8": 1}.get(msg.encoding)
    if channels is None or msg.height == 0 or msg.width == 0:
        return None
    data = np.frombuffer(msg.data, dtype=np.uint8)
    if data.size < msg.height * msg.step:
        return None
    rows = data[: msg.height * msg.step].reshape(msg.height, msg.step)
    image = rows[:, : msg.width * channels].reshape(msg.height, msg.width, channels).copy()
    if msg.encoding == "bgr8":
        image = image[:, :, ::-1].copy()
    if channels == 1:
        image = np.repeat(image, 3, axis=2)
    return image


class TrialRunner:
    def __init__(
        self,
        action_name: str = "/pick_and_place",
        frame_every: int = 0,
        max_frames: int = 240,
        image_topic: str = "/perception/debug_image",
    ):
        self._lock = threading.Lock()
        self._record: TrialRecord | None = None
        self._frames: list[np.ndarray] = []
        self._frame_count = 0
        self.frame_every = frame_every
        self.max_frames = max_frames
        self.last_object: SimObjectState | None = None
        rospy.Subscriber("/sim/object_state", SimObjectState, self._on_object, queue_size=20)
        rospy.Subscriber("/grasp_controller/state", GraspState, self._on_state, queue_size=20)
        rospy.Subscriber("/franka_gripper/move/goal", MoveActionGoal, self._on_move, queue_size=20)
        rospy.Subscriber(
            "/franka_gripper/grasp/goal", GraspActionGoal, self._on_grasp, queue_size=20
        )
        if frame_every > 0:
            rospy.Subscriber(image_topic, Image, self._on_image, queue_size=2, buff_size=2**24)
        self.client = actionlib.SimpleActionClient(action_name, PickAndPlaceAction)
        self.reset_service = rospy.ServiceProxy("/sim/reset", ResetSim)

    # ----- recording -----
    def _on_object(self, msg):
        self.last_object = msg
        with self._lock:
            if self._record is not None:
                self._record.object_samples.append(object_sample(msg.header.stamp.to_sec(), msg))

    def _on_state(self, msg):
        with self._lock:
            if self._record is not None:
                self._record.states.append(state_sample(msg.header.stamp.to_sec(), msg))

    def _on_move(self, msg):
        self._command("move", msg.goal.width)

    def _on_grasp(self, msg):
        self._command("grasp", msg.goal.width)

    def _command(self, kind, width):
        with self._lock:
            if self._record is not None:
                self._record.commands.append(WidthCommand(rospy.get_time(), kind, width))

    def _on_image(self, msg):
        with self._lock:
            if self._record is None or len(self._frames) >= self.max_frames:
                return
            self._frame_count += 1
            if self._frame_count % self.frame_every:
                return
        image = image_to_array(msg)
        if image is not None:
            with self._lock:
                self._frames.append(image)

    def _on_feedback(self, feedback):
        with self._lock:
            if self._record is not None:
                phases = self._record.phases
                if not phases or phases[-1][0] != feedback.phase:
                    phases.append((feedback.phase, rospy.get_time()))

    # ----- trials -----
    def wait_ready(self, timeout: float = 60.0, require_sim: bool = True) -> str:
        """'' when the action server and the simulator answer, else what is missing."""
        if not self.client.wait_for_server(rospy.Duration(timeout)):
            return "pick_and_place action server not available"
        if not require_sim:
            return ""
        try:
            rospy.wait_for_service("/sim/reset", timeout)
        except rospy.ROSException:
            return "/sim/reset not available"
        return ""

    def reset(
        self,
        object_name: str,
        seed: int = 0,
        pose_jitter: float = 0.0,
        size_jitter: float = 0.0,
        friction_jitter: float = 0.0,
        stiffness_jitter: float = 0.0,
    ) -> tuple[bool, str]:
        try:
            response = self.reset_service(
                object_name, seed, pose_jitter, size_jitter, friction_jitter, stiffness_jitter
            )
        except rospy.ServiceException as error:
            return False, f"/sim/reset failed: {error}"
        return bool(response.success), response.message

    def run(
        self,
        object_name: str,
        prompt: str = "",
        mode_override: int = 0,
        place_xy: tuple[float, float] = (0.5, 0.12),
        calibrate: bool = False,
        timeout: float = 300.0,
        settle: float = 0.7,
        place_tolerance: float = 0.03,
        pick_xy: tuple[float, float] = (0.5, 0.0),
        pick_yaw: float | None = None,
    ) -> TrialOutcome:
        goal = PickAndPlaceGoal()
        goal.prompt = prompt or object_name
        goal.mode_override = mode_override
        goal.calibrate = calibrate
        goal.place_pose.header.frame_id = "world"
        goal.place_pose.pose.position.x, goal.place_pose.pose.position.y = place_xy
        goal.place_pose.pose.orientation.w = 1.0
        if pick_yaw is not None:  # else the server's pick pose
            goal.pick_pose.header.frame_id = "world"
            goal.pick_pose.pose.position.x, goal.pick_pose.pose.position.y = pick_xy
            goal.pick_pose.pose.orientation.z = math.sin(pick_yaw / 2.0)
            goal.pick_pose.pose.orientation.w = math.cos(pick_yaw / 2.0)
        with self._lock:
            self._record = TrialRecord(object_name)
            self._frames = []
            self._frame_count = 0
        wall_start, sim_start = time.time(), rospy.get_time()
        self.client.send_goal(goal, feedback_cb=self._on_feedback)
        finished = self.client.wait_for_result(rospy.Duration(timeout))
        if not finished:
            self.client.cancel_goal()
            self.client.wait_for_result(rospy.Duration(10.0))
        result = self.client.get_result()
        state = self.client.get_state()
        end = rospy.get_time() + settle  # let the released object come to rest
        while rospy.get_time() < end and not rospy.is_shutdown():
            rospy.sleep(0.05)
        with self._lock:
            record, frames = self._record, self._frames
            self._record = None
        if result is None:
            reason = "no result" if finished else f"no result within {timeout:.0f} s"
            success, mode, d_min, source, width = False, "", math.nan, "", math.nan
            youngs, regrasps = math.nan, 0
        else:
            reason, success, mode = result.reason, bool(result.success), result.mode
            d_min, source, width = result.d_min, result.d_min_source, result.final_width
            youngs, regrasps = result.youngs_modulus_gpa, int(result.regrasps)
        success = success and state == GoalStatus.SUCCEEDED
        target = pick_xy if calibrate else place_xy  # calibration puts it back where it was
        summary = summary_entry(record, mode, width, target, place_tolerance)
        summary["success"] = success
        summary["reason"] = reason
        summary["d_min"] = d_min
        summary["d_min_source"] = source
        summary["youngs_modulus_gpa"] = youngs if math.isfinite(youngs) else None
        summary["regrasps"] = regrasps
        return TrialOutcome(
            object_name,
            success,
            reason,
            mode,
            d_min,
            source,
            width,
            record,
            summary,
            audit_widths(record.commands, 0.0, 0.08),
            frames,
            time.time() - wall_start,
            rospy.get_time() - sim_start,
        )
