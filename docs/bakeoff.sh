#!/usr/bin/env bash
# The bake-off (issue 16): every estimator × law on the experiment worlds, with the realistic
# defaults (identified model, output chain, 8000 p/r encoders, Table 3 friction), one sweep per
# world with the same variants, merged into one table: docs/bakeoff.md (and recordings/bakeoff/).
#   paper            the paper's chain: four-point stencil + 50 Hz low-pass, acceleration feedback
#   paper+midhold    the same, the law on the state predicted to mid-hold (+ the output delay)
#   kalman           the edge Kalman filter's θ, θ̇, θ̈ = a_m + d̂, acceleration feedback
#   kalman+midhold   both
#   force-residual   kalman + mid-hold + inertia shaping by the model residual's F̂
#   improved         kalman + mid-hold + inertia shaping by the momentum observer's F̂ (80 Hz)
#   force-sensor     the improved law fed the true tip force: the bound, not sensorless
#   reference        the plant's true state fed to the paper's law: the law's own limit
# Usage: docs/bakeoff.sh [OUT_DIR]   (about 5 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-recordings/bakeoff}
mid="estimator.predict='mid-hold' estimator.output_delay_s=0.001318"
kal="estimator.acceleration='kalman'"
# The whole improved chain: the six overrides a world's case gets from `chain = "improved"`
# (IMPROVED_CHAIN in src/input/file.rs); a sweep variant takes overrides, so they are spelled out.
imp="$kal $mid controller.feedback='force' estimator.force='momentum' estimator.momentum_hz=80.0"
variants=(
  --variant "paper: estimator.lead_s=0.0"
  --variant "paper+midhold: $mid"
  --variant "kalman: $kal"
  --variant "kalman+midhold: $kal $mid"
  --variant "force-residual: $kal $mid controller.feedback='force'"
  --variant "improved: $imp"
  --variant "force-sensor: $imp controller.sensing='force-sensor'"
  --variant "reference: controller.sensing='reference'"
)
run() { # NAME WORLD [ARGS...]
  local name=$1 world=$2; shift 2
  cargo run -q -- sweep --world "$world" "${variants[@]}" --no-recordings --quiet \
    --out-dir "$out/$name" "$@" >/dev/null
  echo "swept $name"
}
run link2-step link2-step --grid "controller.target.xi_pct=[70.0],[50.0]"
run damped-a damped-oscillation --no-coulomb
run damped-b damped-oscillation-2hz --no-coulomb
run collision collision
run surface surface
run obstacle obstacle
python3 - "$out" docs/bakeoff.md <<'PY'
import csv, sys
out, md = sys.argv[1], sys.argv[2]
def f(v, d=3):
    try:
        x = float(v)
    except ValueError:
        return v
    return "–" if x != x else f"{x:.{d}f}"
rows = []
for name, cols in [
    ("link2-step", [("ξ", "controller.target.xi_pct"), ("fn Hz", "step_fn_hz"), ("ζ", "step_zeta")]),
    ("damped-a", [("fn y", "fit_fn_y_hz"), ("ζ y", "fit_zeta_y"), ("fn z", "fit_fn_z_hz"), ("ζ z", "fit_zeta_z")]),
    ("damped-b", [("fn y", "fit_fn_y_hz"), ("ζ y", "fit_zeta_y"), ("fn z", "fit_fn_z_hz"), ("ζ z", "fit_zeta_z")]),
    ("collision", [("implied kg", "implied_mass_kg"), ("swing rad", "peak_swing_rad"), ("F̂ lag s", "force_est_lag_s")]),
    ("surface", [("normal N", "normal_force_mean_n"), ("F̂ err 20 ms N", "force_est_err_20ms_rms_n"), ("F̂ lag s", "force_est_lag_s"), ("gap s", "contact_gap_s")]),
    ("obstacle", [("gap s", "contact_gap_s"), ("normal N", "normal_force_mean_n"), ("F̂ err 20 ms N", "force_est_err_20ms_rms_n")]),
]:
    table = list(csv.DictReader(open(f"{out}/{name}/summary.csv")))
    rows.append(f"\n### {name}\n")
    head = ["variant"] + [c for c, _ in cols] + ["clipped steps", "fault"]
    rows.append("| " + " | ".join(head) + " |")
    rows.append("|" + " --- |" * len(head))
    for r in table:
        vals = [r["variant"]] + [f(r[k]) if k in r else "?" for _, k in cols]
        vals += [f(r["saturated_steps"], 0), f(r["fault"], 0)]
        rows.append("| " + " | ".join(vals) + " |")
text = open(md).read().split("<!-- table -->")[0] if __import__("os").path.exists(md) else ""
open(md, "w").write(text + "<!-- table -->\n" + "\n".join(rows) + "\n")
print(f"table      {md}")
PY
