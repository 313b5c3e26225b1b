"""Fake world for the ROS-free task tests: simulated clock, arm, gripper, perception, controller."""

from __future__ import annotations

import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python"))

from visgrasp_task.geometry import Pose  # noqa: E402
from visgrasp_task.state_machine import (  # noqa: E402
    MODE_RIGID,
    PHASE_CONVERGED,
    PHASE_FAULT,
    PHASE_GRASPING,
    PHASE_IDLE,
    PHASE_WAITING,
    GraspSnapshot,
    StiffnessEstimate,
    TrackedFrame,
)


class FakeWorld:
    """Everything a goal touches, advanced by sleep(); knobs select failure scenarios."""

    def __init__(self):
        self.time = 0.0
        self.hand = Pose([0.3, 0.0, 0.4], [1.0, 0.0, 0.0, 0.0])
        self.width = 0.03
        self.commands: list[Pose] = []
        self.command_phases: list[str] = []  # the task phase of each command
        self.command_times: list[float] = []  # and its time
        self.gripper_calls: list[tuple[float, float]] = []
        self.controller_calls: list[tuple] = []
        self.phase_log: list[str] = []
        self.preempt_at = math.inf
        # Scenario knobs.
        self.stiffness = StiffnessEstimate(True, "", 0.0005, "deformable")
        self.detect_ok = True
        self.camera_known = True
        # World points projected through the fake camera while tracking with the controller idle
        # (locating the object); otherwise, or when None, a square around the image centre
        # (180, 180) scaled by s_f.
        self.object_points: np.ndarray | None = None
        self.camera_in_hand = np.eye(4)  # the wrist camera's pose in the hand frame
        self.epoch = 1
        self.gripper_fails = False
        self.homing_fails = False
        self.gripper_homed = False
        self.homing_calls = 0
        self.hand_follows = True
        self.converge_after = 20  # frames of GRASPING before CONVERGED; None = never
        self.fault_after: int | None = None
        self.lose_points_after: int | None = None
        self.gripper_stale_frames = range(0)  # frames without the hand's finger width
        self.lose_points_grasps = math.inf  # both losses above: in this many grasps (starts)
        self.bad_frames: set[int] = set()  # frames reported as FAULT too_few_points
        self.slip_after_z: float | None = None  # s_f drops once the hand is this high ...
        self.behind_scaling = 0.8  # ... to this
        self.slip_in_phase: str | None = None  # ... or in this task phase
        self.swing_in_phase: str | None = None  # the held points close up along y (a pivot)
        self.slide_in_phase: str | None = None  # the held points run 30 px down the image
        self.holds_from_d_min: float | None = None  # ... unless the grasp's D_min is this high
        self.started_d_min = 0.0
        self.narrowest_per_grasp: list[float] = []  # measured width while each grasp's law ran
        self.gripper_move_heights = []  # hand z at each gripper_move
        self.stall_in_phase: str | None = None  # the arm stops following in this task phase
        self.scaling_wobble = 0.0  # s_f amplitude while grasping: the object does not follow
        self.squeeze_scaling = 1.0  # s_f factor while the law grasps (the squeeze's own shrink)
        self.publish_states = True
        self.squeeze_limited = False  # reported by the fake controller in every state
        self.dissimilarity = 62.0  # >= 0.8 x the reference 75: the dwell ends on settling
        self.closed_width = 0.02
        self.closed_width_per_grasp: list[float] = []  # overrides closed_width, grasp by grasp
        self.blocked_width: float | None = None  # measured width stops here; the law closes on
        self.reopen_above_z: tuple[float, float] | None = None  # (z, width): the law opens there
        self.grasped_after: int | None = 30  # frames from contact (rigid) to the grasp's success
        self.contact_frames = 0
        # The controller's law parameters (dynamic_reconfigure); None: cannot be read.
        self.params: dict[str, float | None] = {
            "d_min": 10.0,
            "max_squeeze": 0.25,
            "w_min": 0.01,
            "max_contact_width": 0.0,
        }
        self.saved_params: dict[str, float | None] = {}  # before the task's first set
        self.param_restores_fail = False  # controller_set_param(name, None) fails
        # Controller state.
        self.controller_phase = PHASE_IDLE
        self.controller_mode = 0
        self.frames = 0
        self.seq = 0
        self.state: GraspSnapshot | None = None
        self.points: TrackedFrame | None = None
        self.grasp_started = False
        self.points_lost_above_z: float | None = None  # perception loses every point up there
        self.points_lost_in_phase: str | None = None  # ... or in this task phase
        self.points_stall_above_z: float | None = None  # no new tracked frame up there
        # The object falls out once the hand has stood still this long in the lift (its hold):
        # every point lost until the next grasp (in lose_points_grasps grasps).
        self.points_lost_in_hold_after: float | None = None
        self.fell_in_hold = False
        self.next_frame = 0.0
        self.tracking = False

    # ----- TaskInterfaces -----
    def now(self):
        return self.time

    def sleep(self, seconds):
        end = self.time + seconds
        while self.next_frame <= end:
            self.time = self.next_frame
            self._frame()
            self.next_frame += 1.0 / 30.0
        self.time = end

    def is_preempted(self):
        return self.time >= self.preempt_at

    def hand_pose(self):
        return self.hand

    def command_pose(self, pose):
        assert all(math.isfinite(v) for v in pose.position)
        self.commands.append(pose)
        self.command_phases.append(self.phase_log[-1] if self.phase_log else "")
        self.command_times.append(self.time)
        stalled = self.stall_in_phase is not None and self.phase_log[-1:] == [self.stall_in_phase]
        if self.hand_follows and not stalled:
            self.hand = pose

    def gripper_move(self, width, speed, timeout):
        self.gripper_calls.append((width, speed))
        self.gripper_move_heights.append(float(self.hand.position[2]))
        assert self.controller_phase in (PHASE_IDLE,), "opened while the law runs"
        if self.gripper_fails:
            return False, "hardware error"
        self.width = width
        return True, ""

    def gripper_home(self, timeout):
        self.homing_calls += 1
        self.gripper_calls.append(("homing",))
        if self.homing_fails:
            return False, "fingers blocked"
        self.width = 0.08
        self.gripper_homed = True
        return True, ""

    def gripper_grasp(self, width, epsilon, speed, force, timeout):
        self.gripper_calls.append((width, speed, force))
        if self.gripper_fails:
            return False, "hardware error"
        self.width = 0.05
        return True, ""

    def gripper_width(self):
        return self.width

    def perception_start(self, prompt, timeout):
        if not self.detect_ok:
            return False, f"no '{prompt}' detected", 0
        self.tracking = True
        return True, "", 1

    def perception_stop(self):
        self.tracking = False
        return True, ""

    def controller_start(self, mode, object_text, d_min, initial_width):
        self.controller_calls.append(("start", mode, object_text, d_min))
        self.grasp_started = True
        self.fell_in_hold = False
        self.started_d_min = d_min
        self.narrowest_per_grasp.append(math.inf)
        self.controller_phase = PHASE_WAITING
        self.controller_mode = mode
        self.frames = 0
        return True, ""

    def controller_stop(self):
        self.controller_calls.append(("stop",))
        self.controller_phase = PHASE_IDLE
        return True, ""

    def controller_reset(self):
        self.controller_calls.append(("reset",))
        self.controller_phase = PHASE_IDLE
        return True, ""

    def controller_set_param(self, name, value):
        # As ros_io: None restores the value saved at the first set, kept until that succeeds.
        self.controller_calls.append((f"set_{name}", value))
        if value is None and self.param_restores_fail:
            return False, "dynamic_reconfigure timed out"
        if value is None:
            if name in self.saved_params:
                self.params[name] = self.saved_params.pop(name)
            return True, ""
        self.saved_params.setdefault(name, self.params[name])
        self.params[name] = value
        return True, ""

    def controller_get_param(self, name):
        return self.saved_params.get(name, self.params[name])

    def grasp_state(self):
        return self.state

    def tracked_points(self):
        return self.points

    CAMERA_MATRIX = np.array([[400.0, 0.0, 180.0], [0.0, 400.0, 180.0], [0.0, 0.0, 1.0]])

    def camera_model(self, frame_id):
        # A camera at camera_in_hand (default the hand origin) looking along its z axis,
        # principal point (180, 180).
        if not self.camera_known or frame_id != "camera_optical_frame":
            return None
        return self.CAMERA_MATRIX, self.hand.matrix() @ self.camera_in_hand

    def estimate_stiffness(self, text):
        return self.stiffness

    def feedback(self, phase, state):
        self.phase_log.append(phase)

    # ----- simulated controller, one call per camera frame -----
    def _frame(self):
        if not self.publish_states:
            self._publish_points(1.0)  # perception runs, the controller is silent
            return
        scaling, valid, status, fault = 1.0, 4, "ok", ""
        if self.controller_phase != PHASE_IDLE and self.tracking:
            self.frames += 1
            phase = PHASE_GRASPING
            if self.converge_after is not None and self.frames >= self.converge_after:
                phase = PHASE_CONVERGED
            lost = (
                self.lose_points_after is not None
                and self.frames >= self.lose_points_after
                and len(self.narrowest_per_grasp) <= self.lose_points_grasps
            )
            if lost or self.frames in self.bad_frames:
                phase, valid, status, fault = PHASE_FAULT, 1, "too_few_points", "fewer than 3"
            if self.fault_after is not None and self.frames >= self.fault_after:
                phase, status, fault = PHASE_FAULT, "law_error", "law diverged"
            if self.frames in self.gripper_stale_frames:
                phase, valid, status = PHASE_FAULT, 0, "gripper_state_stale"
                fault = "no finger width on /franka_gripper/joint_states for 1 s; holding width"
            if phase == PHASE_GRASPING:
                grasp = len(self.narrowest_per_grasp) - 1
                per_grasp = self.closed_width_per_grasp
                closed = per_grasp[grasp] if grasp < len(per_grasp) else self.closed_width
                self.width = max(closed, self.width - 0.001)
                reopen = self.reopen_above_z
                if reopen is not None and self.hand.position[2] > reopen[0]:
                    self.width = reopen[1]
            self.controller_phase = phase
            measured = max(self.width, self.blocked_width or 0.0)
            self.narrowest_per_grasp[-1] = min(self.narrowest_per_grasp[-1], measured)
        held = self.holds_from_d_min is not None and self.started_d_min >= self.holds_from_d_min
        if self.slip_after_z is not None and self.hand.position[2] > self.slip_after_z and not held:
            scaling = self.behind_scaling
        if self.slip_in_phase is not None and self.phase_log[-1:] == [self.slip_in_phase]:
            scaling = 0.8
        if self.controller_phase in (PHASE_GRASPING, PHASE_CONVERGED) and self.tracking:
            scaling *= self.squeeze_scaling
        scaling -= self.scaling_wobble * (1 + math.sin(self.seq))
        swinging = self.swing_in_phase is not None and self.phase_log[-1:] == [self.swing_in_phase]
        self.seq += 1
        sliding = self.slide_in_phase is not None and self.phase_log[-1:] == [self.slide_in_phase]
        self._publish_points(scaling, 0.6 if swinging and not held else 1.0, sliding and not held)
        blocked = self.blocked_width is not None and self.width < self.blocked_width
        rigid = self.controller_mode == MODE_RIGID and self.controller_phase != PHASE_IDLE
        contact = blocked and rigid
        self.contact_frames = self.contact_frames + 1 if contact else 0
        after = self.grasped_after
        grasped = contact and after is not None and self.contact_frames > after
        self.state = GraspSnapshot(
            seq=self.seq,
            received=self.time,
            mode=self.controller_mode,
            phase=self.controller_phase,
            epoch=1,
            valid_points=valid,
            dissimilarity=self.dissimilarity + 0.1 * math.sin(self.seq),
            reference_dissimilarity=75.0,
            scaling_factor=scaling,
            commanded_width=self.width,
            measured_width=max(self.width, self.blocked_width or 0.0),
            status=status,
            fault=fault,
            squeeze_limited=self.squeeze_limited,
            gripper_contact=contact,
            gripper_grasped=grasped,
        )

    def _publish_points(self, scaling, rows=1.0, slid=False):
        if not self.tracking:
            return
        stalled = self.points_stall_above_z is not None
        if stalled and self.hand.position[2] > self.points_stall_above_z:
            return  # perception stopped publishing: no new frame
        # The object's own points until a grasp starts; from then on the held square (the fake
        # object does not move with the hand).
        if self.object_points is None or self.grasp_started:
            square = np.array([[-20.0, -20.0], [20.0, -20.0], [20.0, 20.0], [-20.0, 20.0]])
            pixels, visible = 180 + scaling * square * [1.0, rows], np.ones(4, dtype=bool)
            pixels += [0.0, 30.0 if slid else 0.0]
        else:
            camera = np.linalg.inv(self.hand.matrix() @ self.camera_in_hand)
            local = self.object_points @ camera[:3, :3].T + camera[:3, 3]
            image = local @ self.CAMERA_MATRIX.T
            visible = local[:, 2] > 0
            pixels = image[:, :2] / np.where(visible, image[:, 2], 1.0)[:, None]
        lost_here = self.points_lost_in_phase is not None and self.phase_log[-1:] == [
            self.points_lost_in_phase
        ]
        still = self.time - (self.command_times[-1] if self.command_times else 0.0)
        if (
            self.points_lost_in_hold_after is not None
            and self.phase_log[-1:] == ["lift"]
            and still >= self.points_lost_in_hold_after
            and len(self.narrowest_per_grasp) <= self.lose_points_grasps
        ):
            self.fell_in_hold = True
        if (
            lost_here
            or self.fell_in_hold
            or (
                self.points_lost_above_z is not None
                and self.hand.position[2] > self.points_lost_above_z
                and len(self.narrowest_per_grasp) <= self.lose_points_grasps
            )
        ):
            visible = np.zeros(len(pixels), dtype=bool)
        self.points = TrackedFrame(self.seq, self.epoch, pixels, visible, "camera_optical_frame")
