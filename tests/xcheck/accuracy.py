"""Accuracy against cost: the Rapier plant's integration and MuJoCo's, each against a converged
reference, passive and under a world's recorded torque sequence (issue 37; docs/performance.md).

usage: accuracy.py DIR [DIR ...] [--png OUT.png] [--md OUT.md]

Each DIR is what `ddarm accuracy --world NAME --out-dir DIR` wrote: the plant's arm as URDF
(`arm.urdf`), the torque sequence held over each control period (`sequence.csv`), and the Rapier
plant's open-loop runs over a grid of physics steps and solver substeps (`rapier.csv`, q every
10 ms). Here MuJoCo (PyPI `mujoco`) loads the same URDF — joint limits off (the plant has none;
its watchdog ends a run there) and frictionloss 0 (the plant's dry friction is off in these
runs), the URDF's damping kept as the plant's viscous friction — and integrates the same
torques as `qfrc_applied` from the same start at rest:

- **the reference**: RK4 at the control period / 512; its own error is estimated by RK4 at
  / 256 (printed: it must be far below every error on the curve);
- **the curve**: Euler, implicitfast and RK4 at the control period / 2^k, k = 0 … 6.

For every run: the largest |Δq| over the joints and over the samples up to 2 s and up to 10 s,
against the wall time per simulated second. MuJoCo is timed through `mujoco.rollout` (the
stepping loop in C, the torque set per step from an array), best of 3; the plant by `ddarm
accuracy` (its stepping loop, one run). Both on one core of this machine, one after the other.
"""

import csv
import sys
import time
from pathlib import Path

import mujoco
import numpy as np
from mujoco import rollout

SAMPLE_S = 0.01
HORIZONS_S = (2.0, 10.0)
INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}
REF_DIV = 512
# The most steps one rollout call holds (its states are kept in memory).
MAX_STEPS = 400_000


def read_csv(path):
    rows = list(csv.DictReader(open(path)))
    return rows


def load(d: Path):
    seq = read_csv(d / "sequence.csv")
    tau = np.array([[float(v) for k, v in r.items() if k != "t_s"] for r in seq])
    hold_s = float(seq[1]["t_s"]) - float(seq[0]["t_s"])
    runs = {}
    for r in read_csv(d / "rapier.csv"):
        key = (r["case"], float(r["step_s"]), int(r["substeps"]))
        run = runs.setdefault(key, {"world": r["world"] == "1", "cost": float(r["wall_s_per_sim_s"]), "t": [], "q": []})
        run["t"].append(float(r["t_s"]))
        run["q"].append([float(v) for k, v in r.items() if k.startswith("q")])
    for run in runs.values():
        run["t"] = np.array(run["t"])
        run["q"] = np.array(run["q"])
    return tau, hold_s, runs


