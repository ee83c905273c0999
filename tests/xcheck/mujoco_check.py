"""The exported arm in MuJoCo swings as the Rapier plant does.

Usage: python mujoco_check.py ARM.urdf SWING_A.csv STEP_A_S [SWING_B.csv STEP_B_S]

MuJoCo (PyPI `mujoco`) loads the URDF that `ddarm export` wrote; from the swing's first sample,
at rest, it integrates the passive swing at the plant's own physics step and compares the joint
angles with the plant's at every sample: the largest |Δq| per joint must be ≤ 2e-3 rad (issue
27) at the first swing's step. A swing is either a world run's CSV (`--csv`, no control, no Coulomb friction: the plant's
absolute angles θ2, θ3, mapped to the URDF's relative q = (θ2, θ3 − θ2)) or a chain's passive
release (`sim::multibody::passive_release`, columns `q1_rad`, `q2_rad`, … already relative). Given a second swing at another step, it
checks that the gap changes in proportion to the step (both integrators are first order: a gap
that does not shrink is a model difference, not integration error). Exits 1 on a failure.
"""

import csv
import sys

import mujoco
import numpy as np

TOL_RAD = 2e-3


def gap(urdf: str, swing: str, step_s: float) -> np.ndarray:
    """The largest |Δq| per joint between the plant's swing and MuJoCo's at `step_s`; also
    prints each one's distance from MuJoCo's RK4 at a quarter of the step (near the exact
    solution), which says how the gap splits between the two integrators."""
    q, t, ours = swing_pair(urdf, swing, step_s, mujoco.mjtIntegrator.mjINT_EULER)
    _, _, exact = swing_pair(urdf, swing, 0.25 * step_s, mujoco.mjtIntegrator.mjINT_RK4)
    worst = np.abs(ours - q).max(axis=0)
    model = mujoco.MjModel.from_xml_path(urdf)
    names = [model.joint(k).name for k in range(model.njnt)]
    gaps = ", ".join(f"{n} {w:.2e}" for n, w in zip(names, worst))
    print(
        f"mujoco {mujoco.__version__}: {urdf.split('/')[-1]}, {t[-1]:.1f} s swing at "
        f"{1e6 * step_s:.0f} µs steps: largest |Δq| {gaps} rad (≤ {TOL_RAD:g}); from RK4 at a "
        f"quarter step: the plant {np.abs(q - exact).max():.2e}, MuJoCo's Euler "
        f"{np.abs(ours - exact).max():.2e} rad"
    )
    return worst


def swing_pair(urdf: str, swing: str, step_s: float, integrator):
    """The plant's swing (q, t) and MuJoCo's at the same samples."""
    model = mujoco.MjModel.from_xml_path(urdf)
    model.opt.timestep = step_s
    model.opt.integrator = integrator
    # The Rapier plant has no joint stops: the URDF's range is the watchdog's bound, which ends
    # a run. MuJoCo would make it a limit constraint, so it is switched off here.
    model.jnt_limited[:] = 0
    data = mujoco.MjData(model)
    rows = list(csv.DictReader(open(swing)))
    t = np.array([float(r["time_s"]) for r in rows])
    if "plant/joint2/q_rad" in rows[0]:
        theta = np.array([[float(r[f"plant/joint{j}/q_rad"]) for j in (2, 3)] for r in rows])
        q = np.column_stack([theta[:, 0], theta[:, 1] - theta[:, 0]])
    else:
        names = [k for k in rows[0] if k.startswith("q") and not k.startswith("qd") and k.endswith("_rad")]
        q = np.array([[float(r[k]) for k in names] for r in rows])
    if model.nq != q.shape[1]:
        raise SystemExit(f"{urdf}: MuJoCo reads {model.nq} joints, the swing has {q.shape[1]}")
    data.qpos[:] = q[0]
    rates = [k for k in rows[0] if k.startswith("qd") and k.endswith("_rad_s")]
    if rates:
        data.qvel[:] = [float(rows[0][k]) for k in rates]
    mujoco.mj_forward(model, data)
    ours = np.empty_like(q)
    for i, ti in enumerate(t):
        while data.time < ti - 0.5 * step_s:
            mujoco.mj_step(model, data)
        ours[i] = data.qpos
    return q, t, ours


def main(args: list[str]) -> int:
    a = gap(args[0], args[1], float(args[2]))
    ok = bool((a <= TOL_RAD).all())
    if len(args) >= 5:
        # The bound holds at the first step given; the second checks the order of the error.
        b = gap(args[0], args[3], float(args[4]))
        ratio = a.max() / b.max()
        steps = float(args[2]) / float(args[4])
        first_order = 0.8 * steps <= ratio <= 1.2 * steps
        print(
            f"the gap's ratio {ratio:.2f} for a step ratio {steps:.2f}: "
            f"{'first-order integration error' if first_order else 'NOT integration error alone'}"
        )
        ok &= first_order
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
