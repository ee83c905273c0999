#!/usr/bin/env python3
"""Read a collision recording in Python and reproduce one number of its summary.

    pip install "rerun-sdk[datafusion]==0.36.3" matplotlib
    cargo run -- --world collision                      # writes recordings/collision.rrd
    python examples/analyse.py recordings/collision.rrd [--png swing.png] [--check summary.txt]

It loads the recording with rerun-sdk's dataframe API (a local catalog server over the .rrd
file, one query per case on the `sim_time` timeline), finds each case's pendulum swing — the
largest |angle| of `CASE/plant/pendulum/angle_rad`, what the summary's `compare` table calls
"swing" — prints it, and plots the angles against time. With `--check` it reads the summary
`cargo run` printed and fails unless every case's swing agrees to the printed digits.
"""
import argparse
import re
import sys

import rerun as rr

ANGLE = "plant/pendulum/angle_rad"


def swings(path):
    """{case: (time_s, angle_rad)} for every case of the recording that has a pendulum."""
    out = {}
    with rr.server.Server(datasets={"run": [path]}) as server:
        dataset = server.client().get_dataset("run")
        columns = [f.name for f in dataset.arrow_schema()]
        entities = sorted({c.split(":")[0] for c in columns if c.split(":")[0].endswith(ANGLE)})
        for entity in entities:
            case = entity.strip("/")[: -len(ANGLE)].strip("/") or "(world)"
            table = dataset.filter_contents([entity]).reader(index="sim_time").to_pandas()
            value = next(c for c in table.columns if c.startswith(entity + ":"))
            table = table.dropna(subset=[value])
            t = table["sim_time"]
            # sim_time is a duration timeline: nanoseconds (or a timedelta) → seconds
            t_s = t.dt.total_seconds() if hasattr(t, "dt") else t.astype("int64") * 1e-9
            out[case] = (list(t_s), [float(v[0]) for v in table[value]])
    return out


def summary_swings(text):
    """{case: swing} from the `compare` table of a run's summary."""
    found = {}
    for line in text.splitlines():
        m = re.match(r"^(?:compare)?\s+(\S+)\s+│.*swing ([0-9.]+) rad", line)
        if m:
            found[m.group(1)] = m.group(2)
    return found


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("rrd", nargs="?", default="recordings/collision.rrd")
    ap.add_argument("--png", default=None, help="where to draw the swings (default: beside the .rrd)")
    ap.add_argument("--check", default=None, help="a summary printed by `cargo run -- --world collision`")
    a = ap.parse_args()
    data = swings(a.rrd)
    if not data:
        sys.exit(f"{a.rrd}: no {ANGLE} in it (is it a collision recording?)")
    for case, (_, angle) in data.items():
        print(f"{case:<28} peak swing {max(abs(x) for x in angle):.4f} rad")
    png = a.png or re.sub(r"\.rrd$", "", a.rrd) + "-swing.png"
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5))
    for case, (t, angle) in data.items():
        ax.plot(t, angle, label=case)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("pendulum angle (rad)")
    ax.set_title("The pendulum after the impact, per case (read from the recording)")
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(png, dpi=100)
    print(f"figure     {png}")
    if a.check:
        want = summary_swings(open(a.check).read())
        bad = []
        for case, (_, angle) in data.items():
            got = max(abs(x) for x in angle)
            digits = len(want.get(case, "0.0000").split(".")[1])
            if case not in want or f"{got:.{digits}f}" != want[case]:
                bad.append(f"{case}: recording {got:.{digits}f}, summary {want.get(case, 'missing')}")
        if bad or not want:
            sys.exit("the recording does not reproduce the summary's swing: " + "; ".join(bad or ["no compare table"]))
        print(f"check      every case's swing equals the summary's ({len(want)} cases)")


if __name__ == "__main__":
    main()
