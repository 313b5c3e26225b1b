#!/usr/bin/env bash
# Runs every benchmark script (src/*/bench/*.sh), tests/bench/locate_accuracy.py,
# tests/bench/hold_window.py and tests/bench/sf_noise.py. Benchmarks print figures and never
# fail on timing; a script that crashes is reported and makes this exit non-zero.
set -uo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
devel=$root/${2:-devel}
cd "$root"
# shellcheck disable=SC1091
set +u
source "$devel/setup.bash"
set -u
export VISGRASP_BUILD_DIR=$root/${1:-build} VISGRASP_DEVEL_DIR=$devel
status=0
without_pybullet_banner() { grep -v '^b3Printf\|^argv\|^pybullet build\|^Nodes:\|^Links:\|^Faces:\|^Tetras:'; }
shopt -s nullglob
for script in "$root"/src/*/bench/*.sh; do
  echo "=== ${script#"$root"/}"
  bash "$script" || { echo "benchmark script failed: $script"; status=1; }
done
echo "=== tests/bench/locate_accuracy.py"
python3 "$root/tests/bench/locate_accuracy.py" || { echo "benchmark failed: locate_accuracy"; status=1; }
echo "=== tests/bench/hold_window.py (croissant, trials 0 and 7)"
python3 "$root/tests/bench/hold_window.py" --trials 0,7 2>/dev/null | without_pybullet_banner \
  || { echo "benchmark failed: hold_window"; status=1; }
echo "=== tests/bench/sf_noise.py"
python3 "$root/tests/bench/sf_noise.py" 2>/dev/null | without_pybullet_banner \
  || { echo "benchmark failed: sf_noise"; status=1; }
exit $status
