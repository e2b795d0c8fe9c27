#!/usr/bin/env python3
"""Writes the meshes of the youbot_mesh robot (examples/robots/youbot_mesh).

    python3 make_youbot_meshes.py [OUTPUT_DIR]     (default: the meshes/ folder beside this script)

The robot is the long-stroke youBot of examples/robots/youbot/youbot.urdf
described as vendors publish robots: every link's visual and collision
geometry is a mesh file behind a package:// URI, in the formats real
descriptions use, each in the link's own frame (x forward, z up), as RViz and
MoveIt read them:

* COLLADA with <up_axis>Z_UP</up_axis> (the visual meshes, like a vendor's
  Blender export), COLLADA with <up_axis>Y_UP</up_axis> whose coordinates are
  nevertheless the link frame's (the base's collision mesh and the fingers'
  visuals, as in published youBot descriptions), COLLADA in millimetres
  (<unit meter="0.001"/>, the palm), and binary STL (arm links, wheels, the
  fingers' collision meshes).
* Shapes are convex prisms: boxes with chamfered edges, 24-sided cylinders,
  and a finger whose inner face is flat and whose outer face tapers towards
  the tip, so that no mesh is a plain box.

Every mesh is closed and outward-oriented; the output is byte-for-byte the
same on every run (tests/examples/test_mesh_robot.cpp regenerates the files and
compares them with the committed ones).
"""
import math
import os
import struct
import sys


def prism(profile, w0, w1, axes):
    """A convex polygon `profile` [(u, v), ...] (counter-clockwise) extruded
    along w from w0 to w1; `axes` maps (u, v, w) to (x, y, z): a tuple of
    three axis indices. Returns (vertices, triangles), outward-oriented."""
    n = len(profile)
    verts = []
    for w in (w0, w1):
        for (u, v) in profile:
            p = [0.0, 0.0, 0.0]
            p[axes[0]], p[axes[1]], p[axes[2]] = u, v, w
            verts.append(tuple(p))
    tris = []
    for i in range(1, n - 1):
        tris.append((0, i + 1, i))          # bottom cap (w0), facing -w
        tris.append((n, n + i, n + i + 1))  # top cap (w1), facing +w
    for i in range(n):
        j = (i + 1) % n
        tris.append((i, j, n + j))
        tris.append((i, n + j, n + i))
    # (u, v, w) -> (x, y, z) may be a reflection; keep the surface outward.
    if signed_volume(verts, tris) < 0:
        tris = [(a, c, b) for (a, b, c) in tris]
    return verts, tris


def signed_volume(verts, tris):
    vol = 0.0
    for a, b, c in tris:
        ax, ay, az = verts[a]
        bx, by, bz = verts[b]
        cx, cy, cz = verts[c]
        vol += ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx)
    return vol / 6.0


def translate(mesh, t):
    verts, tris = mesh
    return [(x + t[0], y + t[1], z + t[2]) for (x, y, z) in verts], tris


def scale(mesh, s):
    verts, tris = mesh
    return [(x * s, y * s, z * s) for (x, y, z) in verts], tris


def chamfered_rect(a, b, c):
    """Rectangle of sides a x b centred at 0, corners cut by c (an octagon)."""
    ha, hb = a / 2, b / 2
    return [(-ha + c, -hb), (ha - c, -hb), (ha, -hb + c), (ha, hb - c),
            (ha - c, hb), (-ha + c, hb), (-ha, hb - c), (-ha, -hb + c)]


def circle(r, n=24):
    # Circumscribed polygon: its inscribed circle has radius r.
    R = r / math.cos(math.pi / n)
    return [(R * math.cos(2 * math.pi * (k + 0.5) / n), R * math.sin(2 * math.pi * (k + 0.5) / n)) for k in range(n)]


X, Y, Z = 0, 1, 2


def box_z(sx, sy, sz, centre, chamfer):
    """A box with its four vertical edges chamfered, centred at `centre`."""
    return translate(prism(chamfered_rect(sx, sy, chamfer), -sz / 2, sz / 2, (X, Y, Z)), centre)


def cylinder(r, length, axis, centre):
    axes = {Z: (X, Y, Z), Y: (Z, X, Y), X: (Y, Z, X)}[axis]
    return translate(prism(circle(r), -length / 2, length / 2, axes), centre)


def finger():
    """The left finger in its link frame: x in [-0.01, 0.01], the inner face
    y = 0 flat over z in [0, 0.04], the outer face at y = 0.01 up to z = 0.03,
    tapering to y = 0.005 at the tip (z = 0.04). A profile in (y, z)
    extruded along x."""
    profile = [(0.0, 0.0), (0.01, 0.0), (0.01, 0.03), (0.005, 0.04), (0.0, 0.04)]
    return prism(profile, -0.01, 0.01, (Y, Z, X))


# ---- writers ----------------------------------------------------------------

def fmt(v):
    s = "%.9g" % v
    return "0" if s in ("-0", "0") else s


