"""What each grasp phase of a recorded goal ended on: the image signals that the task's slip
rules read (GraspMonitor, HeldObjectWatch) beside the simulator's ground truth, so that a
regrasp call can be checked against whether the object really stayed behind."""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass

import numpy as np

from visgrasp_task.metrics import TrialRecord
from visgrasp_task.state_machine import (
    PHASE_CONVERGED,
    PHASE_GRASPING,
    axis_extent_ratios,
    image_shift,
    receding_scaling,
    rms_spread,
    swing_ratio,
)

MIN_HAND_RISE = 0.002  # [m] below it the object's share of the rise is not given


@dataclass
class GraspPhaseSignals:
    start: float
    end: float
    next_phase: str  # "" when the record ends in the grasp
    scaling_ratio: float  # s_f at the end / at the phase's first state (at most 1)
    receding: float  # receding_scaling of the points vs the phase's first frame
    swing: float  # swing_ratio, the same points
    shift: float  # image_shift, x the first frame's RMS spread
    squeeze_limited: bool  # at the end
    dissimilarity: float  # at the end
    reference_dissimilarity: float
    hand_rise: float  # [m] commanded hand height, end - start
    object_rise: float  # [m] ground-truth object height, end - start
    slip_change: float  # [m] ground-truth slip relative to the hand gained in the phase

    @property
    def rise_share(self) -> float:
        """How much of the hand's rise the object followed (1 = held, 0 = left behind)."""
        if not (math.isfinite(self.hand_rise) and self.hand_rise > MIN_HAND_RISE):
            return float("nan")
        return self.object_rise / self.hand_rise


def _value_at(times: list[float], values: list, t: float):
    """The last value recorded at or before t; None before the first."""
    index = bisect.bisect_right(times, t) - 1
    return values[index] if index >= 0 else None


def _change(times: list[float], values: list[float], start: float, end: float) -> float:
    first, last = _value_at(times, values, start), _value_at(times, values, end)
    if first is None or last is None:
        return float("nan")
    return last - first


def _slip_gained(times: list[float], samples: list, start: float, end: float) -> float:
    """The simulator measures slip from the start of the fingers' contact and keeps its last
    value while they touch nothing: a grasp that began with the fingers open counts from 0."""
    first, last = _value_at(times, samples, start), _value_at(times, samples, end)
    if first is None or last is None:
        return float("nan")
    return last.slip - (first.slip if first.in_contact else 0.0)


def grasp_phase_signals(
    record: TrialRecord, min_points: int = 3, axis_min_share: float = 0.25
) -> list[GraspPhaseSignals]:
    """One entry per "grasp" phase of the record that has a law state with its points."""
    nan = float("nan")
    hand_t = [t for t, _ in record.hand_heights]
    hand_z = [z for _, z in record.hand_heights]
    object_t = [s.t for s in record.object_samples]
    object_z = [s.position[2] for s in record.object_samples]
    signals = []
    for index, (phase, start) in enumerate(record.phases):
        if phase != "grasp":
            continue
        following = record.phases[index + 1] if index + 1 < len(record.phases) else ("", math.inf)
        end = following[1]
        states = [
            s
            for s in record.states
            if start <= s.t < end and s.phase in (PHASE_GRASPING, PHASE_CONVERGED)
        ]
        frames = [f for f in record.points if start <= f.t < end]
        reference = next((f for f in frames if int(np.sum(f.visible)) >= min_points), None)
        if not states or reference is None:
            continue
        last_state = states[-1]
        first_scaling = min(1.0, states[0].scaling_factor)
        ratio = last_state.scaling_factor / first_scaling if first_scaling > 0 else nan
        last = next(f for f in reversed(frames) if f.epoch == reference.epoch)
        both = (
            reference.visible & last.visible
            if last.visible.shape == reference.visible.shape
            else None
        )
        receding = swing = shift = nan
        if both is not None and int(np.sum(both)) >= min_points:
            before, now = reference.pixels[both], last.pixels[both]
            ratios = axis_extent_ratios(before, now, axis_min_share)
            receding, swing = receding_scaling(ratios), swing_ratio(ratios)
            shift = image_shift(before, now, rms_spread(reference.pixels[reference.visible]))
        until = min(end, last_state.t)
        signals.append(
            GraspPhaseSignals(
                start=start,
                end=until,
                next_phase=following[0],
                scaling_ratio=ratio,
                receding=receding,
                swing=swing,
                shift=shift,
                squeeze_limited=last_state.squeeze_limited,
                dissimilarity=last_state.dissimilarity,
                reference_dissimilarity=last_state.reference_dissimilarity,
                hand_rise=_change(hand_t, hand_z, start, until),
                object_rise=_change(object_t, object_z, start, until),
                slip_change=_slip_gained(object_t, record.object_samples, start, until),
            )
        )
    return signals
