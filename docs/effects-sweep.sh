#!/usr/bin/env bash
# The effects table of docs/results.md: one sweep per world, the same eight variants.
#   bash docs/effects-sweep.sh [OUT_DIR]      (each summary.csv under OUT_DIR/WORLD/)
set -euo pipefail
out=${1:-recordings/effects}
P="model.link2={inertia_kgm2=0.1871,viscous_nms_rad=0.057,coulomb_nm=0.4998} model.link3={inertia_kgm2=0.0351,viscous_nms_rad=0.001,coulomb_nm=0.0031}"
OFF="actuation.compute_delay_s=0.0 actuation.dac_bits=0 actuation.amplifier_bandwidth_hz=0.0"
V=(--variant "ideal: $P $OFF"
   --variant "identified model: $OFF"
   --variant "delay 1 ms: $P actuation.dac_bits=0 actuation.amplifier_bandwidth_hz=0.0"
   --variant "D/A 12 bits: $P actuation.compute_delay_s=0.0 actuation.amplifier_bandwidth_hz=0.0"
   --variant "amplifier 500 Hz: $P actuation.compute_delay_s=0.0 actuation.dac_bits=0"
   --variant "stiction 1.5x: $P $OFF plant.link2.static_coulomb_nm=0.75"
   --variant "the defaults: "
   --variant "defaults + stiction: plant.link2.static_coulomb_nm=0.75")
cargo run -q -- sweep --world link2-step "${V[@]}" --grid "controller.target.xi_pct=[70.0],[50.0]" \
  --out-dir "$out/link2-step" --no-recordings --quiet
for w in damped-oscillation surface collision obstacle; do
  cargo run -q -- sweep --world "$w" "${V[@]}" --out-dir "$out/$w" --no-recordings --quiet
done
