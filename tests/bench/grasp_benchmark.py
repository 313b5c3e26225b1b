#!/usr/bin/env python3
"""Grasp benchmark: N randomised simulated trials per object and method.

Methods: visual (this project's law), fixed_width and force (baselines, no perception), and the
visual law under faults: visual_drop (20 % dropped frames), visual_noise (1 px tracking noise),
visual_latency (100 ms perception latency), visual_franka (franka gripper timing): these seven are
the default. `visual*` run the shipped controller config (sf_filter_tau 1 s). On request:
visual_unfiltered and visual_noise_unfiltered run the paper's law (sf_filter_tau 0, nominal and
1 px noise); visual_filtered and visual_noise_filtered set 1 s explicitly, the same as visual and
visual_noise with the shipped config. Each group of methods that shares a stack configuration
runs in a child process with its own roslaunch/master.

usage (after sourcing the devel space, with the venv python):
  grasp_benchmark.py [--n 20] [--first-trial 0] [--objects bottle,lettuce,...]
                     [--methods visual,fixed_width,...] [--out results/bench]
                     [--center [fingers|both|off]] [--bag]
Trial k uses seed 1000 k + 17: `--first-trial 2 --n 1` reruns the third trial alone.
`grasp_benchmark.py --merge OUT1,OUT2 --out OUT` runs nothing: it makes one table from earlier
runs (refusing a trial that two of them hold) and names the commits the trials ran at.
Writes OUT/grasp_benchmark.json and OUT/grasp_benchmark.md and prints the table; with --bag also
OUT/GROUP.bag per stack group (`rosrun visgrasp_control plot_run OUT/nominal.bag` plots each goal).
Success = the goal succeeded and the object was lifted and placed within tolerance.

  grasp_benchmark.py --fit-prior src/visgrasp_control/config/dmin_prior.json [--n 1]
runs the paper's calibration trial (calibrate goal) on every object instead, fits the
stiffness -> D_min prior on (StiffNET E, calibrated D_min) and writes it with its fit data.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import subprocess
import sys
import time

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "src", "visgrasp_control", "python"))

from visgrasp_task.calibration import atomic_write_json  # noqa: E402
from visgrasp_task.demo_stack import launch_demo_stack, stop_process_group  # noqa: E402

# method -> (stack group, launch args)
GROUPS = {
    "nominal": ["gripper_timing:=ideal"],
    "drop": ["gripper_timing:=ideal", "drop_probability:=0.2"],
    "noise": ["gripper_timing:=ideal", "noise_px:=1.0"],
    "filtered": ["gripper_timing:=ideal", "sf_filter_tau:=1.0"],
    "noise_filtered": ["gripper_timing:=ideal", "noise_px:=1.0", "sf_filter_tau:=1.0"],
    "unfiltered": ["gripper_timing:=ideal", "sf_filter_tau:=0.0"],
    "noise_unfiltered": ["gripper_timing:=ideal", "noise_px:=1.0", "sf_filter_tau:=0.0"],
    "latency": ["gripper_timing:=ideal", "latency:=0.1"],
    "franka": ["gripper_timing:=franka"],
}
METHODS = {
    "visual": ("nominal", "visual"),
    "fixed_width": ("nominal", "fixed_width"),
    "force": ("nominal", "force"),
    "visual_drop": ("drop", "visual"),
    "visual_noise": ("noise", "visual"),
    "visual_filtered": ("filtered", "visual"),
    "visual_noise_filtered": ("noise_filtered", "visual"),
    "visual_unfiltered": ("unfiltered", "visual"),
    "visual_noise_unfiltered": ("noise_unfiltered", "visual"),
    "visual_latency": ("latency", "visual"),
    "visual_franka": ("franka", "visual"),
}
# The methods; the filter variants run on request.
DEFAULT_METHODS = [m for m in METHODS if not m.endswith("filtered")]
DEFAULT_OBJECTS = "bottle,can,lettuce,mozzarella,croissant,paper_towel_roll"
JITTER = {"pose_jitter": 0.5, "size_jitter": 0.05, "friction_jitter": 0.1, "stiffness_jitter": 0.2}
DEFINITIONS = (
    "Success = goal succeeded, lifted and placed within 3 cm and not damaged. Compression = peak "
    "squeeze as a fraction of the rest extent, in the 30 Hz ground-truth samples; sim peak "
    "squeeze = the simulator's own every-step peak, which sets its damage flag (n/a: a run "
    "from before it was recorded). Placed = the successful trials only: the last two columns "
    "compare their mean peak compression with the fixed-width close's placed trials (none "
    "placed: no compression of a held object to compare)."
)
SOFT = {"lettuce", "mozzarella", "croissant", "paper_towel_roll"}


def catalogue_names() -> list[str]:
    """The sim's catalogue (visgrasp_sim config/objects.yaml), which the demo stack loads."""
    from visgrasp_sim.catalogue import load_catalogue

    return load_catalogue().names


