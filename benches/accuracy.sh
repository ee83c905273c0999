#!/usr/bin/env bash
# Issue 37's accuracy-against-cost curve (docs/performance.md, docs/figures/accuracy.png): each
# arm's plant open loop over a grid of physics steps × solver substeps (`ddarm accuracy`), then
# MuJoCo's Euler, implicitfast and RK4 on the same arm under the same torques against an RK4
# reference (tests/xcheck/accuracy.py). The Panda twice: as its worlds run it (undamped: its
# 10 s motion is chaotic, the reference does not converge there) and with 1 N·m·s/rad of viscous
# friction per joint added to the plant, as the MuJoCo cross-check's damped Panda.
# Needs .ci/run's venv (mujoco 4.1.0, matplotlib). About 25 minutes on 2 cores; run it on a
# quiet machine, the wall times are the curve's x axis.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/ddarm-target}"
venv="${RERUN_VENV:-$HOME/.cache/rerun-0.36.3-venv}"
out="${1:-recordings/accuracy}"
cargo build -q
ddarm="$CARGO_TARGET_DIR/debug/ddarm"
for w in trajectory dd3-trajectory ur5-trajectory panda-collision; do
  "$ddarm" accuracy --world "$w" --out-dir "$out/$w" >/dev/null
done
"$ddarm" accuracy --world panda-collision --set "plant.joints.viscous_nms_rad=[1.0,1.0,1.0,1.0,1.0,1.0,1.0]" \
  --out-dir "$out/panda-damped" >/dev/null
"$venv/bin/python" tests/xcheck/accuracy.py "$out/trajectory" "$out/dd3-trajectory" "$out/ur5-trajectory" \
  "$out/panda-collision" "$out/panda-damped" --png docs/figures/accuracy.png --md "$out/table.md"
