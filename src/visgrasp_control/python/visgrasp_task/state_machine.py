"""ROS-free pick-and-place sequencing around the visual grasp controller.

The task talks to the world only through a `TaskInterfaces` object (the ROS node provides one
backed by topics, services and actions; the tests provide fakes).
"""

from __future__ import annotations

import collections
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from visgrasp_task.calibration import (
    SOURCE_CALIBRATION,
    CalibrationStore,
    StiffnessPrior,
    normalize_object_text,
    resolve_d_min,
    stabilised_value,
)
from visgrasp_task.config import TaskConfig
from visgrasp_task.geometry import (
    Pose,
    away_from_camera_side,
    finger_axis_on_table,
    hand_pose_for_tcp,
    locate_from_two_views,
    straight_line,
    tcp_of_hand,
    turned_about_vertical,
    yaw_of,
)

# GraspState constants (visgrasp_msgs/GraspState).
PHASE_IDLE, PHASE_WAITING, PHASE_GRASPING, PHASE_CONVERGED, PHASE_FAULT = range(5)
STATE_MODE_DEFORMABLE, STATE_MODE_RIGID = 0, 1
# PickAndPlace goal mode_override and StartGrasp mode share these values.
MODE_AUTO, MODE_DEFORMABLE, MODE_RIGID = 0, 1, 2
MODE_NAMES = {MODE_DEFORMABLE: "deformable", MODE_RIGID: "rigid"}

# GraspState.status codes of frame-level tracking problems (the controller holds its width and
# reports FAULT per bad frame); only a lasting run of them ends a goal, as "tracks_lost".
TRACKING_STATUSES = {
    "too_few_points",
    "too_few_visible",
    "count_mismatch",
    "dimension_mismatch",
    "non_finite",
    "coincident_points",
    "stale_stamp",
    "no_initial",
    "watchdog_timeout",
}

# The controller holds its width while the hand's finger width is unknown (joint_states missing
# or old); a run of these longer than timeouts.state_stale ends the goal as a controller fault.
GRIPPER_STATE_STALE = "gripper_state_stale"

# Result reasons (prefixes; details follow after ": ").
R_OK = "ok"
R_BAD_GOAL = "invalid_goal"
R_PREEMPTED = "preempted"
R_GRIPPER = "gripper_error"
R_NO_HAND_POSE = "no_hand_pose"
R_MOTION = "motion_timeout"
R_STIFFNESS = "stiffness_error"
R_CONTROLLER = "controller_error"
R_NOT_DETECTED = "object_not_detected"
R_TRACKS_LOST = "tracks_lost"
R_FAULT = "controller_fault"
R_STATE_TIMEOUT = "controller_timeout"
R_NOT_CONVERGED = "grasp_timeout"
R_SLIP = "slip_detected"
R_CALIBRATION = "calibration_failed"
R_EMPTY = "empty_grasp"
R_TIMEOUT = "task_timeout"
R_WORKSPACE = "outside_workspace"


@dataclass
class GraspSnapshot:
    """The fields of a GraspState the task uses; seq counts received states."""

    seq: int
    received: float
    mode: int
    phase: int
    epoch: int
    valid_points: int
    dissimilarity: float
    reference_dissimilarity: float
    scaling_factor: float
    commanded_width: float
    measured_width: float
    status: str = ""
    fault: str = ""
    squeeze_limited: bool = False  # the deformable law is held at its max_squeeze floor
    gripper_contact: bool = False  # rigid: the fingers stopped on the object, a grasp follows
    gripper_grasped: bool = False  # ... and that grasp goal succeeded


@dataclass
class TrackedFrame:
    """Pixel points of one TrackedPoints message; seq counts received messages."""

    seq: int
    epoch: int
    pixels: np.ndarray  # (N, 2)
    visible: np.ndarray  # (N,) bool
    frame_id: str = ""  # optical frame of the image


def axis_extent_ratios(reference: np.ndarray, points: np.ndarray, min_share: float) -> np.ndarray:
    """Per image axis, the spread of points (N, 2) over that of the reference; axes whose
    reference spread is below min_share of the wider one are left out. Empty when the
    reference has no extent or points are not finite."""
    base = np.sqrt(np.sum((reference - reference.mean(axis=0)) ** 2, axis=0))
    now = np.sqrt(np.sum((points - points.mean(axis=0)) ** 2, axis=0))
    widest = float(np.max(base))
    if not (widest > 1e-6 and np.all(np.isfinite(now))):
        return np.empty(0)
    usable = base >= min_share * widest
    return now[usable] / base[usable]


def receding_scaling(ratios: np.ndarray) -> float:
    """Image-size ratio for slip from axis_extent_ratios: the larger per-axis ratio. An object
    slipping away from the camera shrinks along both image axes; one swinging in the grip or
    squeezed shrinks along one. NaN without ratios."""
    return float(np.max(ratios)) if ratios.size else float("nan")


def swing_ratio(ratios: np.ndarray) -> float:
    """How far the points' image shape left the reference's along one axis, from
    axis_extent_ratios: the smallest ratio, or inverse ratio where an axis grew (1 =
    unchanged). An object pivoting about the pads foreshortens along one axis. NaN without
    ratios."""
    if not (ratios.size and np.all(ratios > 0)):
        return float("nan")
    return float(min(np.min(ratios), 1.0 / np.max(ratios)))


def rms_spread(points: np.ndarray) -> float:
    """RMS distance of points (N, 2) to their centroid."""
    return float(np.sqrt(np.mean(np.sum((points - points.mean(axis=0)) ** 2, axis=1))))


def image_shift(reference: np.ndarray, points: np.ndarray, spread: float) -> float:
    """How far the centroid of points (N, 2) moved from that of the same points in the
    reference, in units of `spread` (the whole reference set's rms_spread, so that a few
    close points left by the tracker do not magnify noise). A held object stays put in the
    wrist camera's image; one sliding out along the pads runs across it. NaN without a
    spread."""
    shift = float(np.linalg.norm(points.mean(axis=0) - reference.mean(axis=0)))
    if not (spread > 1e-6 and math.isfinite(shift)):
        return float("nan")
    return shift / spread


class FingerWatch:
    """Measured finger widths over time: closed from open, at rest, at the commanded width."""

    def __init__(self, config: TaskConfig):
        self.config = config
        # (time, width) over the last dwell_settle, plus the newest sample before that window.
        self.history: collections.deque[tuple[float, float]] = collections.deque()

    def update(self, now: float, state: GraspSnapshot) -> bool:
        """Records the state's width; True once the fingers have closed from open."""
        width = state.measured_width
        if not math.isfinite(width):
            return False
        history, start = self.history, now - self.config.dwell_settle
        history.append((now, width))
        while len(history) > 1 and history[1][0] < start:
            history.popleft()
        return self.config.gripper.open_width - width >= 2 * self.config.dwell_width_tolerance

    def still(self) -> bool:
        """The width varied by at most dwell_width_tolerance over the last dwell_settle."""
        if not self.history:
            return False
        start = self.history[-1][0] - self.config.dwell_settle
        recent = [w for t, w in self.history if t >= start]
        if self.history[0][0] > start or len(recent) < 2:
            return False
        return max(recent) - min(recent) <= self.config.dwell_width_tolerance

    def reached(self, state: GraspSnapshot) -> bool:
        """The fingers are at the commanded width."""
        error = abs(state.commanded_width - state.measured_width)
        return math.isfinite(error) and error <= 4 * self.config.dwell_width_tolerance