def wait_for_sim_time(timeout: float) -> None:
    """rospy reads /use_sim_time once at init: wait until the launch has set it."""
    import rosgraph

    master = rosgraph.Master("/grasp_benchmark")
    end = time.time() + timeout
    while time.time() < end:
        try:
            if master.hasParam("/use_sim_time"):
                return
        except OSError:
            pass  # master not up yet
        time.sleep(0.5)


def trial_plan(args, is_shutdown):
    """(object, trial) pairs to run, in order; stops once ROS shuts down (SIGINT) rather than
    recording every trial left as a failed reset."""
    for name in args.objects.split(","):
        for trial in range(args.first_trial, args.first_trial + args.n):
            if is_shutdown():
                print("bench: ROS shut down; the trials left are not run", file=sys.stderr)
                return
            yield name, trial


def run_group(args) -> int:
    """Child: runs the trials of one stack group against an already-running stack."""
    import rospy
    from visgrasp_task.trial import SIM_PICK_YAW, TrialRunner

    wait_for_sim_time(120.0)
    rospy.init_node("grasp_benchmark", anonymous=True)
    runner = TrialRunner()
    missing = runner.wait_ready(180.0)
    if missing:
        print(f"bench: {missing}", file=sys.stderr)
        return 2
    rows = []
    if args.fit_prior:
        return run_calibrations(args, runner)
    methods = [m for m in args.methods.split(",") if METHODS[m][0] == args.group]
    if args.center:  # else the shipped task.yaml's centring
        rospy.set_param("/pick_and_place_server/center_on_object", args.center != "off")
        if args.center != "off":
            rospy.set_param("/pick_and_place_server/center_axes", args.center)
    for method in methods:
        rospy.set_param("/pick_and_place_server/grasp_method", METHODS[method][1])
        for name, trial in trial_plan(args, rospy.is_shutdown):
            seed = 1000 * trial + 17
            ok, message = runner.reset(name, seed, **JITTER)
            if rospy.is_shutdown():
                break  # the reset or the trial was cut short: not a result
            if not ok:
                print(f"bench: reset {name} seed {seed} failed: {message}", file=sys.stderr)
                rows.append(
                    {
                        "method": method,
                        "object": name,
                        "trial": trial,
                        "success": False,
                        "reason": f"reset failed: {message}",
                    }
                )
                continue
            rospy.sleep(0.3)
            outcome = runner.run(name, timeout=args.timeout, pick_yaw=SIM_PICK_YAW.get(name))
            if rospy.is_shutdown():
                print(
                    f"bench: ROS shut down in {name} trial {trial}: not recorded", file=sys.stderr
                )
                break
            s = outcome.summary
            row = {
                "method": method,
                "object": name,
                "trial": trial,
                "seed": seed,
                "success": bool(
                    outcome.success and s["lifted"] and s["placed"] and not s["damaged"]
                ),
                "goal_success": outcome.success,
                "reason": outcome.reason,
                "lifted": s["lifted"],
                "placed": s["placed"],
                "max_compression": s["max_compression"],
                "sim_peak_squeeze": s["sim_peak_squeeze"],
                "damaged": s["damaged"],
                "max_slip_m": s["max_slip_m"],
                "final_width_m": s["final_width_m"],
                "regrasps": s["regrasps"],
                "frames": s["frames"],
                "width_problems": len(outcome.width_problems),
                "wall_s": round(outcome.wall_time, 1),
                "sim_s": round(outcome.sim_time, 1),
            }
            rows.append(row)
            print(f"bench: {json.dumps(row)}", flush=True)
            atomic_write_json(args.part, rows)
    atomic_write_json(args.part, rows)
    return 0


