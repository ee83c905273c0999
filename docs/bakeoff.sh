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
#   paper/plant-model      the paper's chain on the plant's own numbers as the model: what the
#                          identified model's error costs (a bound, not sensorless-realistic)
#   reference/plant-model  the true state and the plant's numbers: only the law, the period and
#                          the output chain are left (the floor of any estimator on this arm)
# Usage: docs/bakeoff.sh [OUT_DIR]   (about 5 minutes on 2 cores)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-recordings/bakeoff}
mid="estimator.predict='mid-hold'"
kal="estimator.acceleration='kalman'"
# The whole improved chain: the six overrides a world's case gets from `chain = "improved"`
# (IMPROVED_CHAIN in src/input/file.rs); a sweep variant takes overrides, so they are spelled out.
imp="$kal $mid controller.feedback='force' estimator.force='momentum' estimator.momentum_hz=80.0"
# The plant's own numbers (Table 3) as the controller's model, as docs/effects-sweep.sh gives them.
plant="model.link2={inertia_kgm2=0.1871,viscous_nms_rad=0.057,coulomb_nm=0.4998} model.link3={inertia_kgm2=0.0351,viscous_nms_rad=0.001,coulomb_nm=0.0031}"
variants=(
  --variant "paper: estimator.lead_s=0.0"
  --variant "paper+midhold: $mid"
  --variant "kalman: $kal"
  --variant "kalman+midhold: $kal $mid"
  --variant "force-residual: $kal $mid controller.feedback='force'"
  --variant "improved: $imp"
  --variant "force-sensor: $imp controller.sensing='force-sensor'"
  --variant "reference: controller.sensing='reference'"
  --variant "paper/plant-model: estimator.lead_s=0.0 $plant"
  --variant "reference/plant-model: controller.sensing='reference' $plant"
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
    ("surface", [("normal N", "normal_force_mean_n"), ("F̂ err 20 ms N", "force_est_err_20ms_rms_n"), ("F̂ err %", "err_pct"), ("F̂ err period N", "force_est_err_period_rms_n"), ("F̂ lag s", "force_est_lag_s"), ("gap s", "contact_gap_s")]),
    ("obstacle", [("gap s", "contact_gap_s"), ("normal N", "normal_force_mean_n"), ("F̂ err 20 ms N", "force_est_err_20ms_rms_n")]),
]:
    table = list(csv.DictReader(open(f"{out}/{name}/summary.csv")))
    for r in table:  # the force estimate's error as a share of the mean normal force
        try:
            r["err_pct"] = str(100.0 * float(r["force_est_err_20ms_rms_n"]) / float(r["normal_force_mean_n"]))
        except (KeyError, ValueError, ZeroDivisionError):
            r["err_pct"] = "nan"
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

# The figure: one panel per experiment, a bar per variant, the assigned (ideal) value as a
# dashed line; plain SVG (no plotting library needed).
def num(v):
    try:
        x = float(v)
        return x if x == x else None
    except ValueError:
        return None
def series(name, key, pick=lambda r: True):
    return [(r["variant"], num(r[key]), "fault") for r in csv.DictReader(open(f"{out}/{name}/summary.csv")) if pick(r)]
def err_pct(r):
    # A variant that presses with many times Kz × depth (0.19 N) is not holding the surface: its
    # estimate's error as a share of that force says nothing; it is marked, not drawn.
    e, n = num(r["force_est_err_20ms_rms_n"]), num(r["normal_force_mean_n"])
    if e is None or not n:
        return (r["variant"], None, "fault")
    if n > 1.0:
        return (r["variant"], None, f"unstable: {n:.0f} N")
    return (r["variant"], 100.0 * e / n, None)
surface_pct = [err_pct(r) for r in csv.DictReader(open(f"{out}/surface/summary.csv"))]
panels = [
    ("link2-step, ξ 70 %: realised ζ", series("link2-step", "step_zeta", lambda r: "70" in r["controller.target.xi_pct"]), 0.1),
    ("link2-step, ξ 50 %: realised ζ", series("link2-step", "step_zeta", lambda r: "50" in r["controller.target.xi_pct"]), 0.1),
    ("damped (a), y: realised ζ", series("damped-a", "fit_zeta_y"), 0.1),
    ("collision: implied mass (kg)", series("collision", "implied_mass_kg"), 0.473),
    ("surface: F̂ error vs 20 ms truth, % of the normal force", surface_pct, 10.0),
    ("obstacle: longest gap (s)", series("obstacle", "contact_gap_s"), 0.0),
]
W, H, cols = 460, 300, 3
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W*cols+60}" height="{H*2+40}" font-family="sans-serif" font-size="11">',
       '<rect width="100%" height="100%" fill="white"/>',
       f'<text x="{W*cols/2}" y="24" font-size="16" text-anchor="middle">The bake-off (docs/bakeoff.md): red the paper chain, blue beyond it, grey the bounds (force sensor, true state, the plant’s own model); dashed: the assigned value</text>']
for i, (title, data, ideal) in enumerate(panels):
    ox, oy = (i % cols) * W, 40 + (i // cols) * H
    vals = [v for _, v, _ in data if v is not None] + [ideal]
    top = max(vals) * 1.15 or 1.0
    cap = 5.0 * max(ideal, sorted(vals)[len(vals) // 2])  # bars above this are drawn cut, value written
    top = min(top, cap * 1.15)
    bot = min(0.0, min(vals) * 1.15)
    x0, y0, pw, ph = ox + 50, oy + 30, W - 70, H - 110
    y = lambda v: y0 + ph * (top - v) / (top - bot)
    svg.append(f'<text x="{ox + W/2}" y="{oy + 18}" font-size="13" text-anchor="middle">{title}</text>')
    svg.append(f'<line x1="{x0}" y1="{y(0)}" x2="{x0+pw}" y2="{y(0)}" stroke="#888"/>')
    for t in [bot, (bot + top) / 2, top]:
        svg.append(f'<text x="{x0-4}" y="{y(t)+4}" text-anchor="end">{t:.3g}</text>')
    bw = pw / max(len(data), 1)
    for j, (name, v, note) in enumerate(data):
        bx = x0 + j * bw
        bound = name in ("force-sensor", "reference") or name.endswith("/plant-model")
        color = "#999" if bound else ("#dc3c28" if name.startswith("paper") else "#2870dc")
        if v is None:
            svg.append(f'<text transform="translate({bx+bw/2+4},{y(0)-6}) rotate(-90)" font-size="10">{note}</text>')
        else:
            vv = min(v, top)
            svg.append(f'<rect x="{bx+3}" y="{min(y(vv), y(0))}" width="{bw-6}" height="{abs(y(0)-y(vv))}" fill="{color}"/>')
            label = f"{v:.3g}" + (" ↑" if v > top else "")
            svg.append(f'<text x="{bx+bw/2}" y="{max(min(y(vv), y(0))-3, oy+28)}" text-anchor="middle">{label}</text>')
        svg.append(f'<text transform="translate({bx+bw/2},{y0+ph+8}) rotate(40)" font-size="10">{name}</text>')
    svg.append(f'<line x1="{x0}" y1="{y(ideal)}" x2="{x0+pw}" y2="{y(ideal)}" stroke="black" stroke-dasharray="6,4"/>')
svg.append("</svg>")
open("docs/figures/bakeoff.svg", "w").write("\n".join(svg) + "\n")
print("figure     docs/figures/bakeoff.svg")
PY