class SlipStreak:
    """Counts consecutive frames with a slip sign (s_f too low, points moved); `frames` in a row
    is a slip."""

    def __init__(self, frames: int):
        self.frames = frames
        self.count = 0

    def update(self, too_low: bool, detail: str) -> None:
        if not too_low:
            self.count = 0
            return
        self.count += 1
        if self.count >= self.frames:
            raise TaskFailure(R_SLIP, detail, release=False)


class HeldObjectWatch:
    """Task-side scaling factor of the tracked points against a reference set (slip watch).

    Used after convergence while the law is stopped (width held): a held object keeps its image
    size and place, an object slipping out of the fingers recedes from the wrist camera and
    shrinks along both image axes (see receding_scaling) or slides across the image (image_shift
    beyond slip.max_shift), and one pivoting about the pads foreshortens along one axis
    (swing_ratio beyond slip.max_swing); the slide and the swing are judged in the lift and its
    hold only (the transport's accelerations turn held objects in the grip). New frames without
    a verdict (fewer than min_points of the reference's points visible, shift_min_points where
    set) for timeouts.tracks_lost, or no new frame for timeouts.state_stale, and the object is
    no longer watched: tracks_lost (a croissant that slid out during the lift carried its points
    off the bottom of the image, and the task went on to "place" it). Down to
    slip.shift_min_points of them, the points left are still watched for a slide or a shrink,
    which is a slip (grasp again), not a loss, and in place they are a verdict (a held
    croissant's sagging end carried one of its last three points off the image, and the goal
    ended tracks_lost with it held).
    """

    def __init__(self, config: TaskConfig, clock: Callable[[], float]):
        self.config = config
        self.clock = clock
        self.reference: TrackedFrame | None = None
        self.reference_spread = float("nan")  # rms_spread of the reference's visible points
        self.last_seq = -1
        self.low = SlipStreak(config.slip.frames)
        self.last_scaling = float("nan")
        self.verdict_time = self.frame_time = clock()
        self.newest_frame_judged = False  # the newest frame gave a verdict (the object is seen)

    def update(self, frame: TrackedFrame | None, in_lift: bool = True) -> None:
        """in_lift: a swing (slip.max_swing) or a slide (slip.max_shift) counts as a slip on this
        frame; otherwise only a shrink does."""
        self._judge(frame, in_lift)
        now, timeouts = self.clock(), self.config.timeouts
        if now - self.frame_time > timeouts.state_stale:
            raise PerceptionStalled(
                f"no tracked frame of the held object for {now - self.frame_time:.2f} s"
            )
        if self.frame_time - self.verdict_time > timeouts.tracks_lost:
            raise TaskFailure(
                R_TRACKS_LOST,
                f"held object's points not tracked for {self.frame_time - self.verdict_time:.2f} s",
            )

    def _judge(self, frame: TrackedFrame | None, in_lift: bool) -> None:
        if frame is None or frame.seq == self.last_seq:
            return
        self.last_seq = frame.seq
        self.frame_time = self.clock()
        self.newest_frame_judged = False
        if self.reference is None or frame.epoch != self.reference.epoch:
            if int(np.sum(frame.visible)) >= self.config.min_points:
                self.reference = frame
                self.reference_spread = rms_spread(frame.pixels[frame.visible])
                self.verdict_time = self.clock()
                self.newest_frame_judged = True
            return
        if frame.visible.shape != self.reference.visible.shape:
            return  # not the reference's points (malformed message): no verdict this frame
        both = frame.visible & self.reference.visible
        common, slip = int(np.sum(both)), self.config.slip
        reference, points = self.reference.pixels[both], frame.pixels[both]
        shift = image_shift(reference, points, self.reference_spread) if common else math.nan
        full = common >= self.config.min_points
        if not (full or (slip.shift_min_points and common >= slip.shift_min_points)):
            return  # no verdict: tracks_lost runs on
        # Down to shift_min_points, the points left show a slip (shrinking or sliding) or, in
        # place, a held object; such a frame without a slide leaves the slip streak as it was.
        note = "" if full else f" ({common} of {len(both)} points still tracked)"
        ratios = axis_extent_ratios(reference, points, slip.axis_min_share)
        scaling = receding_scaling(ratios)
        if not full and rms_spread(reference) < slip.axis_min_share * self.reference_spread:
            scaling = 1.0  # a few close points are too small a base for a scale: shift only
        if not (math.isfinite(scaling) and math.isfinite(shift)):
            return
        self.verdict_time = self.clock()
        self.newest_frame_judged = True
        if full:
            self.last_scaling = scaling
        swing = swing_ratio(ratios) if full and in_lift else 1.0
        if not in_lift:
            shift = 0.0
        if scaling < 1.0 - slip.drop:
            self.low.update(True, f"scaling factor of the held object fell to {scaling:.3f}{note}")
        elif slip.max_swing and swing < 1.0 - slip.max_swing:
            detail = f"held object swung in the grip: one image axis of its points {1 / swing:.2f}x"
            self.low.update(True, f"{detail} smaller or larger than when the lift began")
        elif full or shift > slip.max_shift:
            self._judge_shift(shift, note)

    def _judge_shift(self, shift: float, note: str = "") -> None:
        self.low.update(
            shift > self.config.slip.max_shift,
            f"held object's points moved {shift:.2f} x their spread across the image{note}",
        )


@dataclass
class StiffnessEstimate:
    success: bool
    message: str = ""
    youngs_modulus_gpa: float = float("nan")
    mode: str = ""


@dataclass
class Goal:
    prompt: str
    place_pose: Pose | None = None
    mode_override: int = MODE_AUTO
    calibrate: bool = False
    pick_pose: Pose | None = None  # None: config.pick_pose; its yaw turns the hand


@dataclass
class TaskResult:
    success: bool = False
    reason: str = ""
    final_width: float = float("nan")
    youngs_modulus_gpa: float = float("nan")
    mode: str = ""
    d_min_source: str = ""
    d_min: float = float("nan")
    reason_detail: str = ""
    phases: list[tuple[str, float]] = field(default_factory=list)
    # center_on_object: the located object point (world) and how many points gave it.
    located_point: tuple[float, float, float] | None = None
    located_points: int = 0
    regrasps: int = 0  # grasped again after slipping in the lift (config regrasp)


