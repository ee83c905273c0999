"""The exported arm in MuJoCo swings as the Rapier plant does.

Usage: python mujoco_check.py ARM.urdf SWING_A.csv STEP_A_S [SWING_B.csv STEP_B_S]

MuJoCo (PyPI `mujoco`) loads the URDF that `ddarm export` wrote for a world with no control
and no Coulomb friction; from the CSV's first sample (the plant's absolute angles θ2, θ3 at
rest, mapped to MuJoCo's relative q = (θ2, θ3 − θ2)) it integrates the passive swing at the
plant's own physics step, and compares θ with the plant's at every recorded sample: the largest
|Δθ| per joint must be ≤ 2e-3 rad (issue 27). Given a second swing at another step, it also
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
    theta = np.array([[float(r[f"plant/joint{j}/q_rad"]) for j in (2, 3)] for r in rows])
    data.qpos[:] = [theta[0, 0], theta[0, 1] - theta[0, 0]]
    mujoco.mj_forward(model, data)
    ours = np.empty_like(theta)
    for i, ti in enumerate(t):
        while data.time < ti - 0.5 * step_s:
            mujoco.mj_step(model, data)
        ours[i] = [data.qpos[0], data.qpos[0] + data.qpos[1]]
    worst = np.abs(ours - theta).max(axis=0)
    print(
        f"mujoco {mujoco.__version__}: {t[-1]:.1f} s swing at {1e6 * step_s:.0f} µs steps "
        f"(damping {model.dof_damping.tolist()}, frictionloss {model.dof_frictionloss.tolist()}): "
        f"largest |Δθ| joint 2 {worst[0]:.2e} rad, joint 3 {worst[1]:.2e} rad (≤ {TOL_RAD:g})"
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
