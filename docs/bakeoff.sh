#!/usr/bin/env bash
# The bake-off (issues 16, 24, 25): every estimator × law on the experiment worlds, with the
# realistic defaults (the least-squares identified model, output chain, 8000 p/r encoders, Table 3 friction), one
# sweep per world with the same variants, merged into one table: docs/bakeoff.md (and
# recordings/bakeoff/). Every row carries the torque it commanded (peak, tick-to-tick RMS,
# ticks at the controller's clamp) beside what it is judged by.
#   paper            the paper's chain: four-point stencil + 50 Hz low-pass, acceleration feedback
#   paper+midhold    the same, the law on the state predicted to mid-hold (+ the output delay)
#   kalman           the edge Kalman filter's θ, θ̇, θ̈ = a_m + d̂ (no-edge ticks as measurements),
#                    acceleration feedback
#   kalman+midhold   both
#   improved-v1      the first improved chain (session 8): kalman + mid-hold + inertia shaping by
#                    the momentum observer's F̂ at 80 Hz — it chattered (issue 24)
#   improved         the improved chain (IMPROVED_CHAIN in src/input/file.rs, spelled out below):
#                    edge-only Kalman filter, the residual's F̂ at 15 % of the edge rate, planned
#                    Coulomb sign, mid-hold, inertia shaping, the paper's law in a held contact
#   improved/…       the improved chain with one of its parts undone (the causes, issue 24):
#     /measure       no-edge ticks as measurements again (the pulse cell acts as a wall on d̂)
#     /momentum      the momentum observer's F̂ (it differentiates the filter's rate)
#     /full-rate     F̂ not low-passed at the edge rate
#     /no-fallback   inertia shaping in a held contact too
#   improved/delay×0.5, ×1.5   the plant's output delay half, 1.5 times the controller's belief
#                              (1 ms + 1/(2π·500 Hz) = 1.318 ms): its [actuation] scaled, its
#                              [controller.drive] not
#   improved/inertia×1.1, ×0.9 the model's inertia 10 % heavier, lighter
#   improved+adapt   the improved chain learning each joint's Coulomb friction online in free
#                    motion (estimator.adapt_coulomb_tau_s = 2 s; issue 25), frozen in contact
#   improved/paper-model, paper/paper-model, improved/paper-model+adapt
#                    the same chains on the paper method's model file
#                    (models/identified-paper.toml: D2 +3.6 %, Cf2 −0.8 %) in place of the
#                    least-squares one (models/identified.toml, the worlds' default; issue 25)
#   force-sensor     the improved chain fed the true tip force: the bound, not sensorless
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
v1="$kal $mid controller.feedback='force' estimator.force='momentum' estimator.momentum_hz=80.0"
# The improved chain: the overrides a world's case gets from `chain = "improved"`
# (IMPROVED_CHAIN in src/input/file.rs); a sweep variant takes overrides, so they are spelled out.
imp="$kal estimator.kalman_no_edge='project' estimator.kalman_disturbance_psd=1e5 $mid controller.feedback='force' estimator.force='residual' estimator.force_edge_share=0.15 estimator.coulomb_sign='planned' controller.fallback.enabled=true estimator.force_window_s=0.02 controller.drive.quantize_commands=true"
# The paper method's model file (identify --method paper) in place of the least-squares one.
pm="model.file='../models/identified-paper.toml'"
# The plant's own numbers (Table 3) as the controller's model, as docs/effects-sweep.sh gives them.
plant="model.link2={inertia_kgm2=0.1871,viscous_nms_rad=0.057,coulomb_nm=0.4998} model.link3={inertia_kgm2=0.0351,viscous_nms_rad=0.001,coulomb_nm=0.0031}"
variants=(
  --variant "paper: estimator.lead_s=0.0"
  --variant "paper+midhold: $mid"
  --variant "kalman: $kal"
  --variant "kalman+midhold: $kal $mid"
  --variant "improved-v1: $v1"
  --variant "improved: $imp"
  --variant "improved/measure: $imp estimator.kalman_no_edge='measure'"
  --variant "improved/momentum: $imp estimator.force='momentum' estimator.momentum_hz=80.0"
  --variant "improved/full-rate: $imp estimator.force_edge_share=0.0"
  --variant "improved/no-fallback: $imp controller.fallback.enabled=false estimator.force_window_s=0"
  --variant "improved/delay×0.5: $imp actuation.compute_delay_s=0.0005 actuation.amplifier_bandwidth_hz=1000.0"
  --variant "improved/delay×1.5: $imp actuation.compute_delay_s=0.0015 actuation.amplifier_bandwidth_hz=333.3333333333333"
  --variant "improved/inertia×1.1: $imp model.inertia_scale=1.1"
  --variant "improved/inertia×0.9: $imp model.inertia_scale=0.9"
  --variant "improved+adapt: $imp estimator.adapt_coulomb_tau_s=2.0"
  --variant "improved/paper-model: $imp $pm"
  --variant "improved/paper-model+adapt: $imp $pm estimator.adapt_coulomb_tau_s=2.0"
  --variant "paper/paper-model: estimator.lead_s=0.0 $pm"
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
paper_obstacle=(--set "controller.target={mode='ratio',reference_mass_kg=4.727,xi_pct=[10.0,5.0],fn_hz=[1.0,1.0],zeta=[0.5,0.5]}" --set "contact.tip_radius_m=0.02" --set "initial.elbow='positive'" --set "x0.start=[-0.15,-0.38]")
run link2-step link2-step --grid "controller.target.xi_pct=[70.0],[50.0]"
run damped-a damped-oscillation --no-coulomb
run damped-b damped-oscillation-2hz --no-coulomb
run collision collision --set "controller.acceleration_term=true"
run surface surface
run obstacle obstacle
run obstacle-paper obstacle "${paper_obstacle[@]}"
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
    ("surface", [("normal N", "normal_force_mean_n"), ("touching N", "normal_force_touching_n"), ("touching %", "touch_pct"), ("F̂ err 20 ms N", "force_est_err_20ms_rms_n"), ("F̂ err %", "err_pct"), ("F̂ err period N", "force_est_err_period_rms_n"), ("F̂ lag s", "force_est_lag_s"), ("gap s", "contact_gap_s")]),
    ("obstacle", [("gap s", "contact_gap_s"), ("normal N", "normal_force_mean_n"), ("touching N", "normal_force_touching_n"), ("F̂ err 20 ms N", "force_est_err_20ms_rms_n")]),
    ("obstacle-paper", [("gap s", "contact_gap_s"), ("ends at y m", "contact_final_y_m"), ("normal N", "normal_force_mean_n"), ("touching N", "normal_force_touching_n")]),
]:
    table = list(csv.DictReader(open(f"{out}/{name}/summary.csv")))
    for r in table:  # the force estimate's error as a share of the mean normal force
        try:
            r["err_pct"] = str(100.0 * float(r["force_est_err_20ms_rms_n"]) / float(r["normal_force_mean_n"]))
        except (KeyError, ValueError, ZeroDivisionError):
            r["err_pct"] = "nan"
        try:
            r["touch_pct"] = str(100.0 * float(r["contact_share"]))
        except (KeyError, ValueError):
            r["touch_pct"] = "nan"
    rows.append(f"\n### {name}\n")
    head = ["variant"] + [c for c, _ in cols] + ["peak j2 N·m", "tick RMS j2", "peak j3 N·m", "tick RMS j3", "clamped ticks", "saturated steps", "fault"]
    rows.append("| " + " | ".join(head) + " |")
    rows.append("|" + " --- |" * len(head))
    for r in table:
        vals = [r["variant"]] + [f(r[k]) if k in r else "?" for _, k in cols]
        vals += [f(r["tau_peak_j2_nm"], 2), f(r["tau_tick_rms_j2_nm"], 3), f(r["tau_peak_j3_nm"], 2), f(r["tau_tick_rms_j3_nm"], 3)]
        vals += [f(r["clamped_ticks"], 0), f(r["saturated_steps"], 0), f(r["fault"], 0)]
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
    # A variant whose touches hit with many times Kz × depth (0.19 N) is not holding the surface: its
    # estimate's error as a share of that force says nothing; it is marked, not drawn.
    e, n = num(r["force_est_err_20ms_rms_n"]), num(r["normal_force_mean_n"])
    touching = num(r["normal_force_touching_n"])
    if e is None or not n:
        return (r["variant"], None, "fault")
    if touching is not None and touching > 1.0:
        return (r["variant"], None, f"unstable: {touching:.0f} N per touch")
    return (r["variant"], 100.0 * e / n, None)
