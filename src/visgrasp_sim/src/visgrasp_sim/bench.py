"""Real-time-factor benchmark of the Bullet world (prints a markdown table, never fails).

    python -m visgrasp_sim.bench [--seconds 4] [--resolution 320x240] [--objects bottle,mozzarella]
                                 [--drawing layered,raycast,bullet]

Each scene: reset, squeeze (the first third), slow 10 cm lift, with the wrist camera rendered
(RGB + segmentation) and ground truth computed at the camera rate, as sim_node does. The
real-time factor is sim time over wall time; "cpu RTF" uses this process's CPU time, which is
less sensitive to other jobs on a shared machine. "render" is a frame plus its ground truth
(~0.5 ms); "layered frames" is the share of frames composed from kept or redrawn layers. Each
scene runs once per drawing, so they compare in one run: `layered` (the default: ray-cast
table, robot and object layers redrawn only when they move, sim.yaml render.layered), `raycast`
(ray-cast table, one TinyRenderer pass per frame) and `bullet` (TinyRenderer draws the table
too).
"""

from __future__ import annotations

import argparse
import time

from visgrasp_sim.world import World, load_yaml_config

TARGETS = {"rigid": 1.0, "soft": 0.3}
DRAWINGS = {
    "layered": {"table": "raycast", "layered": True},
    "raycast": {"table": "raycast", "layered": False},
    "bullet": {"table": "bullet", "layered": False},
}


SQUEEZE_BELOW_REST = 0.025  # [m] the fingers close to the object's rest width minus this
SQUEEZE_SPEED = 0.05  # [m/s]


def squeeze(world, spec):
    """Command the fingers SQUEEZE_BELOW_REST narrower than the object's rest width."""
    width = float(spec.extents()[1])
    world.set_gripper_width(max(0.0, width - SQUEEZE_BELOW_REST), SQUEEZE_SPEED)


def run_scene(world, name, seconds, rate):
    spec = world.reset(name)
    squeeze(world, spec)
    pos, quat = world.hand_pose()
    frames = int(seconds * rate)
    squeeze_frames = frames // 3
    lift_frames = max(frames - squeeze_frames - 1, 1)
    render_s = physics_s = squeeze_render_s = 0.0
    wall0, cpu0, sim0 = time.perf_counter(), time.process_time(), world.time
    for i in range(frames):
        if i > frames // 3:
            lift = min(0.1, 0.1 * (i - frames // 3) / (frames / 3))
            world.set_hand_target(pos + [0.0, 0.0, lift], quat)
        t0 = time.perf_counter()
        world.step_for(1.0 / rate)
        t1 = time.perf_counter()
        frame = world.render()
        world.ground_truth(frame)
        t2 = time.perf_counter()
        physics_s += t1 - t0
        render_s += t2 - t1
        if i <= squeeze_frames:  # the lift starts after this frame
            squeeze_render_s += t2 - t1
    wall, cpu, sim = time.perf_counter() - wall0, time.process_time() - cpu0, world.time - sim0
    return {
        "object": name,
        "kind": "soft" if spec.soft else "rigid",
        "sim": sim,
        "rtf": sim / wall,
        "cpu_rtf": sim / max(cpu, 1e-9),
        "render_ms": 1000 * render_s / frames,
        "squeeze_render_ms": 1000 * squeeze_render_s / (squeeze_frames + 1),
        "lift_render_ms": 1000 * (render_s - squeeze_render_s) / lift_frames,
        "layered_share": world.render_counts["layered"] / max(sum(world.render_counts.values()), 1),
        "physics_ms": 1000 * physics_s / frames,
        "lifted": world.ground_truth().lifted,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description="visgrasp_sim real-time factor")
    parser.add_argument("--seconds", type=float, default=4.0)
    parser.add_argument("--resolution", default="320x240")
    parser.add_argument("--rate", type=float, default=30.0)
    parser.add_argument("--objects", default="bottle,mozzarella")
    parser.add_argument("--drawing", default="layered,raycast,bullet")
    args = parser.parse_args(argv)
    width, height = (int(v) for v in args.resolution.lower().split("x"))
    draws = args.drawing.split(",")
    unknown = sorted(set(draws) - set(DRAWINGS))
    if unknown:
        parser.error(f"unknown drawing {unknown}; choose from {sorted(DRAWINGS)}")
    rows = []
    for name in args.objects.split(","):
        for draw in draws:
            sim_config = load_yaml_config(None, "sim.yaml")
            sim_config["table"]["draw"] = DRAWINGS[draw]["table"]
            sim_config["render"]["layered"] = DRAWINGS[draw]["layered"]
            camera = {"width": width, "height": height, "rate": args.rate}
            with World(sim_config=sim_config, camera_config=camera) as world:
                rows.append({**run_scene(world, name, args.seconds, args.rate), "drawing": draw})
    print(
        f"### visgrasp_sim real-time factor ({width}x{height}, camera {args.rate:.0f} Hz, "
        f"{args.seconds:.1f} s sim per scene)\n"
    )
    print(
        "| scene | kind | drawing | RTF (wall) | RTF (cpu) | target | RTF/target | render ms/frame "
        "| render ms squeeze / lift | layered frames | physics ms/frame | lifted |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        target = TARGETS[r["kind"]]
        print(
            f"| {r['object']} | {r['kind']} | {r['drawing']} | {r['rtf']:.2f}x | "
            f"{r['cpu_rtf']:.2f}x | {target:.1f}x | {r['rtf'] / target:.2f} | "
            f"{r['render_ms']:.1f} | {r['squeeze_render_ms']:.1f} / {r['lift_render_ms']:.1f} | "
            f"{100 * r['layered_share']:.0f} % | "
            f"{r['physics_ms']:.1f} | {r['lifted']} |"
        )
    if len(draws) > 1:
        print(f"\nRTF relative to the {draws[-1]} drawing:")
        for name in args.objects.split(","):
            scene = {r["drawing"]: r for r in rows if r["object"] == name}
            base = scene[draws[-1]]
            print(
                f"- {name}: "
                + ", ".join(f"{d} {scene[d]['rtf'] / base['rtf']:.2f}" for d in draws[:-1])
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