class TaskInterfaces(Protocol):
    gripper_homed: bool  # a gripper_home() succeeded

    def now(self) -> float: ...
    def sleep(self, seconds: float) -> None: ...
    def is_preempted(self) -> bool: ...
    def hand_pose(self) -> Pose | None: ...
    def command_pose(self, pose: Pose) -> None: ...
    def gripper_move(self, width: float, speed: float, timeout: float) -> tuple[bool, str]: ...
    def gripper_home(self, timeout: float) -> tuple[bool, str]: ...
    def gripper_grasp(
        self, width: float, epsilon: float, speed: float, force: float, timeout: float
    ) -> tuple[bool, str]: ...
    def gripper_width(self) -> float | None: ...
    def perception_start(self, prompt: str, timeout: float) -> tuple[bool, str, int]: ...
    def perception_stop(self) -> tuple[bool, str]: ...
    def controller_start(
        self, mode: int, object_text: str, d_min: float, initial_width: float
    ) -> tuple[bool, str]: ...
    def controller_stop(self) -> tuple[bool, str]: ...
    def controller_reset(self) -> tuple[bool, str]: ...
    def controller_set_param(self, name: str, value: float | None) -> tuple[bool, str]:
        """Sets one of the controller's configured law parameters (d_min, max_squeeze); None
        restores the value it had before the first call."""
        ...

    def controller_get_param(self, name: str) -> float | None:
        """The controller's configured value of that law parameter (before any set); None when
        it cannot be read."""
        ...

    def grasp_state(self) -> GraspSnapshot | None: ...
    def tracked_points(self) -> TrackedFrame | None: ...
    # (3x3 K, 4x4 world <- optical frame) now; None when either is unknown.
    def camera_model(self, frame_id: str) -> tuple[np.ndarray, np.ndarray] | None: ...
    def estimate_stiffness(self, text: str) -> StiffnessEstimate: ...
    def feedback(self, phase: str, state: GraspSnapshot | None) -> None: ...


class TaskFailure(Exception):
    """Ends a goal with a reason; `release` says whether the gripper is opened or held."""

    def __init__(self, reason: str, detail: str = "", release: bool = True):
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason
        self.detail = detail
        self.release = release


class PerceptionStalled(TaskFailure):
    """tracks_lost because no tracked frame arrived at all (perception down), not because the
    object's points left the view: no reason to let go and grasp again."""

    def __init__(self, detail: str):
        super().__init__(R_TRACKS_LOST, detail, release=False)


# A monitor is called every motion tick with the newest state; it returns None to go on,
# MONITOR_DONE to end the motion early, or raises TaskFailure.
MONITOR_DONE = "done"
# Task phases in which the object may be in the hand above the table.
PHASES_CARRYING = ("lift", "transport", "place")
Monitor = Callable[[GraspSnapshot | None], str | None]


class GraspMonitor:
    """Watches controller states: staleness, faults, lost tracks, convergence and slip."""

    def __init__(self, config: TaskConfig, clock: Callable[[], float], start_seq: int):
        self.config = config
        self.clock = clock
        self.start_time = clock()
        self.last_seq = start_seq
        self.last_new_state_time = self.start_time
        self.points_ok_since = self.start_time
        self.gripper_stale_since: float | None = None
        self.converged_count = 0
        self.slip = SlipStreak(config.slip.frames)
        # Set by the task in deformable mode once the slow lift has risen min_converge_lift with
        # the fingers closed (in rigid mode a falling s_f is what closes them).
        self.lifting = False
        self.behind = SlipStreak(config.slip.frames)
        # s_f when the slow lift began (until_converged's first state), at most 1: the squeeze
        # before it shrinks the points across the fingers too, which is no receding.
        self.lift_start_scaling: float | None = None
        self.reference_scaling: float | None = None
        self.states_seen = 0
        self.dissimilarities: list[float] = []
        self.narrowest_width = math.inf  # measured in the slow lift (until_converged)
        self.converged_state: GraspSnapshot | None = None  # the state that ended until_converged

    def _new_state(self, state: GraspSnapshot | None) -> bool:
        if state is None or state.seq == self.last_seq:
            return False
        self.last_seq = state.seq
        self.last_new_state_time = self.clock()
        self.states_seen += 1
        return True

    def check_health(self, state: GraspSnapshot | None) -> bool:
        """Raises on faults, staleness or lost tracks; returns whether state is new."""
        now = self.clock()
        timeouts = self.config.timeouts
        fresh = self._new_state(state)
        limit = timeouts.first_state if self.states_seen == 0 else timeouts.state_stale
        if now - self.last_new_state_time > limit:
            raise TaskFailure(R_STATE_TIMEOUT, f"no controller state for {limit:.1f} s")
        if not fresh:
            return False
        if state.status == GRIPPER_STATE_STALE:
            if self.gripper_stale_since is None:
                self.gripper_stale_since = now
            if now - self.gripper_stale_since > timeouts.state_stale:
                raise TaskFailure(
                    R_FAULT, f"{state.fault} ({now - self.gripper_stale_since:.1f} s)"
                )
            return True
        self.gripper_stale_since = None
        tracking_problem = state.status in TRACKING_STATUSES
        if state.phase == PHASE_FAULT and not tracking_problem:
            raise TaskFailure(R_FAULT, state.fault or state.status or "fault")
        finite = all(math.isfinite(v) for v in (state.scaling_factor, state.commanded_width))
        points_ok = state.valid_points >= self.config.min_points and finite
        if points_ok and state.phase != PHASE_FAULT:
            self.points_ok_since = now
        elif state.phase != PHASE_WAITING and now - self.points_ok_since > timeouts.tracks_lost:
            raise TaskFailure(
                R_TRACKS_LOST,
                f"{state.valid_points} valid points for {now - self.points_ok_since:.2f} s "
                f"({state.fault or state.status or 'no status'})",
            )
        return True

    def until_converged(self, state: GraspSnapshot | None) -> str | None:
        if not self.check_health(state):
            return None
        if math.isfinite(state.dissimilarity):
            self.dissimilarities.append(state.dissimilarity)
        if math.isfinite(state.measured_width):
            self.narrowest_width = min(self.narrowest_width, state.measured_width)
        # Rising with the hand, a held object keeps its image size; one left behind recedes. While
        # D tracks D_ref the law tightens on it (D_ref grows with 1 - s_f); once the view change
        # lifts D well above D_ref, the law opens instead: the object stays behind, a slip. So
        # it does when the law may squeeze no more (its max_squeeze floor) and s_f still falls.
        # The fall counts from the lift's start: a squeezed ball's points had already closed up
        # across the fingers by 3-4 % before it, and held balls read as left behind. Never from
        # above 1 (noise, the filter's lag): the rule is then no stricter than from G0. At the
        # squeeze floor the fall must be deeper (behind_limited_drop): balls rising with the hand
        # but slid a few mm into the pads read s_f 0.84-0.88 of the lift's start; one left
        # behind keeps receding as the hand rises.
        sf, d, d_ref = state.scaling_factor, state.dissimilarity, state.reference_dissimilarity
        if self.lift_start_scaling is None and math.isfinite(sf) and sf > 0:
            self.lift_start_scaling = min(1.0, sf)
        receded = sf / self.lift_start_scaling if self.lift_start_scaling else math.nan
        slip = self.config.slip
        too_low = self.lifting and (
            (receded < 1.0 - slip.drop and d > slip.behind_d_ratio * d_ref)
            or (receded < 1.0 - slip.behind_limited_drop and state.squeeze_limited)
        )
        limit = ", at the squeeze limit" if state.squeeze_limited else ""
        detail = (
            f"the object stayed behind in the slow lift (s_f {sf:.3f}, {receded:.3f} of its "
            f"value when the lift began, D {d:.0f}/{d_ref:.0f}{limit})"
        )
        self.behind.update(too_low, detail)
        if state.phase == PHASE_CONVERGED:
            self.converged_count += 1
            if self.converged_count >= self.config.converged_frames:
                self.reference_scaling = state.scaling_factor
                self.converged_state = state
                return MONITOR_DONE
        else:
            self.converged_count = 0
        return None

    def watch_slip(self, state: GraspSnapshot | None) -> str | None:
        """After convergence: the scaling factor falling again means slip or a drop."""
        if not self.check_health(state):
            return None
        if math.isfinite(state.dissimilarity):
            self.dissimilarities.append(state.dissimilarity)
        reference = self.reference_scaling
        if reference is None or not math.isfinite(reference):
            self.reference_scaling = reference = state.scaling_factor
        sf = state.scaling_factor
        too_low = sf < reference - self.config.slip.drop
        self.slip.update(too_low, f"scaling factor fell from {reference:.3f} to {sf:.3f}")
        return None


