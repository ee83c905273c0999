#!/usr/bin/env bash
# The speed comparisons of issue 28, side by side in one run on this machine:
#  1. M(q) + RNEA per call on the Panda: `cargo bench --bench dynamics` (criterion) beside
#     Pinocchio's crba + rnea on the same URDF (tests/xcheck/pinocchio_speed.py);
#  2. the Panda worlds' full pipeline (recording on, `ddarm bench`) beside MuJoCo's raw mj_step
#     of the same URDF at the same 250 µs step (tests/xcheck/mujoco_speed.py).
# Needs .ci/run's venv (pin 4.1.0, mujoco 4.1.0). docs/performance.md has the numbers.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/ddarm-target}"
venv="${RERUN_VENV:-$HOME/.cache/rerun-0.36.3-venv}"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cargo bench -p ddarm-benches --bench dynamics 2>/dev/null | grep -E '^panda|time:' | paste - - | sed 's/  */ /g'
"$venv/bin/python" tests/xcheck/pinocchio_speed.py arms/panda/panda.urdf
"$venv/bin/python" tests/xcheck/strip_urdf.py arms/panda/panda.urdf "$tmp/panda.urdf" panda_finger_joint1 panda_finger_joint2
"$venv/bin/python" tests/xcheck/mujoco_speed.py "$tmp/panda.urdf" 0.00025 9.0 1.5707963267948966,0.2,0,-2.2,0,2.4,0.7853981633974483
cargo run -q -- bench panda-surface:paper panda-surface:improved panda-collision:paper panda-collision:improved --repeat 3