surface_pct = [err_pct(r) for r in csv.DictReader(open(f"{out}/surface/summary.csv"))]
def paper_value(name, key, pick=lambda r: True):
    return next(num(r[key]) for r in csv.DictReader(open(f"{out}/{name}/summary.csv")) if pick(r) and r["variant"] == "paper")
xi50 = lambda r: "50" in r["controller.target.xi_pct"]
# Torque panels: the dashed line is the goal, twice the paper chain's tick RMS (issue 24).
panels = [
    ("link2-step, ξ 70 %: realised ζ", series("link2-step", "step_zeta", lambda r: "70" in r["controller.target.xi_pct"]), 0.1),
    ("link2-step, ξ 50 %: realised ζ", series("link2-step", "step_zeta", xi50), 0.1),
    ("damped (a), Coulomb off, y: realised ζ", series("damped-a", "fit_zeta_y"), 0.1),
    ("collision: implied mass (kg)", series("collision", "implied_mass_kg"), 0.473),
    ("surface: F̂ error vs 20 ms truth, % of the normal force", surface_pct, 10.0),
    ("obstacle, the paper's numbers: longest gap (s)", series("obstacle-paper", "contact_gap_s"), 0.0),
    ("collision: tick RMS of τ2 (N·m); dashed 2× the paper's", series("collision", "tau_tick_rms_j2_nm"), 2 * paper_value("collision", "tau_tick_rms_j2_nm")),
    ("link2-step, ξ 50 %: tick RMS of τ2 (N·m)", series("link2-step", "tau_tick_rms_j2_nm", xi50), 2 * paper_value("link2-step", "tau_tick_rms_j2_nm", xi50)),
    ("surface: tick RMS of τ2 (N·m)", series("surface", "tau_tick_rms_j2_nm"), 2 * paper_value("surface", "tau_tick_rms_j2_nm")),
]
W, H, cols = 520, 320, 3
rows_n = (len(panels) + cols - 1) // cols
svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W*cols+60}" height="{H*rows_n+50}" font-family="sans-serif" font-size="11">',
       '<rect width="100%" height="100%" fill="white"/>',
       f'<text x="{W*cols/2}" y="20" font-size="15" text-anchor="middle">The bake-off (docs/bakeoff.md): red the paper chain, blue the improved chain, light blue its variants and the first version, grey the bounds</text>',
       f'<text x="{W*cols/2}" y="36" font-size="12" text-anchor="middle">dashed: the assigned value; in the torque panels twice the paper chain (the goal of issue 24); ↑ a bar cut at the panel top</text>']
