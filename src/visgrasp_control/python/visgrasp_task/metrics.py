"""Per-grasp metrics from recorded samples (ROS-free): the summary.json contract and the audit."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

SUMMARY_KEYS = (
    "object",
    "mode",
    "lifted",
    "placed",
    "max_compression",
    "final_width_m",
    "frames",
    "control_fps",
)


@dataclass
class ObjectSample:
    t: float
    position: tuple[float, float, float]
    height_above_table: float
    lifted: bool
    compression: float  # extent / rest extent (1 = undeformed)
    slip: float
    in_contact: bool
    damaged: bool = False  # the simulator's crush flag (squeeze past the object's limit)
    peak_squeeze: float = math.nan  # the simulator's largest squeeze since reset, every step


@dataclass
class WidthCommand:
    t: float
    kind: str  # "move" or "grasp"
    width: float


@dataclass
class StateSample:
    t: float
    phase: int
    scaling_factor: float
    dissimilarity: float
    reference_dissimilarity: float
    commanded_width: float
    measured_width: float
    squeeze_limited: bool = False  # the law was at its squeeze bound


@dataclass
class PointsSample:
    t: float
    pixels: np.ndarray  # (N, 2) image points
    visible: np.ndarray  # (N,) bool
    epoch: int  # a new G0 starts a new epoch


@dataclass
class TrialRecord:
    """Everything observed during one grasp; filled by the ROS trial runner or from a bag."""

    object_name: str
    object_samples: list[ObjectSample] = field(default_factory=list)
    states: list[StateSample] = field(default_factory=list)
    commands: list[WidthCommand] = field(default_factory=list)
    phases: list[tuple[str, float]] = field(default_factory=list)
    points: list[PointsSample] = field(default_factory=list)  # read from a bag only
    hand_heights: list[tuple[float, float]] = field(default_factory=list)  # (t, arm_pose z)

    def phase_time(self, name: str) -> float | None:
        times = [t for phase, t in self.phases if phase == name]
        return times[0] if times else None


def audit_widths(commands: list[WidthCommand], min_width: float, max_width: float) -> list[str]:
    """Every width sent to the gripper must be finite and within [min_width, max_width]."""
    problems = []
    for command in commands:
        if not math.isfinite(command.width):
            problems.append(f"{command.kind} width {command.width} at t={command.t:.2f}")
        elif not (min_width - 1e-9 <= command.width <= max_width + 1e-9):
            problems.append(
                f"{command.kind} width {command.width:.4f} out of range at {command.t:.2f}"
            )
    return problems


def max_compression(record: TrialRecord) -> float:
    """Largest squeeze as a fraction of the rest extent (0 = none) while in contact."""
    values = [
        1.0 - s.compression
        for s in record.object_samples
        if s.in_contact and math.isfinite(s.compression)
    ]
    return float(max([0.0] + values))


def was_damaged(record: TrialRecord) -> bool:
    return any(s.damaged for s in record.object_samples)


def sim_peak_squeeze(record: TrialRecord) -> float:
    """The simulator's own peak squeeze, the one its damage flag is set by (NaN when no sample
    had it). max_compression only sees the 30 Hz samples and can read just under a limit that a
    physics step between two of them crossed."""
    values = [s.peak_squeeze for s in record.object_samples if math.isfinite(s.peak_squeeze)]
    return float(max(values)) if values else math.nan


def max_slip(record: TrialRecord, start: float | None = None) -> float:
    values = [
        s.slip
        for s in record.object_samples
        if math.isfinite(s.slip) and (start is None or s.t >= start)
    ]
    return float(max([0.0] + values))


def was_lifted(record: TrialRecord, min_height: float = 0.02) -> bool:
    """Lifted: the simulator flagged it lifted, or it rose min_height above the table."""
    return any(s.lifted or s.height_above_table >= min_height for s in record.object_samples)


def was_placed(
    record: TrialRecord, target_xy, tolerance: float, rest_height: float = 0.01
) -> tuple[bool, float]:
    """Placed: it was lifted, ends resting on the table and within tolerance of target_xy."""
    if not record.object_samples or not was_lifted(record):
        return False, math.inf
    last = record.object_samples[-1]
    error = float(np.hypot(last.position[0] - target_xy[0], last.position[1] - target_xy[1]))
    resting = (last.height_above_table <= rest_height) and not last.lifted
    return bool(resting and error <= tolerance), error


def control_stats(record: TrialRecord) -> tuple[int, float]:
    """Frames the law ran (controller states while grasping/converged) and their rate [Hz]."""
    active = [s.t for s in record.states if s.phase in (2, 3)]
    if len(active) < 2:
        return len(active), 0.0
    duration = active[-1] - active[0]
    return len(active), float((len(active) - 1) / duration) if duration > 0 else 0.0


def summary_entry(
    record: TrialRecord, mode: str, final_width: float, target_xy, tolerance: float
) -> dict:
    frames, fps = control_stats(record)
    placed, place_error = was_placed(record, target_xy, tolerance)
    entry = {
        "object": record.object_name,
        "mode": mode,
        "lifted": was_lifted(record),
        "placed": placed,
        "max_compression": round(max_compression(record), 5),
        "final_width_m": round(float(final_width), 5) if math.isfinite(final_width) else None,
        "frames": int(frames),
        "control_fps": round(fps, 2),
    }
    entry["place_error_m"] = round(place_error, 4) if math.isfinite(place_error) else None
    entry["max_slip_m"] = round(max_slip(record, record.phase_time("lift")), 4)
    entry["damaged"] = was_damaged(record)
    peak = sim_peak_squeeze(record)
    entry["sim_peak_squeeze"] = round(peak, 5) if math.isfinite(peak) else None
    return entry
