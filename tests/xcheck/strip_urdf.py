"""A URDF for MuJoCo's passive-release check, from a shipped arm's file.

Usage: python strip_urdf.py IN.urdf OUT.urdf [LOCKED_JOINT ...]

Writes IN without its <visual> and <collision> elements (MuJoCo would look for their meshes;
the dynamics do not use them) and with the named joints made `fixed` at their zero — the joints
the testbed locks (the Panda's fingers, src/input/urdf.rs). Nothing else changes: inertials,
joint frames, axes, limits and dynamics are the file's.
"""

import sys
import xml.etree.ElementTree as ET


def main(src: str, dst: str, locked: list[str]) -> int:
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
    tree.write(dst)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2], sys.argv[3:]))