for i, (title, data, ideal) in enumerate(panels):
    ox, oy = (i % cols) * W, 48 + (i // cols) * H
    vals = [v for _, v, _ in data if v is not None] + [ideal]
    top = max(vals) * 1.15 or 1.0
    cap = 5.0 * max(ideal, sorted(vals)[len(vals) // 2])  # bars above this are drawn cut, value written
    top = min(top, cap * 1.15)
    bot = min(0.0, min(vals) * 1.15)
    x0, y0, pw, ph = ox + 50, oy + 30, W - 70, H - 150
    y = lambda v: y0 + ph * (top - v) / (top - bot)
    svg.append(f'<text x="{ox + W/2}" y="{oy + 18}" font-size="13" text-anchor="middle">{title}</text>')
    svg.append(f'<line x1="{x0}" y1="{y(0)}" x2="{x0+pw}" y2="{y(0)}" stroke="#888"/>')
    for t in [bot, (bot + top) / 2, top]:
        svg.append(f'<text x="{x0-4}" y="{y(t)+4}" text-anchor="end">{t:.3g}</text>')
    bw = pw / max(len(data), 1)
    for j, (name, v, note) in enumerate(data):
        bx = x0 + j * bw
        bound = name in ("force-sensor", "reference") or name.endswith("/plant-model")
        color = "#999" if bound else ("#dc3c28" if name.startswith("paper") else ("#2870dc" if name == "improved" else "#8cb4ec"))
        if v is None:
            svg.append(f'<text transform="translate({bx+bw/2+4},{y(0)-6}) rotate(-90)" font-size="10">{note}</text>')
        else:
            vv = min(v, top)
            svg.append(f'<rect x="{bx+3}" y="{min(y(vv), y(0))}" width="{bw-6}" height="{abs(y(0)-y(vv))}" fill="{color}"/>')
            label = f"{v:.3g}" + (" ↑" if v > top else "")
            svg.append(f'<text x="{bx+bw/2}" y="{max(min(y(vv), y(0))-3, oy+28)}" text-anchor="middle" font-size="8">{label}</text>')
        svg.append(f'<text transform="translate({bx+bw/2-3},{y0+ph+8}) rotate(60)" font-size="9">{name}</text>')
    svg.append(f'<line x1="{x0}" y1="{y(ideal)}" x2="{x0+pw}" y2="{y(ideal)}" stroke="black" stroke-dasharray="6,4"/>')
svg.append("</svg>")
open("docs/figures/bakeoff.svg", "w").write("\n".join(svg) + "\n")
print("figure     docs/figures/bakeoff.svg")
PY