def mujoco_run(urdf: str, q0, tau, hold_s, div, integrator, duration_s, repeat=3):
    """q every SAMPLE_S from t = 0, and the best wall time per simulated second."""
    model = mujoco.MjModel.from_xml_path(urdf)
    model.jnt_limited[:] = 0
    model.dof_frictionloss[:] = 0.0
    model.opt.timestep = hold_s / div
    model.opt.integrator = integrator
    data = mujoco.MjData(model)
    if model.nv != len(q0):
        raise SystemExit(f"{urdf}: MuJoCo reads {model.nv} joints, the plant has {len(q0)}")
    holds = int(round(duration_s / hold_s))
    ctrl = np.zeros((holds, model.nv)) if tau is None else tau[:holds]
    if len(ctrl) < holds:
        ctrl = np.vstack([ctrl, np.zeros((holds - len(ctrl), model.nv))])
    mujoco.mj_resetData(model, data)
    data.qpos[:] = q0
    mujoco.mj_forward(model, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state0, spec)
    every = int(round(SAMPLE_S / (hold_s / div)))
    # One rollout call for the whole run where it fits in memory (the timed runs); the fine
    # reference goes in chunks of whole samples.
    per_sample = int(round(SAMPLE_S / hold_s))
    chunk_holds = max(1, MAX_STEPS // (div * per_sample)) * per_sample
    best = float("inf")
    for _ in range(repeat):
        samples = [np.asarray(q0, dtype=float)]
        state = state0.copy()
        wall = 0.0
        for h0 in range(0, holds, chunk_holds):
            part = np.repeat(ctrl[h0 : h0 + chunk_holds], div, axis=0)
            t0 = time.perf_counter()
            out, _ = rollout.rollout(model, data, state, part, control_spec=mujoco.mjtState.mjSTATE_QFRC_APPLIED)
            wall += time.perf_counter() - t0
            out = out[0]
            # FULLPHYSICS = time, qpos, qvel, act, …: qpos follows the time.
            samples.extend(out[every - 1 :: every, 1 : 1 + model.nq])
            state = out[-1].copy()
        best = min(best, wall)
    q = np.array(samples)
    return q, best / duration_s


def worst(q, ref, t, horizon):
    n = min(len(q), len(ref))
    sel = t[:n] <= horizon + 1e-9
    d = np.abs(q[:n][sel] - ref[:n][sel])
    return float(d.max()) if np.isfinite(d).all() else float("inf")


def arm(d: Path):
    tau, hold_s, runs = load(d)
    urdf = str(d / "arm.urdf")
    any_run = next(iter(runs.values()))
    q0 = any_run["q"][0]
    duration_s = float(any_run["t"][-1])
    t = np.arange(len(any_run["t"])) * SAMPLE_S
    points = []
    for case in ("passive", "torques"):
        seq = None if case == "passive" else tau
        ref, _ = mujoco_run(urdf, q0, seq, hold_s, REF_DIV, INTEGRATORS["RK4"], duration_s, repeat=1)
        half, _ = mujoco_run(urdf, q0, seq, hold_s, REF_DIV // 2, INTEGRATORS["RK4"], duration_s, repeat=1)
        ref_err = [worst(half, ref, t, h) for h in HORIZONS_S]
        print(f"{d.name} {case}: reference RK4 at {hold_s / REF_DIV * 1e6:.3f} µs; RK4 at twice its step differs by "
              f"{ref_err[0]:.1e} rad (2 s), {ref_err[1]:.1e} rad (10 s)")
        for name, integ in INTEGRATORS.items():
            for k in range(7):
                q, cost = mujoco_run(urdf, q0, seq, hold_s, 2**k, integ, duration_s)
                points.append(dict(arm=d.name, case=case, who=f"MuJoCo {name}", step_s=hold_s / 2**k, cost=cost,
                                   err=[worst(q, ref, t, h) for h in HORIZONS_S], world=False, ref=ref_err))
        for (c, step_s, sub), run in sorted(runs.items()):
            if c != case:
                continue
            points.append(dict(arm=d.name, case=case, who=f"Rapier, {sub} substep{'s' if sub > 1 else ''}",
                               step_s=step_s, cost=run["cost"], err=[worst(run["q"], ref, t, h) for h in HORIZONS_S],
                               world=run["world"], ref=ref_err))
    return points


def table(points):
    out = ["| arm | case | integrator | step | wall s per sim s | largest \\|Δq\\| to 2 s | to 10 s |",
           "| --- | --- | --- | --- | --- | --- | --- |"]
    for p in points:
        mark = " (the world's)" if p["world"] else ""
        out.append(f"| {p['arm']} | {p['case']} | {p['who']}{mark} | {p['step_s'] * 1e6:.2f} µs | {p['cost']:.2e} | "
                   f"{p['err'][0]:.1e} | {p['err'][1]:.1e} |")
    return "\n".join(out)


def equal_accuracy(points):
    """For each arm, case and horizon: the world's own Rapier run, and the cheapest MuJoCo run
    at least as accurate, with the ratio of their costs (MuJoCo's over Rapier's: the speed of
    the plant at equal accuracy, as a fraction of MuJoCo's)."""
    out = ["| arm | case | to | the world's step: error, wall s per sim s | cheapest MuJoCo run as accurate | plant speed as a fraction of MuJoCo's |",
           "| --- | --- | --- | --- | --- | --- |"]
    for p in points:
        if not p["world"]:
            continue
        for hi, h in enumerate(HORIZONS_S):
            if p["ref"][hi] > 1e-3 * max(p["err"][hi], 1e-300):
                continue  # the reference has not converged this far: no reading
            rivals = [r for r in points if r["arm"] == p["arm"] and r["case"] == p["case"] and r["who"].startswith("MuJoCo")
                      and r["err"][hi] <= p["err"][hi]]
            if not rivals:
                out.append(f"| {p['arm']} | {p['case']} | {h:.0f} s | {p['err'][hi]:.1e} rad, {p['cost']:.2e} | none on the grid | — |")
                continue
            best = min(rivals, key=lambda r: r["cost"])
            out.append(f"| {p['arm']} | {p['case']} | {h:.0f} s | {p['err'][hi]:.1e} rad, {p['cost']:.2e} | {best['who']} at "
                       f"{best['step_s'] * 1e6:.0f} µs: {best['err'][hi]:.1e} rad, {best['cost']:.2e} | {best['cost'] / p['cost']:.3f} |")
    return "\n".join(out)


def figure(points, png):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    arms = list(dict.fromkeys(p["arm"] for p in points))
    cols = [(c, i) for c in ("passive", "torques") for i in range(len(HORIZONS_S))]
    fig, axes = plt.subplots(len(arms), len(cols), figsize=(4.2 * len(cols), 3.6 * len(arms)), squeeze=False)
    styles = {"MuJoCo Euler": ("tab:blue", "o"), "MuJoCo implicitfast": ("tab:cyan", "s"), "MuJoCo RK4": ("tab:purple", "^"),
              "Rapier, 1 substep": ("tab:red", "v"), "Rapier, 2 substeps": ("tab:orange", "D"), "Rapier, 4 substeps": ("tab:brown", "P")}
    for r, a in enumerate(arms):
        for c, (case, hi) in enumerate(cols):
            ax = axes[r][c]
            sel = [p for p in points if p["arm"] == a and p["case"] == case]
            for who in dict.fromkeys(p["who"] for p in sel):
                ps = sorted((p for p in sel if p["who"] == who), key=lambda p: p["cost"])
                col, mk = styles.get(who, ("k", "x"))
                ax.loglog([p["cost"] for p in ps], [max(p["err"][hi], 1e-12) for p in ps], marker=mk, color=col,
                          label=who, ms=4, lw=1)
                for p in ps:
                    if p["world"]:
                        ax.loglog([p["cost"]], [max(p["err"][hi], 1e-12)], marker="*", color="k", ms=14, ls="none",
                                  label="the world's step")
            ref = sel[0]["ref"][hi]
            if ref > 1e-3:
                ax.text(0.5, 0.5, f"no converged reference:\nRK4 at twice its step\ndiffers by {ref:.1e} rad\n(chaotic motion)",
                        transform=ax.transAxes, ha="center", va="center", fontsize=9)
            ax.axhline(max(ref, 1e-12), color="grey", ls=":", lw=1, label="reference's own error")
            ax.axhline(2e-3, color="grey", ls="--", lw=1, label="2e-3 rad")
            ax.set_title(f"{a}: {case}, to {HORIZONS_S[hi]:.0f} s", fontsize=10)
            ax.set_xlabel("wall s per simulated s")
            ax.set_ylabel("largest |Δq| vs RK4 reference, rad")
            ax.grid(True, which="major", alpha=0.3)
            ax.set_ylim(1e-12, 10)
    handles, labels = axes[0][0].get_legend_handles_labels()
    seen = dict(zip(labels, handles))
    fig.legend(seen.values(), seen.keys(), loc="lower center", ncol=5, fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(png, dpi=90)
    print(f"figure {png}")


def main(args):
    png = md = None
    dirs = []
    it = iter(args)
    for a in it:
        if a == "--png":
            png = next(it)
        elif a == "--md":
            md = next(it)
        else:
            dirs.append(Path(a))
    points = [p for d in dirs for p in arm(d)]
    text = table(points) + "\n\n" + equal_accuracy(points)
    print(text)
    if md:
        Path(md).write_text(text + "\n")
    if png:
        figure(points, png)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
