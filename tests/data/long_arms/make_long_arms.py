#!/usr/bin/env python3
"""Writes arm9.urdf and arm12.urdf: the 8-joint mobile Panda-like arm of
examples/robots/panda_mobile/panda_torso.urdf with more movable joints, for
the tests of arms longer than 8 joints (tests/examples/test_long_arms.cpp and
scripts/asan-long-arms.sh).

  arm9:  a twist about the vertical under the torso (9 joints from base_link)
  arm12: two horizontal slides (x, then y, +-0.1 m) under the twist, and a
         roll between joint 7 and the hand (12 joints from base_link)

Run from anywhere: python3 tests/data/long_arms/make_long_arms.py
The test LongArms.GeneratorReproducesTheCommittedFiles
compares its output with the committed files byte for byte.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.path.join(HERE, "..", "..", "..", "examples", "robots", "panda_mobile", "panda_torso.urdf")

LIFT = '<joint name="torso_lift_joint" type="prismatic"><parent link="base_link"/>'
FLANGE = ('<joint name="panda_flange_joint" type="fixed"><parent link="panda_link7"/><child link="panda_hand"/>'
          '<origin xyz="0 0 0.107" rpy="0 0 0"/></joint>')


def joint(name, kind, parent, child, axis, lower, upper, xyz="0 0 0"):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>\n'
            f'    <origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>'
            f'<limit lower="{lower}" upper="{upper}" effort="100" velocity="0.5"/></joint>\n'
            f'  <link name="{child}"/>\n  ')


def make(source, joints):
    text = source
    assert LIFT in text and FLANGE in text
    below = []
    parent = "base_link"
    for j in joints:
        if j[0] == "roll":
            continue
        below.append(joint(j[1], j[2], parent, j[1].replace("_joint", "_link"), j[3], j[4], j[5]))
        parent = j[1].replace("_joint", "_link")
    text = text.replace(LIFT, "".join(below) + LIFT.replace('<parent link="base_link"/>', f'<parent link="{parent}"/>'))
    if any(j[0] == "roll" for j in joints):
        text = text.replace(FLANGE,
                            joint("panda_roll_joint", "revolute", "panda_link7", "panda_roll_link", "0 0 1", -2.8973, 2.8973,
                                  "0 0 0.107") +
                            '<joint name="panda_flange_joint" type="fixed"><parent link="panda_roll_link"/>'
                            '<child link="panda_hand"/><origin xyz="0 0 0" rpy="0 0 0"/></joint>')
    n = 8 + len(joints)
    text = text.replace('<robot name="panda_torso">', f'<robot name="arm{n}">')
    note = (f"<!-- arm{n}: written by tests/data/long_arms/make_long_arms.py from\n"
            f"     examples/robots/panda_mobile/panda_torso.urdf; {n} movable joints from base_link. -->\n")
    return text.replace('<?xml version="1.0"?>\n', '<?xml version="1.0"?>\n' + note, 1)


def main():
    with open(SOURCE) as f:
        source = f.read()
    twist = ("below", "torso_twist_joint", "revolute", "0 0 1", -2.8973, 2.8973)
    arms = {
        "arm9.urdf": [twist],
        "arm12.urdf": [("below", "slide_x_joint", "prismatic", "1 0 0", -0.1, 0.1),
                       ("below", "slide_y_joint", "prismatic", "0 1 0", -0.1, 0.1), twist, ("roll",)],
    }
    out = sys.argv[1] if len(sys.argv) > 1 else HERE
    for name, joints in arms.items():
        with open(os.path.join(out, name), "w") as f:
            f.write(make(source, joints))


if __name__ == "__main__":
    main()