def run_calibrations(args, runner) -> int:
    """Calibration trials (the paper's upward trial) for the stiffness -> D_min prior."""
    import rospy
    from visgrasp_task.trial import SIM_PICK_YAW

    rows = []
    rospy.set_param("/pick_and_place_server/grasp_method", "visual")
    for name, trial in trial_plan(args, rospy.is_shutdown):
        ok, message = runner.reset(name, 1000 * trial + 17)
        if not ok:
            print(f"bench: reset {name} failed: {message}", file=sys.stderr)
            continue
        rospy.sleep(0.3)
        outcome = runner.run(
            name, calibrate=True, timeout=args.timeout, pick_yaw=SIM_PICK_YAW.get(name)
        )
        if rospy.is_shutdown():
            break  # cut short: not a calibration
        row = {
            "object": name,
            "trial": trial,
            "success": outcome.success,
            "reason": outcome.reason,
            "d_min": outcome.d_min,
            "youngs_modulus_gpa": outcome.summary.get("youngs_modulus_gpa"),
        }
        print(f"bench: calibration {json.dumps(row)}", flush=True)
        rows.append(row)
        atomic_write_json(args.part, rows)
    atomic_write_json(args.part, rows)
    return 0


def fit_prior(rows: list[dict], path: str) -> bool:
    from visgrasp_task.calibration import fit_prior_file

    trials = [
        {"object": r["object"], "youngs_modulus_gpa": r["youngs_modulus_gpa"], "d_min": r["d_min"]}
        for r in rows
        if r["success"] and r.get("youngs_modulus_gpa") and r["d_min"] > 0
    ]
    soft = [t for t in trials if t["youngs_modulus_gpa"] < 0.1]
    if not soft or len(soft) == len(trials):
        # A line through one side of the stiffness range says nothing about the other side.
        print(
            f"bench: no prior written: {len(soft)} deformable and {len(trials) - len(soft)} rigid "
            "calibration trials succeeded; the fit needs both",
            file=sys.stderr,
        )
        return False
    prior = fit_prior_file(trials, path)
    print(f"bench: D_min prior {prior} from {len(trials)} calibration trials -> {path}")
    return True


def launch_group(group: str, args, part: str) -> list[dict]:
    port = 12000 + random.randint(0, 3000)
    env = dict(os.environ, ROS_MASTER_URI=f"http://localhost:{port}")
    log = open(os.path.join(args.out, f"launch_{group}.log"), "w")
    launch_args = ["driver:=false", "rviz:=false", f"out_dir:={args.out}/{group}", *GROUPS[group]]
    if args.bag:
        launch_args.append(f"record_bag:={args.out}/{group}.bag")
    stack = launch_demo_stack(port, launch_args, log, env)
    try:
        child = [
            sys.executable,
            os.path.abspath(__file__),
            "--group",
            group,
            "--part",
            part,
            "--n",
            str(args.n),
            "--first-trial",
            str(args.first_trial),
            "--objects",
            args.objects,
            "--methods",
            args.methods,
            "--timeout",
            str(args.timeout),
            "--out",
            args.out,
        ]
        if args.fit_prior:
            child += ["--fit-prior", args.fit_prior]
        if args.center:
            child += ["--center", args.center]
        subprocess.run(child, env=env, check=False)
    finally:
        stop_process_group(stack, 30)
        log.close()
    if not os.path.exists(part):
        return []
    with open(part) as stream:
        return json.load(stream)


def recorded(trials: list[dict], key: str) -> list:
    """The trials' values of key, leaving out those without one (failed resets, older runs)."""
    return [r[key] for r in trials if r.get(key) is not None]