class PickAndPlaceTask:
    """Runs one PickAndPlace goal to completion through TaskInterfaces."""

    def __init__(
        self,
        config: TaskConfig,
        io: TaskInterfaces,
        store: CalibrationStore | None = None,
        prior: StiffnessPrior | None = None,
    ):
        self.config = config
        self.io = io
        self.store = store
        self.prior = prior
        self._deadline = math.inf
        self._result = TaskResult()
        self._phase = ""
        self._monitor: GraspMonitor | None = None
        self._controller_active = False
        self._perception_active = False
        self._moved = False
        self._params_to_restore: set[str] = set()  # controller params set, kept across goals
        self.tcp_offset = config.tcp_offset

    # ----- helpers -----
    def _enter(self, phase: str) -> None:
        self._phase = phase
        self._result.phases.append((phase, self.io.now()))
        self.io.feedback(phase, self.io.grasp_state())

    def _check_interrupts(self) -> None:
        if self.io.is_preempted():
            raise TaskFailure(R_PREEMPTED, f"during {self._phase}")
        if self.io.now() > self._deadline:
            raise TaskFailure(R_TIMEOUT, f"goal exceeded {self.config.timeouts.total:.0f} s")

    def _hand_pose_for(self, footprint: Pose, height: float) -> Pose:
        """Hand pose that puts the grasp point `height` above a table footprint."""
        tcp = footprint.position + [0.0, 0.0, height]
        return hand_pose_for_tcp(tcp, self._orientation, self.tcp_offset)

    def _move(self, goal: Pose, speed: float, monitor: Monitor | None = None) -> str:
        """Streams equilibrium poses along a line; 'done' if the monitor ended it early."""
        if problem := self.config.workspace.outside(tcp_of_hand(goal, self.tcp_offset)):
            # Held, arm stopped where it is: releasing could drop the object, retreating go out.
            message = f"{self._phase}: hand target outside the workspace ({problem})"
            raise TaskFailure(R_WORKSPACE, message, release=False)
        start = self.io.hand_pose() or self._last_command
        period = 1.0 / self.config.rate_hz
        line = straight_line(start, goal, speed, self.config.rate_hz, self.config.acceleration)
        for waypoint in line:
            self._check_interrupts()
            self.io.command_pose(waypoint)
            self._moved = True
            self._last_command = waypoint
            if monitor is not None and monitor(self.io.grasp_state()) == MONITOR_DONE:
                return MONITOR_DONE
            self.io.sleep(period)
        settle_end = self.io.now() + self.config.timeouts.settle
        while True:
            self._check_interrupts()
            if monitor is not None and monitor(self.io.grasp_state()) == MONITOR_DONE:
                return MONITOR_DONE
            pose = self.io.hand_pose()
            if pose is not None and pose.distance_to(goal) <= self.config.position_tolerance:
                return "reached"
            if self.io.now() > settle_end:
                where = "unknown" if pose is None else f"{pose.distance_to(goal) * 1000:.0f} mm"
                raise TaskFailure(R_MOTION, f"{self._phase}: hand did not reach target ({where})")
            self.io.command_pose(goal)
            self.io.sleep(period)

    def _hold_for(self, seconds: float, monitor: Monitor) -> str | None:
        end = self.io.now() + seconds
        period = 1.0 / self.config.rate_hz
        while self.io.now() < end:
            self._check_interrupts()
            if monitor(self.io.grasp_state()) == MONITOR_DONE:
                return MONITOR_DONE
            self.io.sleep(period)
        return None

    def _open_gripper(self) -> None:
        limits = self.config.gripper
        if limits.home_before_first_goal and not self.io.gripper_homed:
            ok, error = self.io.gripper_home(self.config.timeouts.homing)
            if not ok:
                raise TaskFailure(R_GRIPPER, f"homing failed: {error}", release=False)
        ok, error = self.io.gripper_move(
            limits.open_width, limits.open_speed, self.config.timeouts.gripper
        )
        if not ok:
            raise TaskFailure(R_GRIPPER, f"open failed: {error}", release=False)

    def _stop_controller(self, hold: bool) -> None:
        if not self._controller_active:
            return
        self._controller_active = False
        self.io.controller_stop() if hold else self.io.controller_reset()

    def _stop_perception(self) -> None:
        if self._perception_active:
            self._perception_active = False
            self.io.perception_stop()

    def _check_not_empty(self) -> None:
        width = self._result.final_width
        if math.isfinite(width) and width <= self.config.empty_grasp_width:
            raise TaskFailure(R_EMPTY, f"fingers closed to {width * 1000:.1f} mm: nothing held")

    def _record_width(self) -> None:
        width = self.io.gripper_width()
        state = self.io.grasp_state()
        if width is None and state is not None:
            width = state.measured_width
        if width is not None and math.isfinite(width):
            self._result.final_width = float(width)

    # ----- goal -----
    def run(self, goal: Goal) -> TaskResult:
        self._result = TaskResult()
        self._controller_active = self._perception_active = self._moved = False
        self._regrasp_window: dict[str, float] = {}  # w_min, max_contact_width set this goal
        self._held_watch: HeldObjectWatch | None = None  # the slip watch of the current grasp
        self._deadline = self.io.now() + self.config.timeouts.total
        try:
            self._run(goal)
            self._result.success = True
            self._result.reason = R_OK
        except TaskFailure as failure:
            self._result.success = False
            self._result.reason = str(failure)
            self._safe_stop(failure)
        finally:
            # Never while the law runs: a higher floor would open the fingers on the object.
            if not self._controller_active:
                self._restore_controller_params()  # failures are retried at the next goal
        self._enter("done" if self._result.success else "failed")
        return self._result

    def _safe_stop(self, failure: TaskFailure) -> None:
        """Leaves the hardware safe: held (law stopped, width kept) or released and retreated.
        Whatever the failure, an object carried off the table is held, never dropped."""
        if not failure.release or self._phase in PHASES_CARRYING:
            self._stop_controller(hold=True)
            self._stop_perception()
            self._record_width()
            pose = self.io.hand_pose()
            if pose is not None and self._moved:
                self.io.command_pose(pose)  # stop the arm where it is
            return
        self._stop_controller(hold=False)
        self._stop_perception()
        if failure.reason == R_PREEMPTED:
            return
        self._deadline = self.io.now() + 4 * self.config.timeouts.gripper + 30.0
        try:
            limits = self.config.gripper
            self.io.gripper_move(limits.open_width, limits.open_speed, self.config.timeouts.gripper)
            pose = self.io.hand_pose()
            if pose is not None:
                self._move(
                    pose.translated(dz=self.config.retreat_height), self.config.speeds.retreat
                )
        except TaskFailure:
            pass  # already failing; the first reason is the one reported

    def _run(self, goal: Goal) -> None:
        config, io = self.config, self.io
        try:
            object_text = normalize_object_text(goal.prompt)
        except ValueError as error:
            raise TaskFailure(R_BAD_GOAL, str(error), release=False) from error
        if goal.mode_override not in (MODE_AUTO, MODE_DEFORMABLE, MODE_RIGID):
            raise TaskFailure(R_BAD_GOAL, f"unknown mode_override {goal.mode_override}", False)
        place = goal.place_pose or config.place_pose
        for name, pose in (("pick_pose", goal.pick_pose), ("place_pose", goal.place_pose)):
            if pose is not None and (problem := config.workspace.outside(pose.position)):
                raise TaskFailure(R_BAD_GOAL, f"{name} outside the workspace ({problem})", False)

        self._enter("open")
        io.controller_reset()
        if unrestored := self._restore_controller_params():
            raise TaskFailure(
                R_CONTROLLER,
                f"could not restore the controller's {', '.join(unrestored)} after the last goal",
                release=False,
            )
        self._open_gripper()
        start = self._wait_hand_pose()
        footprint = goal.pick_pose or config.pick_pose
        base = start.orientation if config.keep_start_orientation else config.hand_orientation
        # The pick pose's heading (yaw) turns the hand about the vertical (elongated objects).
        self._orientation = turned_about_vertical(base, yaw_of(footprint.orientation))
        self._last_command = start
        height = config.grasp_height_for(object_text)
        pick = self._hand_pose_for(footprint, height)

        self._enter("approach")
        approach = pick.translated(dz=config.approach_height)
        self._move(approach, config.speeds.approach)
        if config.center_on_object:
            footprint = self._locate_object(goal.prompt, object_text, footprint, approach)
            pick = self._hand_pose_for(footprint, height)
            self._move(pick.translated(dz=config.approach_height), config.speeds.approach)
        self._enter("descend")
        self._move(pick, config.speeds.descend)

        if config.grasp_method != "visual":
            if goal.calibrate:
                raise TaskFailure(R_BAD_GOAL, "calibration needs the visual grasp method")
            self._baseline_grasp(object_text)
            self._lift(pick, None)
            self._transport_and_place(place, pick, height, None)
            return

        self._enter("mode")
        mode, d_choice = self._choose_mode(goal, object_text)
        if goal.calibrate:
            # The trial ramps the controller's configured D_min; 0 = no per-grasp override.
            self._set_controller_param("d_min", config.calibration.start_d_min, R_CALIBRATION)
            monitor = self._start_grasp(goal.prompt, mode, object_text, 0.0)
            try:
                self._calibration_trial(object_text, pick, monitor)
            finally:
                self._stop_controller(hold=True)
                self._restore_controller_params()  # the configured D_min for the lift
            slip_monitor = self._slip_monitor(monitor)
            self._lift(pick, slip_monitor)
            self._transport_and_place(footprint, pick, height, slip_monitor)  # put back
            return

        d_min = d_choice.d_min
        while True:
            monitor = self._start_grasp(goal.prompt, mode, object_text, d_min)
            try:
                self._grasp_while_lifting(mode, pick, monitor)
                self._reclose_after_reopening(mode, monitor)
                slip_monitor = self._slip_monitor(monitor)
                self._lift(pick, slip_monitor)
                break
            except TaskFailure as failure:
                if not self._may_grasp_again(failure):
                    raise
                slipped = str(failure)
            # Slipped while lifting off (or lost in the slow lift): let go, back down and grasp
            # again, firmer.
            self._release_for_regrasp(pick)
            d_min *= config.regrasp.d_min_factor
            self._set_regrasp_squeeze_bound()
            self._set_regrasp_width_window(mode, monitor.narrowest_width)
            self._result.regrasps += 1
            self._result.d_min = d_min
            self._add_detail(f"grasped again after: {slipped}")  # each grasp's notes kept
        self._transport_and_place(place, pick, height, slip_monitor)

    def _may_grasp_again(self, failure: TaskFailure) -> bool:
        """A slip in the slow lift, the lift off the table or the lift_hold at its top, and
        (regrasp.after_tracks_lost) lost tracks there too. In the grasp phase the failure would
        open the fingers anyway (a can whose points were all lost in the slow lift, 18 mm of
        slip, was let go and the goal ended tracks_lost). In the lift, deformable mode: a held
        object keeps its place in the wrist camera's view, so points lost there mostly mean it
        fell (a croissant, benchmark seed 10017, fell from the pads 0.3-0.5 s after the lift
        without the slip watch seeing its points move)."""
        regrasp = self.config.regrasp
        if not self._regrasps_left():
            return False
        if failure.reason == R_SLIP:
            return True
        if failure.reason != R_TRACKS_LOST or not regrasp.after_tracks_lost:
            return False
        if self._phase == "grasp":
            return True
        # Soft objects only (one still held falls at most lift_height onto the table; a rigid
        # one is kept in the hand), and not when perception stopped publishing.
        deformable = self._result.mode == MODE_NAMES[MODE_DEFORMABLE]
        return self._phase == "lift" and deformable and not isinstance(failure, PerceptionStalled)

    def _regrasps_left(self) -> bool:
        return self._result.regrasps < self.config.regrasp.attempts

    def _start_grasp(self, prompt: str, mode: int, object_text: str, d_min: float) -> GraspMonitor:
        """Arms the controller (from open), starts perception; phase grasp with a new monitor."""
        config, io = self.config, self.io
        self._enter("detect")
        ok, message = io.controller_start(mode, object_text, d_min, config.gripper.open_width)
        if not ok:
            raise TaskFailure(R_CONTROLLER, f"start failed: {message}")
        self._controller_active = True
        start_seq = state.seq if (state := io.grasp_state()) is not None else -1
        ok, message, _ = io.perception_start(prompt, config.timeouts.perception_start)
        if not ok:
            raise TaskFailure(R_NOT_DETECTED, message)
        self._perception_active = True
        self._enter("grasp")
        self._monitor = GraspMonitor(config, io.now, start_seq)
        return self._monitor

    def _slip_monitor(self, monitor: GraspMonitor) -> Monitor:
        """Slip watch for the lift and transport (law stopped and width held by default)."""
        self._held_watch = None
        if self._controller_active and not self.config.hold_after_converged:
            return monitor.watch_slip  # the law runs on: its own scaling factor
        # Width held from here on; slip is watched on the tracked points directly.
        self._stop_controller(hold=True)
        watch = self._held_watch = HeldObjectWatch(self.config, self.io.now)
        watch.update(self.io.tracked_points())

        def slip_monitor(_state):
            # A swing or a slide in the lift or its hold is a slip. The transport's accelerations
            # swing and turn a held object about the pads: points of held ones moved 0.50-0.53 x
            # their spread there (stop 30-31 bags, held in the ground truth).
            watch.update(self.io.tracked_points(), in_lift=self._phase == "lift")

        return slip_monitor

    def _reclose_after_reopening(self, mode: int, monitor: GraspMonitor) -> None:
        """Deformable, width held: the slow lift drags the object's surface with the pads, D
        climbs far above D_ref and the law opens (stop 30: croissants that fell in the lift's
        hold or the transport were held 2.7-2.8 mm wider than their narrowest, at 39-40 mm).
        Before the fast lift the fingers go back to the narrowest width of the slow lift, a
        squeeze the object already bore there (config reclose)."""
        params, state = self.config.reclose, monitor.converged_state
        if mode != MODE_DEFORMABLE or params.d_ratio <= 0 or state is None:
            return
        if not self.config.hold_after_converged:
            return  # the law runs on and would open again
        narrowest, held = monitor.narrowest_width, state.measured_width
        pushed_open = state.dissimilarity > params.d_ratio * state.reference_dissimilarity
        if not (pushed_open and math.isfinite(narrowest) and math.isfinite(held)):
            return
        limits = self.config.gripper
        target = min(max(narrowest, limits.min_width), limits.max_width)
        if held - target <= params.min_gap:
            return
        self._stop_controller(hold=True)
        ok, error = self.io.gripper_move(target, params.speed, self.config.timeouts.gripper)
        note = f"closed from {held * 1000:.1f} to {target * 1000:.1f} mm before the lift"
        self._add_detail(note if ok else f"{note} failed ({error}), held as it was")
        self._record_width()

    def _add_detail(self, note: str) -> None:
        detail = self._result.reason_detail
        self._result.reason_detail = f"{detail}; {note}" if detail else note

    def _set_regrasp_squeeze_bound(self) -> None:
        """A first grasp held at the squeeze floor may have been too gentle to lift the object
        (a croissant needs ~30 % of its width): later grasps use regrasp.max_squeeze where that
        is looser than the controller's own bound. Set while the law is stopped; restored when
        the task ends."""
        bound = self.config.regrasp.max_squeeze
        if bound <= 0 or "max_squeeze" in self._params_to_restore:
            return
        configured = self._controller_param("max_squeeze")
        if configured <= 0 or configured >= bound:
            return  # unbounded (0) or already as loose: a later grasp never gets a tighter floor
        self._set_controller_param("max_squeeze", bound)

    def _set_regrasp_width_window(self, mode: int, held: float) -> None:
        """Deformable: the next grasp closes at most regrasp.max_extra_squeeze beyond the
        narrowest width the grasp before measured in its slow lift (`held`; inf when none) and,
        after contact, holds at least regrasp.min_extra_squeeze tighter than it. A later
        grasp's contact can come late (a croissant's D barely rose), and the squeeze bound
        relative to it let one held at 47 mm be closed to 23 mm. Not the width it ended at:
        a croissant squeezed to 44 mm that the law re-opened to 47.6 mm as it stayed behind was
        then held at 40.5 mm by the second grasp and slid out again. The cap: D of a second
        grasp is measured from a new G0, and a croissant's reached the raised D_ref at the width
        the first grasp slipped at. A third grasp moves the window on from the second's width
        (a croissant held at the first window's cap, 38.4 mm, stayed behind again); it only
        ever moves tighter. Through the controller's w_min and max_contact_width, restored at
        the end."""
        if mode != MODE_DEFORMABLE or not math.isfinite(held):
            return
        regrasp, window = self.config.regrasp, self._regrasp_window
        w_min = self._controller_param("w_min")  # the configured value, also after a set
        if regrasp.max_extra_squeeze > 0:
            floor = max(held * (1.0 - regrasp.max_extra_squeeze), w_min)
            if floor < window.get("w_min", math.inf) and (floor > w_min or "w_min" in window):
                self._set_controller_param("w_min", floor)
                window["w_min"] = floor
        if regrasp.min_extra_squeeze > 0:
            cap = held * (1.0 - regrasp.min_extra_squeeze)
            configured = self._controller_param("max_contact_width")
            looser = configured > 0 and cap >= configured
            if cap > w_min and not looser and cap < window.get("max_contact_width", math.inf):
                self._set_controller_param("max_contact_width", cap)
                window["max_contact_width"] = cap

    def _controller_param(self, name: str) -> float:
        value = self.io.controller_get_param(name)
        if value is None or not math.isfinite(value):
            raise TaskFailure(R_CONTROLLER, f"could not read the controller's {name}")
        return value

    def _set_controller_param(self, name: str, value: float, reason: str = R_CONTROLLER) -> None:
        """Restored when the goal ends, or at the start of the next one if that failed."""
        self._params_to_restore.add(name)  # restore even if the reply to the set was lost
        ok, message = self.io.controller_set_param(name, value)
        if not ok:
            raise TaskFailure(reason, f"could not set {name}: {message}")

    def _restore_controller_params(self) -> list[str]:
        """Restores the parameters this or an earlier goal set; returns those that failed,
        which stay pending."""
        for name in sorted(self._params_to_restore):
            if self.io.controller_set_param(name, None)[0]:
                self._params_to_restore.discard(name)
        return sorted(self._params_to_restore)

    def _release_for_regrasp(self, pick: Pose) -> None:
        """After a slip in the lift: law and tracking stopped, fingers opened where the hand is
        (an object left behind rests on the table; one slipping out falls the few cm it was
        raised, which beats pressing it into the table with closed fingers), back down to the
        grasp pose; the next grasp detects the object afresh."""
        self._enter("regrasp")
        self._stop_controller(hold=True)
        self._stop_perception()
        self.io.controller_reset()
        self._open_gripper()
        self._record_width()
        self._move(pick, self.config.speeds.descend)

    def _locate_object(
        self, prompt: str, object_text: str, footprint: Pose, approach: Pose
    ) -> Pose:
        """Footprint under the object the wrist camera sees from the approach height: the tracked
        points are triangulated from two views, the second after moving the hand
        locate_baseline along the finger axis (the object's image then moves across the pads'
        direction, in which the wrist camera sits beside them). Tracking is stopped again (the
        grasp detects afresh)."""
        config, io = self.config, self.io
        self._enter("locate")
        try:
            fingers = finger_axis_on_table(self._orientation)
        except ValueError as error:
            raise TaskFailure(R_BAD_GOAL, f"cannot locate the object: {error}") from error
        # The camera at rest for the detection and the first view: the arm still settling from
        # the approach moved the points 2-4 px per frame, and LK dropped one of the bottle's.
        self._hold_for(config.dwell_settle, lambda _state: None)
        before_seq = self._points_seq()
        ok, message, _ = io.perception_start(prompt, config.timeouts.perception_start)
        if not ok:
            raise TaskFailure(R_NOT_DETECTED, message)
        self._perception_active = True
        try:
            first, first_camera = self._located_view(before_seq)
            dx, dy = config.locate_baseline * fingers
            self._move(approach.translated(dx=float(dx), dy=float(dy)), config.speeds.approach)
            self._hold_for(config.dwell_settle, lambda _state: None)  # the camera at rest
            second, second_camera = self._located_view(self._points_seq())
        finally:
            self._stop_perception()
        if second.epoch != first.epoch or second.visible.shape != first.visible.shape:
            raise TaskFailure(R_NOT_DETECTED, "tracking restarted between the two locating views")
        table_z = footprint.position[2] - config.position_tolerance
        camera_z = min(first_camera[1][2, 3], second_camera[1][2, 3])
        centre, points = locate_from_two_views(
            (first.pixels, first.visible, *first_camera),
            (second.pixels, second.visible, *second_camera),
            config.locate_min_parallax,
            (table_z, camera_z),
        )
        if len(points) < config.min_points:
            raise TaskFailure(
                R_NOT_DETECTED,
                f"only {len(points)} tracked points triangulated between the table and the "
                f"camera from the two views (min_points {config.min_points})",
            )
        centre[:2] = away_from_camera_side(
            centre[:2],
            approach.position[:2],
            first_camera[1][:2, 3],
            fingers,
            config.camera_side_bias_for(object_text),
        )
        self._result.located_point = tuple(float(v) for v in centre)
        self._result.located_points = len(points)
        offset = centre[:2] - footprint.position[:2]
        distance = float(np.hypot(*offset))
        if distance > config.max_center_offset:
            raise TaskFailure(
                R_NOT_DETECTED,
                f"object seen {distance * 1000:.0f} mm from the pick pose "
                f"(max_center_offset {config.max_center_offset * 1000:.0f} mm)",
            )
        if config.center_axes == "fingers":
            offset = float(np.dot(offset, fingers)) * fingers
        return footprint.translated(dx=float(offset[0]), dy=float(offset[1]))

    def _points_seq(self) -> int:
        frame = self.io.tracked_points()
        return frame.seq if frame is not None else -1

    def _located_view(self, after_seq: int) -> tuple[TrackedFrame, tuple]:
        """First tracked frame newer than after_seq with min_points visible, and its camera."""
        config, io = self.config, self.io
        found: list[TrackedFrame] = []

        def fresh_points(_state):
            frame = io.tracked_points()
            if frame is None or frame.seq <= after_seq:
                return None
            if int(np.count_nonzero(frame.visible)) < config.min_points:
                return None
            found.append(frame)
            return MONITOR_DONE

        if self._hold_for(config.timeouts.locate, fresh_points) != MONITOR_DONE:
            raise TaskFailure(R_NOT_DETECTED, "no tracked points to locate the object")
        frame = found[-1]
        model = io.camera_model(frame.frame_id)
        if model is None:
            raise TaskFailure(
                R_NOT_DETECTED,
                f"cannot locate the object: no camera model (camera_info, tf of "
                f"'{frame.frame_id}')",
            )
        return frame, model

    def _grasp_while_lifting(self, mode: int, pick: Pose, monitor: GraspMonitor) -> None:
        """Deformable: dwell until squeezed; then the law runs while the arm lifts slowly."""
        config, io = self.config, self.io
        if mode == MODE_DEFORMABLE:
            self._hold_for(config.grasp_dwell_max, self._width_settled(monitor))
        top = pick.translated(dz=config.grasp_lift_max)
        grasp_start_z = (io.hand_pose() or self._last_command).position[2]

        fingers = FingerWatch(config)
        contact_pause = mode == MODE_RIGID and config.rigid_contact_dwell > 0
        pausing = False

        def grasped(state):
            monitor.check_health(state)
            if state is not None and (state.gripper_grasped or not state.gripper_contact):
                return MONITOR_DONE
            return None

        def converged_while_lifting(state):
            nonlocal pausing
            pose = io.hand_pose() or self._last_command
            lifted = pose.position[2] - grasp_start_z >= config.min_converge_lift
            closed = state is not None and fingers.update(io.now(), state)
            monitor.lifting = lifted and closed and mode == MODE_DEFORMABLE
            if contact_pause and state is not None and state.gripper_contact:
                pausing = not state.gripper_grasped  # the grasp goal is on its way
                if pausing:
                    return MONITOR_DONE
            done = monitor.until_converged(state)
            # A steady s_f while the fingers are still open or travelling is no grasp (the arm
            # hesitating is enough for it): the fingers must be closed and at rest.
            if not (lifted and closed and (fingers.reached(state) or fingers.still())):
                monitor.converged_count = 0
                return None
            return done

        while True:
            pausing = False
            if self._move(top, config.speeds.grasp_lift, converged_while_lifting) != MONITOR_DONE:
                self._check_followed_in_slow_lift(mode)
                if (
                    self._hold_for(config.timeouts.converge, converged_while_lifting)
                    != MONITOR_DONE
                ):
                    raise TaskFailure(R_NOT_CONVERGED, "the grasp law did not converge")
            if not pausing:
                break
            # Arm still until the grasp goal succeeded (a steady s_f here is no convergence).
            contact_pause = False
            self._hold_for(config.rigid_contact_dwell, grasped)
            monitor.converged_count = 0
        self._record_width()
        self._check_not_empty()

    def _check_followed_in_slow_lift(self, mode: int) -> None:
        """Deformable, at the top of the slow lift without convergence: the object did not
        follow the hand (croissants whose pads had slid off them converged there, the arm
        still, and the hand lifted nothing), so grasp again while attempts remain; the last
        attempt waits for convergence there as before."""
        if mode != MODE_DEFORMABLE or not self.config.regrasp.after_slow_lift_top:
            return
        if not self._regrasps_left():
            return
        lift_mm = self.config.grasp_lift_max * 1000
        raise TaskFailure(R_SLIP, f"not converged in {lift_mm:.0f} mm of slow lift")

    def _lift(self, pick: Pose, slip_monitor) -> None:
        self._enter("lift")
        current = self.io.hand_pose() or self._last_command
        lift_z = pick.position[2] + self.config.lift_height
        self._move(
            current.translated(dz=lift_z - current.position[2]),
            self.config.speeds.lift,
            slip_monitor,
        )
        if self.config.lift_hold > 0:
            # The whole weight now hangs on the pads: a slip starting here is still grasped again
            # (the baselines hold too, without a watch, so that every method moves alike).
            self._hold_for(self.config.lift_hold, slip_monitor or (lambda _state: None))
            self._hold_until_held_object_seen(slip_monitor)

    def _hold_until_held_object_seen(self, slip_monitor) -> None:
        """The transport starts with the held object in view. Where the newest frame showed too
        few of its points, the hold goes on until one shows them again or the watch calls them
        lost (after timeouts.tracks_lost), in the lift, where a soft object is grasped again: a
        croissant that slid out of the pads in the hold's last 0.5 s (benchmark seed 13017,
        stop 34) was called lost 0.4 s into the transport, and that ended the goal."""
        watch, period = self._held_watch, 1.0 / self.config.rate_hz
        while watch is not None and slip_monitor is not None and not watch.newest_frame_judged:
            self._check_interrupts()
            slip_monitor(self.io.grasp_state())
            self.io.sleep(period)

    def _transport_and_place(self, place: Pose, pick: Pose, height: float, slip_monitor) -> None:
        config, io = self.config, self.io
        lift_z = pick.position[2] + config.lift_height
        self._enter("transport")
        place = self._hand_pose_for(place, height)
        above_place = place.translated(dz=max(config.approach_height, config.lift_height))
        above_place.position[2] = max(above_place.position[2], lift_z)
        self._move(above_place, config.speeds.transport, slip_monitor)

        self._enter("place")
        self._move(
            place.translated(dz=config.place_clearance),
            config.speeds.place,
            self._placing_monitor(slip_monitor),
        )
        self._record_width()
        self._stop_controller(hold=True)
        self._stop_perception()

        self._enter("release")
        io.controller_reset()
        self._open_gripper()
        self._enter("retreat")
        self._move(place.translated(dz=config.retreat_height), config.speeds.retreat)

    def _placing_monitor(self, slip_monitor) -> Monitor | None:
        """A slip or lost tracks seen in the place descent do not stop the arm there: putting the
        object down is the best recovery (a mozzarella sliding slowly, 10 mm in 4 s, was stopped
        and held 28 mm above the table; a paper towel roll held still lost 2 of its 4 points
        there and was held 46 mm up). reason_detail (logged by the server) says which; other
        failures stop as before."""
        if slip_monitor is None:
            return None
        notes = {R_SLIP: "slipped while placing", R_TRACKS_LOST: "tracks lost while placing"}

        def placing(state):
            try:
                return slip_monitor(state)
            except TaskFailure as failure:
                label = notes.get(failure.reason)
                if label is None:
                    raise
                if label not in self._result.reason_detail:
                    self._add_detail(f"{label} ({failure.detail})")
                return None

        return placing

    def _width_settled(
        self, monitor: GraspMonitor, fingers: FingerWatch | None = None, near_reference=True
    ) -> Monitor:
        """Monitor that ends once the fingers have closed from open and stopped, by default with
        D near its reference or the law held at its squeeze floor (the object squeezed before
        the lift, as far as the law may; a hand resting between slow commands or fingers only
        touching the object do not end it)."""
        config = self.config
        fingers = fingers or FingerWatch(config)

        def settled(state: GraspSnapshot | None) -> str | None:
            if not monitor.check_health(state) or not fingers.update(self.io.now(), state):
                return None
            reference = state.reference_dissimilarity
            near = reference > 0 and state.dissimilarity >= config.dwell_reference * reference
            if near_reference and not (near or state.squeeze_limited):
                return None
            return MONITOR_DONE if fingers.still() else None

        return settled

    def _baseline_grasp(self, object_text: str) -> None:
        """Benchmark baselines: close to a fixed width, or grasp with a force threshold."""
        config, base = self.config, self.config.baseline
        self._result.mode = config.grasp_method
        self._enter("grasp")
        if config.grasp_method == "fixed_width":
            ok, error = self.io.gripper_move(
                base.fixed_width, base.close_speed, config.timeouts.gripper
            )
            # A move blocked by the object ends unsuccessful yet holds it: that is the baseline.
            if not ok:
                self._result.reason_detail = error
        else:
            ok, error = self.io.gripper_grasp(
                config.gripper.min_width,
                base.epsilon,
                base.close_speed,
                base.force,
                config.timeouts.gripper,
            )
            if not ok:
                raise TaskFailure(R_GRIPPER, f"grasp failed: {error}")
        self.io.sleep(base.hold_time)
        self._record_width()
        self._check_not_empty()

    def _wait_hand_pose(self) -> Pose:
        end = self.io.now() + self.config.timeouts.service
        while True:
            pose = self.io.hand_pose()
            if pose is not None:
                return pose
            if self.io.now() > end:
                raise TaskFailure(R_NO_HAND_POSE, "no hand pose (tf / joint states)", False)
            self._check_interrupts()
            self.io.sleep(0.05)

    def _choose_mode(self, goal: Goal, object_text: str):
        result = self._result
        estimate = self.io.estimate_stiffness(object_text)
        youngs = None
        if estimate.success and math.isfinite(estimate.youngs_modulus_gpa):
            youngs = estimate.youngs_modulus_gpa
            result.youngs_modulus_gpa = youngs
        if goal.calibrate:
            mode = MODE_DEFORMABLE  # the trial ramps the deformable law's reference
        elif goal.mode_override != MODE_AUTO:
            mode = goal.mode_override
        elif estimate.success and estimate.mode in ("deformable", "rigid"):
            mode = MODE_DEFORMABLE if estimate.mode == "deformable" else MODE_RIGID
        else:
            raise TaskFailure(R_STIFFNESS, estimate.message or "no stiffness estimate")
        result.mode = MODE_NAMES[mode]
        choice = resolve_d_min(
            object_text, self.store, self.prior, youngs, self.config.default_d_min
        )
        if not goal.calibrate:
            result.d_min, result.d_min_source = choice.d_min, choice.source
        return mode, choice

    def _calibration_trial(self, object_text: str, pick: Pose, monitor: GraspMonitor) -> None:
        """The paper's initial upward trial with the deformable law: the fingers close onto the
        object at the smallest D_ref, then the arm lifts slowly while the controller's D_min (and
        with it D_ref) ramps up, so the squeeze grows gradually. D_min is D over the first window
        in which the object follows the hand (s_f steady after a minimal lift); the width is
        held from there on."""
        config, io, params = self.config, self.io, self.config.calibration
        self._enter("calibrate")
        fingers = FingerWatch(config)
        # Arm still: the law closes the fingers onto the object at the smallest D_ref, so that
        # D does not pick up the view change of an object left behind by the lift.
        touching = self._width_settled(monitor, fingers, near_reference=False)
        self._hold_for(config.grasp_dwell_max, touching)
        start_time = io.now()
        start_z = (io.hand_pose() or self._last_command).position[2]
        recent: collections.deque[tuple[float, float]] = collections.deque(maxlen=params.window)
        last_update = start_time
        found = None

        def ramp_until_lifted(state: GraspSnapshot | None) -> str | None:
            nonlocal last_update, found
            now = io.now()
            if now - last_update >= params.ramp_period:
                level = params.start_d_min + params.d_min_rate * (now - start_time)
                self._set_controller_param("d_min", level, R_CALIBRATION)
                last_update = now
            if not monitor.check_health(state):
                return None
            closed = fingers.update(now, state)
            recent.append((state.scaling_factor, state.dissimilarity))
            pose = io.hand_pose() or self._last_command
            if not (closed and pose.position[2] - start_z >= params.min_lift):
                return None
            scaling = [sf for sf, _ in recent]
            if len(recent) < params.window or max(scaling) - min(scaling) > params.lift_sf_spread:
                return None
            found = stabilised_value(
                [d for _, d in recent], params.window, params.max_relative_spread
            )
            return MONITOR_DONE if found else None

        top = pick.translated(dz=config.grasp_lift_max)
        if self._move(top, config.speeds.grasp_lift, ramp_until_lifted) != MONITOR_DONE:
            if self._hold_for(params.timeout, ramp_until_lifted) != MONITOR_DONE:
                raise TaskFailure(R_CALIBRATION, "the object was not lifted during the trial")
        self._stop_controller(hold=True)
        self._record_width()
        self._check_not_empty()
        d_min, spread = found
        if d_min > params.max_d_min:
            raise TaskFailure(
                R_CALIBRATION,
                f"stabilised D {d_min:.1f} above max_d_min {params.max_d_min:.0f} "
                "(tracking unreliable); not stored",
            )
        if self.store is None:
            raise TaskFailure(R_CALIBRATION, "no calibration store configured")
        try:
            self.store.store(object_text, d_min, samples=params.window, spread=spread)
        except (OSError, ValueError) as error:
            raise TaskFailure(R_CALIBRATION, f"could not save: {error}") from error
        self._result.d_min, self._result.d_min_source = d_min, SOURCE_CALIBRATION
