#!/usr/bin/env python3
"""How pixel noise on the tracked points shows in the scaling factor s_f (figures only).

For each object: four well-spread ground-truth image points of the sim's first frame (farthest
point picks, as k = 4 query points are spread), Gaussian noise on both pixel coordinates, and
s_f of the noisy points against the clean ones. Prints s_f's standard deviation, its range over
the controller's convergence window against converge_sf_tolerance, and the rigid law's width
jitter (both from src/visgrasp_control/config/grasp_controller.yaml). Never fails on figures.

    python3 tests/bench/sf_noise.py [--objects bottle,mozzarella] [--noise 1.0] [--draws 2000]
"""

from __future__ import annotations

import argparse
import os

import numpy as np
import yaml
from visgrasp_sim.groundtruth import scaling_factor
from visgrasp_sim.world import World

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONTROLLER_YAML = os.path.join(ROOT, "src", "visgrasp_control", "config", "grasp_controller.yaml")


def spread_points(pixels: np.ndarray, k: int) -> np.ndarray:
    chosen = [0]
    for _ in range(k - 1):
        gap = np.min(np.linalg.norm(pixels[:, None] - pixels[chosen][None], axis=2), axis=1)
        chosen.append(int(np.argmax(gap)))
    return pixels[chosen]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects", default="bottle,mozzarella")
    parser.add_argument("--noise", type=float, default=1.0, help="pixel noise sigma [px]")
    parser.add_argument("--draws", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=5017)
    args = parser.parse_args(argv)
    with open(CONTROLLER_YAML) as handle:
        law = yaml.safe_load(handle)
    window, tolerance = int(law["converge_window"]), float(law["converge_sf_tolerance"])
    width_per_sf = (float(law["w_max"]) - float(law["w_min"])) / (1.0 - float(law["sf_min"]))
    rng = np.random.default_rng(0)
    print(f"### s_f under {args.noise:g} px tracking noise ({args.draws} draws, k = 4)\n")
    print(
        f"| object | mean distance to centroid [px] | s_f std | s_f range over {window} frames "
        f"(median) | range / tolerance {tolerance:g} | P(range <= tolerance) | rigid width "
        "jitter std [mm] |"
    )
    print("|---|---|---|---|---|---|---|")
    with World() as world:
        for name in args.objects.split(","):
            world.reset(name, seed=args.seed)
            world.step_for(0.3)
            truth = world.ground_truth(world.render())
            points = spread_points(truth.pixels[truth.visible], 4)
            spread = np.linalg.norm(points - points.mean(axis=0), axis=1).mean()
            noisy = points + rng.normal(0.0, args.noise, (args.draws,) + points.shape)
            sf = np.array([scaling_factor(points, p) for p in noisy])
            ranges = np.ptp(rng.choice(sf, (args.draws, window)), axis=1)
            print(
                f"| {name} | {spread:.0f} | {sf.std():.4f} | {np.median(ranges):.4f} | "
                f"{np.median(ranges) / tolerance:.1f} | {np.mean(ranges <= tolerance):.3f} | "
                f"{1000 * sf.std() * width_per_sf:.1f} |"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
