"""Summary metrics, the width audit and the figure writer."""

import math
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "python"))

from visgrasp_task.metrics import (  # noqa: E402
    SUMMARY_KEYS,
    ObjectSample,
    StateSample,
    TrialRecord,
    WidthCommand,
    audit_widths,
    summary_entry,
)
from visgrasp_task.plotting import plot_trial, write_gif  # noqa: E402


def make_record():
    record = TrialRecord("lettuce")
    record.phases = [("approach", 0.0), ("grasp", 1.0), ("lift", 3.0), ("place", 5.0)]
    for i in range(200):
        t = i / 30.0
        held = 1.5 < t < 5.5
        height = 0.05 if 3.2 < t < 5.3 else 0.0
        x = 0.5 if t < 4 else 0.6
        record.object_samples.append(
            ObjectSample(
                t, (x, 0.0, 0.03 + height), height, height > 0.02, 0.9 if held else 1.0, 0.001, held
            )
        )
        record.states.append(
            StateSample(t, 3 if t > 2 else 2, 1.0 - 0.1 * (t < 2), 10 + t, 75.0, 0.05, 0.05)
        )
    return record


def test_summary_entry_contract():
    entry = summary_entry(make_record(), "deformable", 0.047, (0.6, 0.0), 0.02)
    assert tuple(entry)[: len(SUMMARY_KEYS)] == SUMMARY_KEYS
    assert entry["lifted"] is True and entry["placed"] is True
    assert math.isclose(entry["max_compression"], 0.1, abs_tol=1e-6)
    assert entry["frames"] == 200 and math.isclose(entry["control_fps"], 30.0, rel_tol=1e-3)
    missed = summary_entry(make_record(), "deformable", 0.047, (0.3, 0.0), 0.02)
    assert missed["placed"] is False and missed["place_error_m"] > 0.2


def test_not_lifted_is_not_placed():
    record = make_record()
    for s in record.object_samples:
        s.height_above_table, s.lifted = 0.0, False
    entry = summary_entry(record, "rigid", float("nan"), (0.6, 0.0), 0.5)
    assert entry["lifted"] is False and entry["placed"] is False and entry["final_width_m"] is None


def test_crush_flag_reaches_the_summary():
    record = make_record()
    assert summary_entry(record, "deformable", 0.047, (0.6, 0.0), 0.02)["damaged"] is False
    record.object_samples[90].damaged = True
    assert summary_entry(record, "deformable", 0.047, (0.6, 0.0), 0.02)["damaged"] is True


def test_the_sims_own_peak_squeeze_reaches_the_summary_beside_the_sampled_one():
    record = make_record()
    assert summary_entry(record, "deformable", 0.047, (0.6, 0.0), 0.02)["sim_peak_squeeze"] is None
    for i, s in enumerate(record.object_samples):
        s.peak_squeeze = 0.0 if i < 60 else 0.4003  # crossed between two samples
    record.object_samples[100].peak_squeeze = float("nan")  # a malformed message
    entry = summary_entry(record, "deformable", 0.047, (0.6, 0.0), 0.02)
    assert entry["sim_peak_squeeze"] == 0.4003
    assert math.isclose(entry["max_compression"], 0.1, abs_tol=1e-6)


def test_audit_widths():
    commands = [
        WidthCommand(0, "move", 0.08),
        WidthCommand(1, "grasp", float("nan")),
        WidthCommand(2, "move", 0.09),
        WidthCommand(3, "move", -0.001),
    ]
    problems = audit_widths(commands, 0.0, 0.08)
    assert len(problems) == 3


def test_plot_and_gif(tmp_path):
    path = plot_trial(make_record(), str(tmp_path / "p.png"), "t")
    with open(path, "rb") as stream:
        assert stream.read(8) == b"\x89PNG\r\n\x1a\n"
    import numpy as np

    frames = [np.full((24, 32, 3), i * 20, dtype=np.uint8) for i in range(5)]
    gif = write_gif(frames, str(tmp_path / "v.gif"))
    with open(gif, "rb") as stream:
        assert stream.read(3) == b"GIF"