def write_stl(path, mesh):
    verts, tris = mesh
    out = bytearray(b"teamgrasp youbot_mesh".ljust(80, b" "))
    out += struct.pack("<I", len(tris))
    for a, b, c in tris:
        p, q, r = verts[a], verts[b], verts[c]
        u = [q[i] - p[i] for i in range(3)]
        w = [r[i] - p[i] for i in range(3)]
        n = [u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2], u[0] * w[1] - u[1] * w[0]]
        ln = math.sqrt(sum(x * x for x in n)) or 1.0
        out += struct.pack("<3f", *(x / ln for x in n))
        for v in (p, q, r):
            out += struct.pack("<3f", *v)
        out += struct.pack("<H", 0)
    write_bytes(path, bytes(out))


def write_dae(path, mesh, up_axis, colour, unit=1.0, unit_name="meter"):
    verts, tris = mesh
    pos = " ".join(fmt(c) for v in verts for c in v)
    idx = " ".join(str(i) for t in tris for i in t)
    r, g, b = colour
    text = f"""<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset>
    <contributor><authoring_tool>teamgrasp make_youbot_meshes.py</authoring_tool></contributor>
    <unit name="{unit_name}" meter="{fmt(unit)}"/>
    <up_axis>{up_axis}</up_axis>
  </asset>
  <library_effects>
    <effect id="paint-effect"><profile_COMMON><technique sid="common"><phong>
      <diffuse><color sid="diffuse">{fmt(r)} {fmt(g)} {fmt(b)} 1</color></diffuse>
    </phong></technique></profile_COMMON></effect>
  </library_effects>
  <library_materials>
    <material id="paint" name="paint"><instance_effect url="#paint-effect"/></material>
  </library_materials>
  <library_geometries>
    <geometry id="shape" name="shape"><mesh>
      <source id="shape-positions">
        <float_array id="shape-positions-array" count="{3 * len(verts)}">{pos}</float_array>
        <technique_common><accessor source="#shape-positions-array" count="{len(verts)}" stride="3">
          <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
        </accessor></technique_common>
      </source>
      <vertices id="shape-vertices"><input semantic="POSITION" source="#shape-positions"/></vertices>
      <triangles material="paint" count="{len(tris)}">
        <input semantic="VERTEX" source="#shape-vertices" offset="0"/>
        <p>{idx}</p>
      </triangles>
    </mesh></geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene" name="scene">
      <node id="node" name="node">
        <instance_geometry url="#shape"><bind_material><technique_common>
          <instance_material symbol="paint" target="#paint"/>
        </technique_common></bind_material></instance_geometry>
      </node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"""
    write_bytes(path, text.encode("utf-8"))


def write_bytes(path, data):
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(data)
    os.replace(tmp, path)


# ---- the robot ----------------------------------------------------------------

ORANGE = (1.0, 0.5, 0.05)
GREY = (0.3, 0.3, 0.32)
DARK = (0.1, 0.1, 0.1)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    out = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "meshes")
    if len(sys.argv) > 2 or out in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if out in ("-h", "--help") else 2
    os.makedirs(out, exist_ok=True)
    p = lambda name: os.path.join(out, name)

    # Base: a 0.570 x 0.360 x 0.100 m deck, corners chamfered by 0.04 m,
    # centred on base_link (0.0815 m above the wheel contact).
    base = box_z(0.570, 0.360, 0.100, (0, 0, 0), 0.04)
    write_dae(p("base.dae"), base, "Z_UP", ORANGE)
    write_dae(p("base_collision.dae"), base, "Y_UP", ORANGE)
    # Wheel: radius 0.0475 m, 0.05 m wide, axis along y.
    write_stl(p("wheel.stl"), cylinder(0.0475, 0.05, Y, (0, 0, 0)))
    # Arm links, in the frames of examples/robots/youbot/youbot.urdf.
    arm = {
        "arm_link_0": box_z(0.15, 0.12, 0.08, (0, 0, 0.04), 0.02),
        "arm_link_1": cylinder(0.055, 0.06, Z, (0.01, 0, 0)),
        "arm_link_2": box_z(0.05, 0.07, 0.205, (0, 0, 0.0775), 0.01),
        "arm_link_3": box_z(0.05, 0.06, 0.175, (0, 0, 0.0675), 0.01),
        "arm_link_4": box_z(0.05, 0.055, 0.13, (0, 0, 0.055), 0.01),
        "arm_link_5": cylinder(0.03, 0.02, Z, (0, 0, 0.01)),
    }
    for name, mesh in arm.items():
        write_stl(p(name + ".stl"), mesh)
        write_dae(p(name + ".dae"), mesh, "Z_UP", ORANGE if name != "arm_link_5" else GREY)
    # Palm: 0.04 x 0.10 x 0.03 m at z = 0.035, written in millimetres.
    palm = scale(box_z(0.04, 0.10, 0.03, (0, 0, 0.035), 0.005), 1000.0)
    write_dae(p("palm.dae"), palm, "Z_UP", GREY, unit=0.001, unit_name="millimeter")
    # Fingers: one mesh, the right finger is the left one turned by pi about z.
    write_stl(p("finger.stl"), finger())
    write_dae(p("finger.dae"), finger(), "Y_UP", DARK)
    return 0


if __name__ == "__main__":
    sys.exit(main())
