#!/usr/bin/env bash
# The README's main command: setup, build esvo-cli, then the main job on the embedded default —
# simulate a 20 s MVSEC-like stereo sequence (ESVO_DEMO_DURATION, ESVO_DEMO_SEED), run the odometry on
# it, evaluate against its ground truth, print the metrics table and leave trajectory, metrics and
# plots in out/demo/. The build prints its progress; the simulation and the run draw progress bars
# when stderr is a terminal.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
./tools/setup.sh
echo "demo: building esvo-cli (only what the demo runs; tools/test.sh builds everything)"
./tools/build.sh esvo-cli
cli="${ESVO_BUILD_DIR:-$root/build}/esvo-cli"
out="$root/out/demo"
seq="$out/sequence"
duration="${ESVO_DEMO_DURATION:-20}"
seed="${ESVO_DEMO_SEED:-1}"

mkdir -p "$out"
echo "demo: simulating ${duration} s of mvsec_indoor_flying (seed ${seed}) into ${seq}"
"$cli" simulate --preset mvsec_indoor_flying --duration "$duration" --seed "$seed" --format mvsec \
  --output "$seq" --force
echo "demo: running the odometry (configs/mvsec_indoor_flying.json)"
"$cli" run --config configs/mvsec_indoor_flying.json --input "$seq" --output "$out" --force
echo "demo: plotting"
/usr/bin/python3 eval/plot_trajectory.py --estimate "$out/trajectory.tum" --reference "$seq/groundtruth.tum" \
  --metrics "$out/metrics.json" --output "$out" --name demo >/dev/null
echo "demo: outputs in ${out}:"
ls -1 "$out" | sed 's/^/  /'
