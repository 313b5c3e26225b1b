#!/usr/bin/env bash
# `make demo`: headless simulated pick-and-place of a bottle and a soft object.
# usage: tools/demo.sh DEVEL_DIR [OBJECTS]   (OBJECTS default: bottle,lettuce)
# With a screen (DISPLAY set) rviz opens too; DEMO_RVIZ=false keeps it closed.
# Writes results/demo/summary.json, results/demo/<object>.png (paper figures from the
# controller states), results/demo/plots/*.png (the same figures from the recorded rosbag, via
# plot_run), results/demo/<object>_wrist.gif (annotated wrist camera) and results/demo/run.bag.
set -eo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
devel=${1:?usage: tools/demo.sh DEVEL_DIR [OBJECTS]}
objects=${2:-${DEMO_OBJECTS:-bottle,lettuce}}
case "$devel" in /*) ;; *) devel="$root/$devel" ;; esac
[ -f "$devel/setup.bash" ] || { echo "demo: no $devel/setup.bash (run make build)" >&2; exit 2; }
export PATH="$root/.venv/bin:/usr/bin:/bin:$PATH"
export ROS_HOSTNAME=${ROS_HOSTNAME:-localhost}
export VISGRASP_ROOT="$root"
export MPLCONFIGDIR=${MPLCONFIGDIR:-$root/.cache/matplotlib}
export HF_HUB_OFFLINE=1 TRANSFORMERS_OFFLINE=1 YOLO_OFFLINE=1
# shellcheck disable=SC1091
set +u; source "$devel/setup.bash"; set -u
out="$root/results/demo"
mkdir -p "$out"
export ROS_HOME=${ROS_HOME:-$root/.ros_home}
mkdir -p "$ROS_HOME"
rm -rf "$out/summary.json" "$out/run.bag" "$out/calibration.json" "$out/plots" "$out"/*.png "$out"/*.gif
echo "demo: picking and placing [$objects] in the simulator (a few minutes on 2 cores; rviz only with a screen)"
port=$((11311 + RANDOM % 2000))
set +e
ROS_MASTER_URI="http://localhost:$port" roslaunch -p "$port" visgrasp_sim demo.launch \
  objects:="$objects" out_dir:="$out" record_bag:="$out/run.bag" ${DEMO_RVIZ:+rviz:="$DEMO_RVIZ"}
launch_rc=$?
set -e
if [ -f "$out/run.bag" ]; then
  rosrun visgrasp_control plot_run "$out/run.bag" "$out/plots" || echo "demo: plot_run failed" >&2
fi
if [ ! -f "$out/summary.json" ]; then
  echo "demo: FAILED, no $out/summary.json (roslaunch exit $launch_rc)" >&2
  exit 1
fi
echo "demo: results in $out"
ls -1 "$out" | sed 's/^/  /'
python3 - "$out/summary.json" <<'PY'
import json, sys
rows = json.load(open(sys.argv[1]))
for r in rows:
    print(f"  {r['object']:<12} mode={r['mode']:<10} lifted={r['lifted']!s:<5} placed={r['placed']!s:<5}"
          f" max_compression={r['max_compression']:.3f} final_width={r['final_width_m']}"
          f" frames={r['frames']} control_fps={r['control_fps']}")
ok = rows and all(r["lifted"] and r["placed"] for r in rows)
sys.exit(0 if ok else 1)
PY
