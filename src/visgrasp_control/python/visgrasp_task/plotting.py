"""The paper's figures from a recorded grasp: s_f, D with D_ref, finger width (ROS-free)."""

from __future__ import annotations

import math
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from visgrasp_task.metrics import TrialRecord  # noqa: E402

PHASE_COLOURS = {
    "approach": "#dddddd",
    "locate": "#e8e2cc",
    "descend": "#cccccc",
    "detect": "#f6e7b4",
    "grasp": "#f9c98a",
    "calibrate": "#f4a3a3",
    "lift": "#b5dfb0",
    "transport": "#a7c8ec",
    "place": "#c9b3e6",
    "release": "#eeeeee",
    "retreat": "#e5e5e5",
}


def _finite(xs, ys):
    pairs = [(x, y) for x, y in zip(xs, ys, strict=True) if math.isfinite(y)]
    return [p[0] for p in pairs], [p[1] for p in pairs]


def plot_trial(record: TrialRecord, path: str, title: str = "") -> str:
    """Writes a three-panel PNG and returns its path; ValueError when nothing was recorded."""
    if not record.states:
        raise ValueError(f"no controller states recorded for {record.object_name}")
    t0 = record.phases[0][1] if record.phases else record.states[0].t
    t = [s.t - t0 for s in record.states]
    # Signals exist only while the law runs (grasping, converged, fault); idle states report none.
    active = [s.phase in (2, 3, 4) for s in record.states]

    def law(values):
        return [v if on else math.nan for v, on in zip(values, active, strict=True)]

    fig, axes = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    x, y = _finite(t, law([s.scaling_factor for s in record.states]))
    axes[0].plot(x, y, color="tab:blue", label="s_f")
    axes[0].set_ylabel("scaling factor s_f")
    x, y = _finite(t, law([s.dissimilarity for s in record.states]))
    axes[1].plot(x, y, color="tab:red", label="D")
    x, y = _finite(t, law([s.reference_dissimilarity for s in record.states]))
    axes[1].plot(x, y, color="black", linestyle="--", label="D_ref")
    axes[1].set_ylabel("dissimilarity")
    axes[1].legend(loc="upper left")
    x, y = _finite(t, law([s.commanded_width * 1000 for s in record.states]))
    axes[2].plot(x, y, color="tab:orange", label="commanded (law)")
    x, y = _finite(t, [s.measured_width * 1000 for s in record.states])
    axes[2].plot(x, y, color="tab:green", label="measured")
    axes[2].set_ylabel("finger width [mm]")
    axes[2].set_xlabel("time [s]")
    axes[2].legend(loc="upper right")
    end = t[-1]
    for index, (phase, start) in enumerate(record.phases):
        stop = record.phases[index + 1][1] - t0 if index + 1 < len(record.phases) else end
        colour = PHASE_COLOURS.get(phase)
        if colour is None:
            continue
        for axis in axes:
            axis.axvspan(start - t0, stop, color=colour, alpha=0.5, linewidth=0)
        axes[0].text(
            start - t0,
            1.0,
            phase,
            transform=axes[0].get_xaxis_transform(),
            fontsize=7,
            rotation=45,
            va="bottom",
        )
    import textwrap

    fig.suptitle(textwrap.fill(title or record.object_name, 90), y=0.995, fontsize=9)
    fig.tight_layout()
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = os.path.join(folder, f".tmp_{os.path.basename(path)}")
    fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
    os.replace(tmp, path)
    return path


def write_gif(frames, path: str, fps: float = 10.0) -> str:
    """Frames: HxWx3 uint8 arrays. Written atomically; raises ValueError on no frames."""
    from PIL import Image

    if not frames:
        raise ValueError("no frames for the video")
    images = [Image.fromarray(frame) for frame in frames]
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    tmp = os.path.join(folder, f".tmp_{os.path.basename(path)}")
    images[0].save(
        tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0
    )
    os.replace(tmp, path)
    return path
