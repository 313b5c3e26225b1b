#!/bin/bash
# visgrasp_sim benchmark: real-time factor of a rigid and a soft scene at 320x240, 30 Hz camera
# (and the rigid scene at 640x480), then the physics cost of soft FEM variants side by side.
# Prints markdown; never fails on timing.
set -uo pipefail
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
PY="${VISGRASP_PYTHON:-$(cd "$HERE/../../.." && pwd)/.venv/bin/python3}"
[ -x "$PY" ] || PY=python3
export PYTHONPATH="$HERE/../src${PYTHONPATH:+:$PYTHONPATH}"
# Bullet's own printout (build banner, soft-body load counts, profile timings written)
without_bullet_output() { grep -v '^b3Printf\|^argv\|^pybullet build\|^Nodes:\|^Links:\|^Faces:\|^Tetras:\|^Writing [0-9]* timings'; }
"$PY" -m visgrasp_sim.bench --seconds 4 --resolution 320x240 --objects bottle,mozzarella 2>/dev/null \
  | without_bullet_output || echo "visgrasp_sim bench failed to run"
echo
"$PY" -m visgrasp_sim.bench --seconds 2 --resolution 640x480 --objects bottle 2>/dev/null \
  | without_bullet_output || echo "visgrasp_sim bench (640x480) failed to run"
echo
"$PY" -m visgrasp_sim.bench_soft 2>/dev/null \
  | without_bullet_output || echo "visgrasp_sim soft physics variants failed to run"
exit 0
