"""Physics cost of one soft scene under FEM variants, stepped in turn (markdown; never fails).

    python -m visgrasp_sim.bench_soft [--object mozzarella]
        [--variants default,damping=0.005,damping=0,cells=4x4x2]

A variant changes the catalogue: `damping=X` the NeoHookean damping of `soft_material_mapping`,
`cells=AxBxC` the object's tetra grid; join changes with `+`. Every variant is its own World and
they step in turn, one camera frame each, so that a machine whose speed drifts (2x here within a
minute) slows all of them alike. Phases: at rest on the table (10 frames), the fingers closing
to the rest width - 25 mm (40 frames), a 10 cm lift (40 frames). Figures per phase: CPU ms of
physics per 1/30 s frame and its ratio to the first variant; also the RMS node speed at rest
(jitter of an undamped mesh), the peak squeeze and whether the object was lifted. No rendering.
After each phase one more frame runs under Bullet's profile timings (not in the CPU figures):
the matrix-vector products per physics step of Bullet's conjugate-residual solve, the implicit
FEM step's cost; 302 is its 300-iteration cap (two products come before the first iteration).
"""

from __future__ import annotations

import argparse
import copy
import glob
import json
import os
import re
import tempfile
import time

import numpy as np
import yaml

from visgrasp_sim import catalogue as cat
from visgrasp_sim.bench import squeeze
from visgrasp_sim.world import World, load_yaml_config

PHASES = (("rest", 10), ("squeeze", 40), ("lift", 40))
RATE = 30.0


def parse_variant(text: str) -> dict:
    """'damping=0.01+cells=4x4x2' -> {'damping': 0.01, 'cells': [4, 4, 2]}; 'default' -> {}."""
    changes = {}
    for token in filter(None, text.split("+")):
        if token == "default":
            continue
        key, sep, value = token.partition("=")
        if not sep:
            raise ValueError(f"variant change {token!r} is not key=value")
        if key == "damping":
            changes[key] = float(value)
        elif key == "cells":
            changes[key] = [int(c) for c in value.lower().split("x")]
        else:
            raise ValueError(f"unknown variant key {key!r} (damping, cells)")
    return changes


def variant_catalogue(raw: dict, name: str, changes: dict) -> cat.Catalogue:
    raw = copy.deepcopy(raw)
    if "damping" in changes:
        raw["soft_material_mapping"]["damping"] = changes["damping"]
    if "cells" in changes:
        raw["objects"][name]["cells"] = changes["cells"]
    return cat.Catalogue(raw)


def run(name: str, variants: list[tuple[str, dict]]) -> list[dict]:
    """variants: (label, parse_variant's changes) pairs, the first one the reference."""
    with open(cat.DEFAULT_CATALOGUE) as handle:
        raw = yaml.safe_load(handle)
    scenes = []
    try:
        for text, changes in variants:
            world = World(
                sim_config=load_yaml_config(None, "sim.yaml"),
                camera_config={"width": 320, "height": 240, "rate": RATE},
                catalogue=variant_catalogue(raw, name, changes),
            )
            scenes.append(
                {
                    "variant": text,
                    "world": world,
                    "cpu": dict.fromkeys(dict(PHASES), 0.0),
                    "products": dict.fromkeys(dict(PHASES)),
                }
            )
            spec = world.reset(name)
            if not spec.soft:
                raise ValueError(f"{name} is not a soft object")
            scenes[-1].update(spec=spec, start=world.hand_pose(), speeds=[])
        for phase, frames in PHASES:
            for scene in scenes:
                if phase == "squeeze":
                    squeeze(scene["world"], scene["spec"])
            for i in range(frames):
                for scene in scenes:
                    _step(scene, phase, i, frames)
            for scene in scenes:
                scene["products"][phase] = _profiled_products(scene, phase, frames)
        rows = []
        for scene in scenes:
            truth = scene["world"].ground_truth()
            rows.append(
                {
                    "variant": scene["variant"],
                    "nodes": len(scene["world"].object_surface()[0]),
                    **{p: 1000.0 * scene["cpu"][p] / n for p, n in PHASES},
                    "products": scene["products"],
                    "rest_speed": float(np.mean(scene["speeds"])) if scene["speeds"] else 0.0,
                    "peak_squeeze": truth.peak_squeeze,
                    "lifted": truth.lifted,
                }
            )
        return rows
    finally:
        for scene in scenes:
            scene["world"].close()


def solver_products_per_step(trace_path: str) -> float | None:
    """Matrix-vector products per physics step of Bullet's conjugate-residual (CRSolve) solve,
    from a profile timings trace (World.profile_timings); None where no solve ran."""
    with open(trace_path) as handle:
        events = json.load(handle)["traceEvents"]
    names = [re.sub(r"\d+$", "", e["name"]) for e in events if e.get("ph") == "B"]
    solves = names.count("CRSolve")
    return names.count("multiply") / solves if solves else None


def _profiled_products(scene: dict, phase: str, frames: int) -> float | None:
    """One more frame of the phase under Bullet's profile timings."""
    with tempfile.TemporaryDirectory() as directory:
        with scene["world"].profile_timings(os.path.join(directory, "timings")):
            _step(scene, phase, frames, frames, timed=False)
        traces = glob.glob(os.path.join(directory, "timings*.json"))
        return solver_products_per_step(traces[0]) if traces else None


def _step(scene: dict, phase: str, i: int, frames: int, timed: bool = True) -> None:
    world = scene["world"]
    if phase == "lift":
        pos, quat = scene["start"]
        world.set_hand_target(pos + [0.0, 0.0, min(0.1, 0.1 * (i + 1) / 30)], quat)
    before = world.object_surface()[0] if timed and phase == "rest" and i >= frames - 3 else None
    t0 = time.process_time()
    world.step_for(1.0 / RATE)
    if timed:
        scene["cpu"][phase] += time.process_time() - t0
    if before is not None:
        moved = world.object_surface()[0] - before
        scene["speeds"].append(float(np.sqrt(np.mean(np.sum(moved**2, axis=1)))) * RATE)


def main(argv=None):
    parser = argparse.ArgumentParser(description="visgrasp_sim soft physics variants")
    parser.add_argument("--object", default="mozzarella")
    parser.add_argument("--variants", default="default,damping=0.005,damping=0,cells=4x4x2")
    args = parser.parse_args(argv)
    try:
        variants = [(text, parse_variant(text)) for text in args.variants.split(",")]
    except ValueError as err:
        parser.error(str(err))
    rows = run(args.object, variants)
    base = rows[0]
    print(f"### Soft physics variants: {args.object}, CPU ms of physics per 1/30 s frame\n")
    print(
        "| variant | nodes | rest | squeeze | lift | vs first (rest / squeeze / lift) "
        "| CR products per step (rest / squeeze / lift) "
        "| rest node speed [mm/s] | peak squeeze | lifted |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        ratios = " / ".join(f"{r[p] / max(base[p], 1e-9):.2f}" for p, _ in PHASES)
        products = " / ".join(
            "-" if r["products"][p] is None else f"{r['products'][p]:.0f}" for p, _ in PHASES
        )
        print(
            f"| {r['variant']} | {r['nodes']} | {r['rest']:.1f} | {r['squeeze']:.1f} | "
            f"{r['lift']:.1f} | {ratios} | {products} | {1000 * r['rest_speed']:.1f} | "
            f"{r['peak_squeeze']:.3f} | {r['lifted']} |"
        )


if __name__ == "__main__":
    main()
