#!/usr/bin/env bash
# The "Measured fits" tables of docs/results.md, regenerated: one sweep per table, printed as
# markdown (paste them over the old ones when the plant or the chain changes).
#   bash docs/fits-sweep.sh [OUT_DIR]     (about a minute on 2 cores; each summary.csv under OUT_DIR/)
# "perfect model, ideal output" is `--perfect-model` and [actuation] at 0, as the tables say.
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-recordings/fits}
OFF=(--set actuation.compute_delay_s=0.0 --set actuation.dac_bits=0 --set actuation.amplifier_bandwidth_hz=0.0)
sweep() { # NAME WORLD [ARGS...]
  local name=$1 world=$2; shift 2
  cargo run -q -- sweep --world "$world" --no-recordings --quiet --out-dir "$out/$name" "$@" >/dev/null
}
# 1. Damped oscillation: sensing × period × Coulomb, perfect model, ideal output.
for w in damped-oscillation damped-oscillation-2hz; do
  for c in on off; do
    flag=(); [ "$c" = off ] && flag=(--no-coulomb)
    sweep "$w-$c" "$w" --perfect-model "${flag[@]}" "${OFF[@]}" \
      --grid "controller.sensing='reference','encoders'" --grid "rates.control_period_s=0.00025,0.001,0.002"
  done
done
# 2. The paper chain, one part switched at a time (case a, 2 ms, Coulomb off).
sweep parts damped-oscillation --perfect-model --no-coulomb "${OFF[@]}" \
  --variant "nothing changed: " \
  --variant "acceleration low-pass off: estimator.accel_cutoff_hz=0.0" \
  --variant "smooth stencil: estimator.accel_stencil='smooth'" \
  --variant "mean-interval velocity: estimator.velocity='mean-interval'" \
  --variant "80 000 p/r encoders: sensors.pulses_per_rev=80000" \
  --variant "true state: controller.sensing='reference'"
# 3. link2-step: the acceleration estimate (paper chain, 3 ms, perfect model, ideal output).
sweep estimators link2-step --perfect-model "${OFF[@]}" --grid "controller.target.xi_pct=[70.0],[50.0]" \
  --variant "paper chain: " \
  --variant "low-pass off: estimator.accel_cutoff_hz=0.0" \
  --variant "smooth stencil: estimator.accel_stencil='smooth'" \
  --variant "stencil + lead T/2: estimator.lead_s=0.0015" \
  --variant "observer 20 Hz: estimator.acceleration='observer'" \
  --variant "observer 20 Hz + lead T: estimator.acceleration='observer' estimator.lead_s=0.003" \
  --variant "true state: controller.sensing='reference'" \
  --variant "true state + lead T/2: controller.sensing='reference' estimator.lead_s=0.0015"
# 4. link2-step: the controller's model against the plant's (paper chain, 3 ms, ideal output).
P="model.link2={inertia_kgm2=0.1871,viscous_nms_rad=0.057,coulomb_nm=0.4998}"
sweep models link2-step "${OFF[@]}" --grid "controller.target.xi_pct=[70.0],[50.0]" \
  --variant "true (Table 3): $P" \
  --variant "least squares (models/identified.toml): " \
  --variant "the paper's method (models/identified-paper.toml): model.file='../models/identified-paper.toml'" \
  --variant "inertia +20 %: $P model.inertia_scale=1.2" \
  --variant "inertia −20 %: $P model.inertia_scale=0.8" \
  --variant "friction +50 %: $P model.friction_scale=1.5" \
  --variant "friction −50 %: $P model.friction_scale=0.5"
python3 - "$out" <<'PY'
import csv, sys
out = sys.argv[1]
rows = lambda n: list(csv.DictReader(open(f"{out}/{n}/summary.csv")))
f = lambda v, d=3: "–" if v in ("", "NaN", "nan") else f"{float(v):.{d}f}"
print("| world | sensing | period | Coulomb | fn y | ζ y | fn z | ζ z |")
print("| --- | --- | --- | --- | --- | --- | --- | --- |")
for w in ["damped-oscillation", "damped-oscillation-2hz"]:
    table = {c: rows(f"{w}-{c}") for c in ["on", "off"]}
    for s in ["reference", "encoders"]:
        for p in ["0.00025", "0.001", "0.002"]:
            for c in ["on", "off"]:
                r = next(r for r in table[c] if s in r["controller.sensing"] and float(r["rates.control_period_s"]) == float(p))
                print(f"| {w} | {s} | {float(p)*1e3:g} ms | {c} | {f(r['fit_fn_y_hz'])} | {f(r['fit_zeta_y'])} | {f(r['fit_fn_z_hz'])} | {f(r['fit_zeta_z'])} |")
print()
print("| paper chain with … | ζ y | ζ z |")
print("| --- | --- | --- |")
for r in rows("parts"):
    print(f"| {r['variant']} | {f(r['fit_zeta_y'])} | {f(r['fit_zeta_z'])} |")
for name, head in [("estimators", "acceleration estimate"), ("models", "controller's model")]:
    print()
    print(f"| {head} | ξ 70 %: fn | ζ | RMS | ξ 50 %: fn | ζ | RMS | peak \\|τ\\| / tick RMS, ξ 50 % |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    t = rows(name)
    for v in dict.fromkeys(r["variant"] for r in t):
        a = next(r for r in t if r["variant"] == v and "70" in r["controller.target.xi_pct"])
        b = next(r for r in t if r["variant"] == v and "50" in r["controller.target.xi_pct"])
        print(f"| {v} | {f(a['step_fn_hz'])} | {f(a['step_zeta'])} | {f(a['step_rms_rad'], 4)} | {f(b['step_fn_hz'])} | {f(b['step_zeta'])} | {f(b['step_rms_rad'], 4)} | {f(b['tau_peak_j2_nm'], 2)} / {f(b['tau_tick_rms_j2_nm'])} |")
PY
