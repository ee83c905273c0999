#!/usr/bin/env bash
# The effects table of docs/results.md: one sweep per world, the same eight variants, printed
# as the markdown table the page holds.
#   bash docs/effects-sweep.sh [OUT_DIR]      (each summary.csv under OUT_DIR/WORLD/)
set -euo pipefail
cd "$(dirname "$0")/.."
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
# The table, as docs/results.md prints it.
python3 - "$out" <<'PY'
import csv, sys
out = sys.argv[1]
rows = lambda w: list(csv.DictReader(open(f"{out}/{w}/summary.csv")))
f = lambda v, d=3: "–" if v in ("", "NaN", "nan") else f"{float(v):.{d}f}"
step, damped, surf, col, obs = (rows(w) for w in ["link2-step", "damped-oscillation", "surface", "collision", "obstacle"])
print("| variant | Fig. 6 ξ 70 %: fn Hz, ζ | Fig. 6 ξ 50 %: fn Hz, ζ | damped osc. (a), Coulomb on: ζ y, ζ z | surface: mean normal force N (touching); estimate error vs period-mean truth N (% of the force); vs 20 ms truth | collision, low impedance: implied mass kg | obstacle: longest contact gap s |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for v in dict.fromkeys(r["variant"] for r in damped):
    a = next(r for r in step if r["variant"] == v and "70" in r["controller.target.xi_pct"])
    b = next(r for r in step if r["variant"] == v and "50" in r["controller.target.xi_pct"])
    d = next(r for r in damped if r["variant"] == v)
    s = next(r for r in surf if r["variant"] == v)
    c = next(r for r in col if r["variant"] == v)
    o = next(r for r in obs if r["variant"] == v)
    n, e1, e2 = float(s["normal_force_mean_n"]), float(s["force_est_err_period_rms_n"]), float(s["force_est_err_20ms_rms_n"])
    fault = " **fault**" if s["fault"] not in ("0", "") else ""
    print(f"| {v} | {f(a['step_fn_hz'])}, {f(a['step_zeta'])} | {f(b['step_fn_hz'])}, {f(b['step_zeta'])} | {f(d['fit_zeta_y'])}, {f(d['fit_zeta_z'])} | {n:.3f} ({f(s['normal_force_touching_n'])}); {e1:.3f} ({100*e1/n:.0f} %); {e2:.3f} ({100*e2/n:.0f} %){fault} | {f(c['implied_mass_kg'], 2)} | {f(o['contact_gap_s'])} |")
PY
