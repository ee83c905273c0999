#!/usr/bin/env bash
# Issue 37's speed comparisons, side by side in one run on this machine (docs/performance.md):
#  1. the 2-DOF arm: `surface`'s paper case, 60 s, full pipeline with recording (`ddarm bench`,
#     dev build), beside MuJoCo's raw mj_step of the same arm (`ddarm export`) at the world's
#     physics step (2 ms; the plant splits it in 2 solver substeps);
#  2. the Panda: `panda-surface`'s paper case beside MuJoCo on the same URDF at 250 µs.
# `bench` also gives the bare physics (the same plant replaying the run's torques open loop, no
# sensors, control or recording): the bound on the pipeline that Rapier's own step sets.
# Needs .ci/run's venv (mujoco 4.1.0).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/ddarm-target}"
venv="${RERUN_VENV:-$HOME/.cache/rerun-0.36.3-venv}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cargo build -q
ddarm="$CARGO_TARGET_DIR/debug/ddarm"
"$ddarm" export --world surface --urdf "$tmp/dd2.urdf" >/dev/null
"$venv/bin/python" tests/xcheck/strip_urdf.py arms/panda/panda.urdf "$tmp/panda.urdf" panda_finger_joint1 panda_finger_joint2
for round in 1 2; do
  echo "== round $round"
  "$venv/bin/python" tests/xcheck/mujoco_speed.py "$tmp/dd2.urdf" 0.002 60.0 0.0,0.0
  "$ddarm" bench surface:paper --duration 60 --repeat 3 | grep -E '^surface:paper'
  "$venv/bin/python" tests/xcheck/mujoco_speed.py "$tmp/panda.urdf" 0.00025 9.0 1.5707963267948966,0.2,0,-2.2,0,2.4,0.7853981633974483
  "$ddarm" bench panda-surface:paper --repeat 3 | grep -E '^panda-surface:paper'
done