def table(rows: list[dict], methods: list[str], objects: list[str]) -> tuple[str, list[dict]]:
    stats = []
    for method in methods:
        for name in objects:
            trials = [r for r in rows if r["method"] == method and r["object"] == name]
            if not trials:
                continue
            comp = recorded(trials, "max_compression")
            slip = recorded(trials, "max_slip_m")
            sim_peak = recorded(trials, "sim_peak_squeeze")
            placed = recorded([r for r in trials if r["success"]], "max_compression")
            stats.append(
                {
                    "method": method,
                    "object": name,
                    "trials": len(trials),
                    "success_rate": sum(r["success"] for r in trials) / len(trials),
                    "peak_compression": max(comp) if comp else None,
                    "mean_compression": sum(comp) / len(comp) if comp else None,
                    "placed_mean_compression": sum(placed) / len(placed) if placed else None,
                    "sim_peak_squeeze": max(sim_peak) if sim_peak else None,
                    "max_slip_m": max(slip) if slip else None,
                    "regrasps": sum(r.get("regrasps", 0) for r in trials),
                }
            )
    lines = [
        "| object | method | trials | success | peak compression | mean compression | "
        "sim peak squeeze | max slip [mm] | re-grasps | compression vs fixed_width | "
        "placed: mean compression | placed: vs fixed_width |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in stats:
        base = next(
            (b for b in stats if b["object"] == s["object"] and b["method"] == "fixed_width"), None
        )
        ratio = "n/a"
        if base and base["peak_compression"] and s["peak_compression"] is not None:
            ratio = f"{s['peak_compression'] / base['peak_compression']:.2f}x"
        placed_ratio = "n/a"
        if base and base["placed_mean_compression"] is None:
            placed_ratio = "n/a (fixed_width placed none)"
        elif base and base["placed_mean_compression"] and s["placed_mean_compression"] is not None:
            placed_ratio = f"{s['placed_mean_compression'] / base['placed_mean_compression']:.2f}x"
        fmt = lambda v, f: "n/a" if v is None else f.format(v)  # noqa: E731
        lines.append(
            f"| {s['object']} | {s['method']} | {s['trials']} | {s['success_rate'] * 100:.0f}% | "
            f"{fmt(s['peak_compression'], '{:.3f}')} | {fmt(s['mean_compression'], '{:.3f}')} | "
            f"{fmt(s['sim_peak_squeeze'], '{:.3f}')} | "
            f"{fmt(s['max_slip_m'] and s['max_slip_m'] * 1000, '{:.1f}')} | {s['regrasps']} | "
            f"{ratio} | {fmt(s['placed_mean_compression'], '{:.3f}')} | {placed_ratio} |"
        )
    return "\n".join(lines) + "\n", stats


def source_commit() -> str:
    """The checkout's commit (with -dirty for local changes), so that a table says what it ran."""
    try:
        done = subprocess.run(
            ["git", "-C", ROOT, "describe", "--always", "--dirty", "--abbrev=7"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return done.stdout.strip() or "unknown"


def merge_runs(folders: list[str]) -> tuple[list[dict], list[str]]:
    """Trials of earlier runs (each FOLDER/grasp_benchmark.json) for one table.

    Raises ValueError on a missing or malformed file, or a trial that two runs both hold."""
    rows, seen, sources = [], {}, []
    for folder in folders:
        path = os.path.join(folder, "grasp_benchmark.json")
        try:
            with open(path) as stream:
                data = json.load(stream)
            trials, commit = data["trials"], data.get("commit", "unknown")
            keys = [(r["method"], r["object"], int(r["trial"])) for r in trials]
        except (OSError, ValueError, KeyError, TypeError) as error:
            raise ValueError(f"{path}: not a grasp benchmark result ({error})") from None
        for key, row in zip(keys, trials, strict=True):
            if key in seen:
                raise ValueError(
                    f"{key[0]} {key[1]} trial {key[2]} is in both {seen[key]} and {folder}"
                )
            seen[key] = folder
            rows.append(dict(row, commit=row.get("commit", commit)))
        sources.append(f"{folder} ({commit}, {len(trials)} trials)")
    return rows, sources


def write_result(out: str, header: str, markdown: str, payload: dict) -> None:
    from visgrasp_sim.fileio import atomic_write

    atomic_write_json(os.path.join(out, "grasp_benchmark.json"), payload)
    atomic_write(os.path.join(out, "grasp_benchmark.md"), header + markdown)
    print(header + markdown)
    print(f"bench: wrote {out}/grasp_benchmark.md and .json")


def main_merge(args) -> int:
    try:
        rows, sources = merge_runs([os.path.abspath(f) for f in args.merge.split(",")])
    except ValueError as error:
        print(f"bench: merge refused: {error}", file=sys.stderr)
        return 2
    methods = list(dict.fromkeys(r["method"] for r in rows))
    objects = list(dict.fromkeys(r["object"] for r in rows))
    markdown, stats = table(rows, methods, objects)
    commits = sorted({r["commit"] for r in rows})
    header = (
        f"# Grasp benchmark (merged)\n\n{len(rows)} trials from: {'; '.join(sources)}.\n"
        f"{DEFINITIONS}\n"
        + (
            f"**The trials ran at {len(commits)} commits: {', '.join(commits)}.**\n"
            if len(commits) > 1
            else ""
        )
        + "\n"
    )
    os.makedirs(args.out, exist_ok=True)
    write_result(
        args.out,
        header,
        markdown,
        {"merged_from": sources, "commits": commits, "stats": stats, "trials": rows},
    )
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=20)
    parser.add_argument(
        "--first-trial", type=int, default=0, help="trial k uses seed 1000 k + 17 (rerun one)"
    )
    parser.add_argument("--objects", default=DEFAULT_OBJECTS)
    parser.add_argument("--methods", default=",".join(DEFAULT_METHODS))
    parser.add_argument("--out", default=os.path.join(ROOT, "results", "bench"))
    parser.add_argument("--timeout", type=float, default=240.0)
    parser.add_argument("--fit-prior", default="", help="calibrate objects, write the prior here")
    parser.add_argument(
        "--center",
        nargs="?",
        const="fingers",
        default="",
        choices=["fingers", "both", "off"],
        help="centring on the object seen (task options center_on_object, center_axes): along "
        "the finger axis (no value), both axes, or off; without the option, task.yaml's",
    )
    parser.add_argument(
        "--bag", action="store_true", help="record each stack group into OUT/GROUP.bag (plot_run)"
    )
    parser.add_argument(
        "--merge",
        default="",
        metavar="DIR,DIR",
        help="no trials: one table from earlier runs' OUT folders (e.g. trials 0-9 and 10-19)",
    )
    parser.add_argument("--group", default="", help=argparse.SUPPRESS)
    parser.add_argument("--part", default="", help=argparse.SUPPRESS)
    args = parser.parse_args()
    unknown = [m for m in args.methods.split(",") if m not in METHODS]
    if unknown or args.n < 1 or args.first_trial < 0:
        parser.error(
            f"unknown methods {unknown}" if unknown else "--n must be >= 1, --first-trial >= 0"
        )
    known = catalogue_names()
    unknown = [name for name in args.objects.split(",") if name not in known]
    if unknown:  # else every trial's reset fails and the table reads 0 % success
        parser.error(f"unknown objects {unknown}; the catalogue has {known}")
    args.out = os.path.abspath(args.out)
    if args.merge:
        return main_merge(args)
    os.makedirs(args.out, exist_ok=True)
    if args.group:
        return run_group(args)
    methods = args.methods.split(",")
    objects = args.objects.split(",")
    start = time.time()
    if args.fit_prior:
        part = os.path.join(args.out, "part_calibration.json")
        if os.path.exists(part):
            os.unlink(part)
        rows = launch_group("nominal", args, part)
        return 0 if fit_prior(rows, os.path.abspath(args.fit_prior)) else 1
    commit = source_commit()
    rows = []
    for group in dict.fromkeys(METHODS[m][0] for m in methods):
        part = os.path.join(args.out, f"part_{group}.json")
        if os.path.exists(part):
            os.unlink(part)
        rows += launch_group(group, args, part)
    markdown, stats = table(rows, methods, objects)
    header = (
        f"# Grasp benchmark\n\nN = {args.n} randomised trials per object and method "
        f"(jitter {JITTER}); {len(rows)} trials in {time.time() - start:.0f} s wall at {commit}.\n"
        f"{DEFINITIONS}\n\n"
    )
    rows = [dict(r, commit=commit) for r in rows]
    write_result(
        args.out,
        header,
        markdown,
        {"n": args.n, "jitter": JITTER, "commit": commit, "stats": stats, "trials": rows},
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
