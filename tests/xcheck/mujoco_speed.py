"""MuJoCo's raw mj_step on an arm's URDF, as real time: the reference the worlds' full pipeline
is reported against (docs/performance.md).

usage: mujoco_speed.py URDF STEP_S DURATION_S Q0,Q1,...

The URDF is the shipped one stripped of meshes with its fingers fixed (strip_urdf.py), or the
arm `ddarm export` wrote; MuJoCo's default integrator (Euler) at the world's physics step, no
control (ctrl 0), released at rest from the world's start pose. Prints the simulated seconds per
wall second, best of 3, two ways: `mj_step(m, d, nstep=N)` — the stepping loop in C, the raw
step — and one `mj_step` call per step from Python (each call pays the binding, ~1 µs).
"""
import sys
import time

import mujoco
import numpy as np


def main(urdf, step_s, duration_s, q0):
    model = mujoco.MjModel.from_xml_path(urdf)
    model.opt.timestep = step_s
    data = mujoco.MjData(model)
    steps = int(round(duration_s / step_s))
    for how in ("nstep", "python loop"):
        best = float("inf")
        for _ in range(3):
            mujoco.mj_resetData(model, data)
            data.qpos[: len(q0)] = q0
            mujoco.mj_forward(model, data)
            t0 = time.perf_counter()
            if how == "nstep":
                mujoco.mj_step(model, data, nstep=steps)
            else:
                for _ in range(steps):
                    mujoco.mj_step(model, data)
            best = min(best, time.perf_counter() - t0)
        print(
            f"mujoco {mujoco.__version__}: {urdf.split('/')[-1]}, {steps} mj_step of {step_s * 1e6:.0f} µs "
            f"({how}) in {best:.3f} s: {duration_s / best:.1f}× real time ({1e6 * best / steps:.2f} µs per step)"
        )


if __name__ == "__main__":
    q = np.array([float(x) for x in sys.argv[4].split(",")])
    main(sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), q)
