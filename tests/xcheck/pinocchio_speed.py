"""Pinocchio's crba + rnea per call on the Panda, the fingers locked at 0 (what
benches/dynamics.rs times on our chain): 64 seeded states, best of 5 rounds of 20 000 calls
each. Printed in ns per call, with the Python binding's own cost per call (a call of
`pin.neutral`, which does no dynamics) beside it, since every Pinocchio call here pays it.

usage: pinocchio_speed.py URDF
"""
import sys
import time

import numpy as np
import pinocchio as pin


def per_call_ns(f, args, n=20000, rounds=5):
    best = float("inf")
    k = len(args)
    for _ in range(rounds):
        t0 = time.perf_counter_ns()
        for i in range(n):
            f(*args[i % k])
        best = min(best, (time.perf_counter_ns() - t0) / n)
    return best


def main():
    model = pin.buildModelFromUrdf(sys.argv[1])
    locked = [model.getJointId(n) for n in ("panda_finger_joint1", "panda_finger_joint2")]
    model = pin.buildReducedModel(model, locked, pin.neutral(model))
    data = model.createData()
    rng = np.random.default_rng(2028)
    states = [
        (rng.uniform(-2.5, 2.5, 7), rng.uniform(-3, 3, 7), rng.uniform(-10, 10, 7))
        for _ in range(64)
    ]
    crba = per_call_ns(lambda q: pin.crba(model, data, q), [(s[0],) for s in states])
    rnea = per_call_ns(lambda q, v, a: pin.rnea(model, data, q, v, a), states)
    both = per_call_ns(
        lambda q, v, a: (pin.crba(model, data, q), pin.rnea(model, data, q, v, a)), states
    )
    overhead = per_call_ns(lambda: pin.neutral(model), [()])
    print(f"pinocchio {pin.__version__}: crba {crba:.0f} ns, rnea {rnea:.0f} ns, crba + rnea {both:.0f} ns per call (Python binding: {overhead:.0f} ns per call)")


if __name__ == "__main__":
    main()
