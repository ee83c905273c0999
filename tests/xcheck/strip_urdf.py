"""A URDF for MuJoCo's passive-release check, from a shipped arm's file.

Usage: python strip_urdf.py IN.urdf OUT.urdf [--damping=D] [LOCKED_JOINT ...]

Writes IN without its <visual> and <collision> elements (MuJoCo would look for their meshes;
the dynamics do not use them) and with the named joints made `fixed` at their zero — the joints
the testbed locks (the Panda's fingers, src/input/urdf.rs). Nothing else changes: inertials,
joint frames, axes, limits and dynamics are the file's — but with `--damping=D`, every moving
joint's `<dynamics damping>` is D (the damped release of the MuJoCo criterion).
"""

import sys
import xml.etree.ElementTree as ET


def main(src: str, dst: str, locked: list[str]) -> int:
    damping = [a.split("=", 1)[1] for a in locked if a.startswith("--damping=")]
    locked = [a for a in locked if not a.startswith("--damping=")]
    tree = ET.parse(src)
    root = tree.getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
    for joint in root.iter("joint"):
        if joint.get("name") in locked:
            joint.set("type", "fixed")
            for tag in ("axis", "limit", "dynamics", "mimic", "safety_controller"):
                for e in joint.findall(tag):
                    joint.remove(e)
    if damping:
        for joint in root.iter("joint"):
            if joint.get("type") in ("revolute", "continuous"):
                d = joint.find("dynamics")
                if d is None:
                    d = ET.SubElement(joint, "dynamics")
                d.set("damping", damping[0])
    tree.write(dst)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], sys.argv[3:]))
