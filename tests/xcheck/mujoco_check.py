"""The exported arm in MuJoCo swings as the Rapier plant does.

Usage: python mujoco_check.py ARM.urdf SWING_A.csv STEP_A_S [SWING_B.csv STEP_B_S]

MuJoCo (PyPI `mujoco`) loads the URDF that `ddarm export` wrote; from the swing's first sample,
at rest, it integrates the passive swing at the plant's own physics step and compares the joint
angles with the plant's at every sample: the largest |Δq| per joint must be ≤ 2e-3 rad (issue
27). A swing is either a world run's CSV (`--csv`, no control, no Coulomb friction: the plant's
absolute angles θ2, θ3, mapped to the URDF's relative q = (θ2, θ3 − θ2)) or a chain's passive
release (`sim::multibody::passive_release`, columns `q1_rad`, `q2_rad`, … already relative). Given a second swing at another step, it also
checks that the gap shrinks in proportion to the step (both integrators are first order: a gap
that does not shrink is a model difference, not integration error). Exits 1 on a failure.
"""

import csv
import sys

import mujoco
import numpy as np

TOL_RAD = 2e-3


def gap(urdf: str, swing: str, step_s: float) -> np.ndarray:
    model = mujoco.MjModel.from_xml_path(urdf)
    model.opt.timestep = step_s
    data = mujoco.MjData(model)
    rows = list(csv.DictReader(open(swing)))
    t = np.array([float(r["time_s"]) for r in rows])
    if "plant/joint2/q_rad" in rows[0]:
        theta = np.array([[float(r[f"plant/joint{j}/q_rad"]) for j in (2, 3)] for r in rows])
        q = np.column_stack([theta[:, 0], theta[:, 1] - theta[:, 0]])
    else:
        names = [k for k in rows[0] if k.startswith("q") and k.endswith("_rad")]
        q = np.array([[float(r[k]) for k in names] for r in rows])
    if model.nq != q.shape[1]:
        raise SystemExit(f"{urdf}: MuJoCo reads {model.nq} joints, the swing has {q.shape[1]}")
    data.qpos[:] = q[0]
    mujoco.mj_forward(model, data)
    ours = np.empty_like(q)
    for i, ti in enumerate(t):
        while data.time < ti - 0.5 * step_s:
            mujoco.mj_step(model, data)
        ours[i] = data.qpos
    worst = np.abs(ours - q).max(axis=0)
    gaps = ", ".join(f"joint {k + 1} {w:.2e}" for k, w in enumerate(worst))
    print(
        f"mujoco {mujoco.__version__}: {urdf.split('/')[-1]}, {t[-1]:.1f} s swing at "
        f"{1e6 * step_s:.0f} µs steps (damping {model.dof_damping.tolist()}, frictionloss "
        f"{model.dof_frictionloss.tolist()}): largest |Δq| {gaps} rad (≤ {TOL_RAD:g})"
    )
    return worst


def main(args: list[str]) -> int:
    a = gap(args[0], args[1], float(args[2]))
    ok = bool((a <= TOL_RAD).all())
    if len(args) >= 5:
        b = gap(args[0], args[3], float(args[4]))
        ok &= bool((b <= TOL_RAD).all())
        ratio = a.max() / b.max()
        steps = float(args[2]) / float(args[4])
        first_order = 0.8 * steps <= ratio <= 1.2 * steps
        print(
            f"the gap shrinks {ratio:.2f}× for a {steps:.2f}× shorter step: "
            f"{'first-order integration error' if first_order else 'NOT integration error alone'}"
        )
        ok &= first_order
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
