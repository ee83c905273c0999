"""The exported arm in Pinocchio agrees with the testbed's own model (controllers::chain).

Usage: python pinocchio_check.py ARM.urdf ARM.states.json [TIP_FRAME [LOCKED_JOINT ...]]

The tip frame is `tip` (what `ddarm export` writes) unless named; a URDF's joints off the
testbed's chain (the Panda's fingers) are locked at their neutral 0 by
`pin.buildReducedModel`, as the testbed locks them (src/input/urdf.rs).

Pinocchio (PyPI `pin`) builds its model from the URDF that `ddarm export` wrote; at every state
of the JSON table that the same command wrote, it computes M(q) (crba), RNEA(q, q̇, q̈), the
gravity torques, the tip frame's Jacobian (LOCAL_WORLD_ALIGNED: the tip point's velocity and
the link's angular velocity in world axes) and the joint-torque regressor
(`computeJointTorqueRegressor`, each body's ten parameters in its joint's frame; issue 38), and
compares each with the table: the largest
relative error ‖ours − Pinocchio's‖ / max(‖Pinocchio's‖, floor) over the states must be ≤ 1e-9
(issue 27). The floor is a quantity's size on the arm (1 % of its largest value over the
states), so that a value near zero is judged against its size, not against itself. Exits 1 on
a disagreement, printing each quantity's worst state.
"""

import json
import sys

import numpy as np
import pinocchio as pin

TOL = 1e-9


def main(urdf_path: str, table_path: str, tip_frame: str = "tip", locked=()) -> int:
    model = pin.buildModelFromUrdf(urdf_path)
    if locked:
        ids = [model.getJointId(n) for n in locked]
        model = pin.buildReducedModel(model, ids, pin.neutral(model))
    table = json.load(open(table_path))
    # URDF has no armature: the table gives it (0 unless the world sets `[plant.joints]
    # armature_kgm2`), and Pinocchio adds it in crba and rnea as the chain does.
    model.armature[:] = np.array(table.get("armature_kgm2", [0.0] * model.nv))
    data = model.createData()
    model.gravity.linear = np.array(table["gravity_m_s2"])
    tip = model.getFrameId(tip_frame)
    rows = table["rows"]
    if model.nq != len(rows[0]["q"]):
        print(f"{urdf_path}: Pinocchio reads {model.nq} joints, the table has {len(rows[0]['q'])}")
        return 1
    pairs = {"mass matrix": [], "rnea": [], "gravity": [], "tip jacobian": [], "regressor": []}
    for r in rows:
        q, v, a = (np.array(r[k]) for k in ("q", "qd", "qdd"))
        pairs["mass matrix"].append((np.array(r["mass_matrix"]), pin.crba(model, data, q)))
        pairs["rnea"].append((np.array(r["rnea"]), pin.rnea(model, data, q, v, a).copy()))
        pairs["gravity"].append(
            (np.array(r["gravity"]), pin.computeGeneralizedGravity(model, data, q).copy())
        )
        pin.computeJointJacobians(model, data, q)
        pin.updateFramePlacements(model, data)
        jac = pin.getFrameJacobian(model, data, tip, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        pairs["tip jacobian"].append((np.array(r["tip_jacobian"]), jac.copy()))
        if "regressor" in r:
            y = pin.computeJointTorqueRegressor(model, data, q, v, a)
            pairs["regressor"].append((np.array(r["regressor"]), y.copy()))
    failed = False
    for name, ps in pairs.items():
        if not ps:
            print(f"{table_path}: no {name} in the table")
            failed = True
            continue
        floor = 0.01 * max(np.linalg.norm(p) for _, p in ps)
        errs = [np.linalg.norm(o - p) / max(np.linalg.norm(p), floor) for o, p in ps]
        worst = int(np.argmax(errs))
        ok = errs[worst] <= TOL
        failed |= not ok
        print(
            f"pinocchio {pin.__version__}: {name:<12} worst relative error {errs[worst]:.2e}"
            f" over {len(ps)} states (≤ {TOL:g}): {'agrees' if ok else 'DISAGREES'}"
        )
        if not ok:
            print(f"    state {worst}: ours {ps[worst][0].tolist()}, Pinocchio {ps[worst][1].tolist()}")
    return 1 if failed else 0


if __name__ == "__main__":
    a = sys.argv[1:]
    sys.exit(main(a[0], a[1], a[2] if len(a) > 2 else "tip", a[3:]))
