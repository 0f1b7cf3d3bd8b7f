#!/usr/bin/env python3
"""Generate urdf/kr6/kr6r900sixx.urdf (plain URDF, primitive geometry only).

    python tools/kr6_urdf.py      # from the repository root; rewrites the URDF

Kinematics: copied from ros-industrial/kuka_experimental
  kuka_kr6_support/urdf/kr6r900sixx_macro.xacro @ 62c4af1c3a02141002db9de59e0c8536fab2f28b
(the ${radians(...)} expressions are evaluated with math.radians, i.e. exactly
 what xacro evaluates).  Geometry and masses are ESTIMATES, see urdf/kr6/README.md (the
 sources, the reasoning behind every size and mass).

Added for the fenceless cell (not the maker's): a gripper on the flange (a cylinder of radius
35 mm, 100 mm long along tool0's z axis, 0.6 kg: an ESTIMATE of a small pneumatic parallel
gripper) and its tool centre point ``tcp`` 100 mm from the flange face, the cell's tool frame.
"""

import math
from pathlib import Path

import numpy as np

r = math.radians

# ----------------------------------------------------------------------------
# Joints exactly as in the xacro (name, parent, child, xyz, rpy, axis, lo, hi, vel, effort)
# ----------------------------------------------------------------------------
JOINTS = [
    (
        "joint_a1",
        "base_link",
        "link_1",
        (0, 0, 0.400),
        (0, 0, 0),
        (0, 0, -1),
        -r(170),
        r(170),
        r(360),
        0,
    ),
    (
        "joint_a2",
        "link_1",
        "link_2",
        (0.025, 0, 0),
        (0, 0, 0),
        (0, 1, 0),
        -r(190),
        r(45),
        r(300),
        0,
    ),
    (
        "joint_a3",
        "link_2",
        "link_3",
        (0.455, 0, 0),
        (0, 0, 0),
        (0, 1, 0),
        -r(120),
        r(156),
        r(360),
        0,
    ),
    (
        "joint_a4",
        "link_3",
        "link_4",
        (0, 0, 0.035),
        (0, 0, 0),
        (-1, 0, 0),
        -r(185),
        r(185),
        r(381),
        0,
    ),
    (
        "joint_a5",
        "link_4",
        "link_5",
        (0.420, 0, 0),
        (0, 0, 0),
        (0, 1, 0),
        -r(120),
        r(120),
        r(388),
        0,
    ),
    (
        "joint_a6",
        "link_5",
        "link_6",
        (0.080, 0, 0),
        (0, 0, 0),
        (-1, 0, 0),
        -r(350),
        r(350),
        r(615),
        0,
    ),
]
FIXED = [
    # name, parent, child, xyz, rpy   (as in the xacro)
    ("joint_a6-flange", "link_6", "flange", (0, 0, 0), (0, 0, 0)),
    ("base_link-base", "base_link", "base", (0, 0, 0), (0, 0, 0)),
    ("flange-tool0", "flange", "tool0", (0, 0, 0), (0, r(90), 0)),
    # the cell's gripper (not the maker's): on tool0, its tool centre point 0.100 m out
    ("tool0-gripper", "tool0", "gripper", (0, 0, 0), (0, 0, 0)),
    ("gripper-tcp", "gripper", "tcp", (0, 0, 0.100), (0, 0, 0)),
]

HALF_PI = math.pi / 2
AX_X = (0, HALF_PI, 0)  # rpy turning a URDF cylinder (local z) onto the link x axis
AX_Y = (HALF_PI, 0, 0)  # rpy turning a URDF cylinder (local z) onto the link y axis
AX_Z = (0, 0, 0)

# ----------------------------------------------------------------------------
# Primitive geometry per link (link frame, metres).  Each entry:
#   ("box", (sx, sy, sz), xyz, rpy) | ("cylinder", (radius, length), xyz, rpy)
# Reasoning for every number is in NOTES.md.
# ----------------------------------------------------------------------------
GEOM = {
    "base_link": [
        ("box", (0.320, 0.320, 0.030), (0, 0, 0.015), AX_Z),  # foot plate, datasheet footprint
        ("cylinder", (0.120, 0.170), (0, 0, 0.115), AX_Z),  # A1 gear/motor housing z 0.03..0.20
    ],
    "link_1": [  # frame sits ON the A2 height (z = 0.400 in base)
        ("cylinder", (0.105, 0.200), (0, 0, -0.100), AX_Z),  # rotating column z 0.20..0.40 (base)
        ("cylinder", (0.080, 0.170), (0.025, 0, 0), AX_Y),  # A2 shoulder housing around A2 axis
    ],
    # upper arm, A2 (x=0) -> A3 (x=0.455); lateral extent y -0.13..+0.06 from mesh sample
    "link_2": [
        ("box", (0.455, 0.190, 0.120), (0.2275, -0.035, 0), AX_Z),  # arm slab
        ("cylinder", (0.068, 0.190), (0, -0.035, 0), AX_Y),  # A2 hub
        ("cylinder", (0.065, 0.190), (0.455, -0.035, 0), AX_Y),  # A3 hub
    ],
    "link_3": [  # elbow / A3 gear + A4 drive housing, frame on A3 axis; A4 axis at z=+0.035
        ("box", (0.230, 0.150, 0.170), (0.025, 0, 0.015), AX_Z),  # x -0.09..0.14, z -0.07..0.10
    ],
    "link_4": [  # forearm, frame on A4 axis above A3; A5 at x=0.420
        ("cylinder", (0.060, 0.210), (0.235, 0, 0), AX_X),  # tube x 0.13..0.34
        (
            "cylinder",
            (0.045, 0.060),
            (0.370, 0, 0),
            AX_X,
        ),  # neck x 0.34..0.40 (lets A5 reach +-120)
        ("cylinder", (0.055, 0.120), (0.420, 0, 0), AX_Y),  # wrist fork cheeks around A5 axis
    ],
    "link_5": [  # wrist body, frame at wrist centre P; link_6 (flange) origin at x=0.080
        ("cylinder", (0.045, 0.100), (0, 0, 0), AX_Y),  # A5 hub inside the fork
        ("cylinder", (0.040, 0.0665), (0.03325, 0, 0), AX_X),  # nose to the back of the flange disc
    ],
    "link_6": [  # flange disc, MEASURED from kr6_agilus/visual/link_6.dae: r=20 mm, x -13.5..0 mm
        ("cylinder", (0.020, 0.0135), (-0.00675, 0, 0), AX_X),
    ],
    "gripper": [  # the cell's gripper (ESTIMATE), along tool0's z axis from the flange face
        ("cylinder", (0.035, 0.100), (0, 0, 0.050), AX_Z),
    ],
}

# Mass split (kg), sums to the datasheet ~52 kg.  ESTIMATE.
MASS = {
    "base_link": 13.5,
    "link_1": 11.0,
    "link_2": 10.0,
    "link_3": 8.5,
    "link_4": 5.5,
    "link_5": 3.0,
    "link_6": 0.5,
    "gripper": 0.6,
}
FRAME_LINKS = ["flange", "tool0", "base", "tcp"]  # pure frames (tcp: the cell's, see above)
FRAME_MASS = 1e-4  # tiny placeholder inertial (see urdf/kr6/README.md)
FRAME_I = 1e-9

COLOURS = {"base_link": "kuka_pedestal", "link_6": "kuka_pedestal", "gripper": "kuka_pedestal"}


def rpy_to_R(rpy):
    rr, pp, yy = rpy
    cx, sx = math.cos(rr), math.sin(rr)
    cy, sy = math.cos(pp), math.sin(pp)
    cz, sz = math.cos(yy), math.sin(yy)
    Rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    Ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    Rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return Rz @ Ry @ Rx


def prim_volume_inertia(kind, dims):
    """Volume and inertia per unit mass (principal, in the primitive's own frame)."""
    if kind == "box":
        a, b, c = dims
        vol = a * b * c
        inertia = np.diag([(b * b + c * c) / 12, (a * a + c * c) / 12, (a * a + b * b) / 12])
    elif kind == "cylinder":
        rad, h = dims
        vol = math.pi * rad * rad * h
        ixx = (3 * rad * rad + h * h) / 12
        inertia = np.diag([ixx, ixx, rad * rad / 2])
    else:
        raise ValueError(kind)
    return vol, inertia


def composite_inertial(prims, mass):
    """Uniform density over the union (overlaps double-counted -- acceptable for an estimate)."""
    vols, Is, coms, Rs = [], [], [], []
    for kind, dims, xyz, rpy in prims:
        v, inertia = prim_volume_inertia(kind, dims)
        vols.append(v)
        Is.append(inertia)
        coms.append(np.array(xyz, float))
        Rs.append(rpy_to_R(rpy))
    vols = np.array(vols)
    ms = mass * vols / vols.sum()
    com = sum(m * c for m, c in zip(ms, coms, strict=False)) / mass
    Itot = np.zeros((3, 3))
    for m, inertia, c, R in zip(ms, Is, coms, Rs, strict=False):
        Ic = R @ (m * inertia) @ R.T
        d = c - com
        Itot += Ic + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    return com, Itot, ms


def f(x):
    """Full-precision float formatting (repr) with -0 cleaned."""
    if abs(x) < 1e-15:
        return "0"
    return repr(float(x))


def v3(t):
    return " ".join(f(x) for x in t)


def geom_xml(kind, dims):
    if kind == "box":
        return f'<box size="{v3(dims)}"/>'
    return f'<cylinder radius="{f(dims[0])}" length="{f(dims[1])}"/>'


def build():
    out = []
    w = out.append
    w('<?xml version="1.0"?>')
    w("<!-- KUKA KR 6 R900 sixx (KR AGILUS), plain URDF with PRIMITIVE geometry.")
    w("     Kinematic chain (origins, axes, limits, velocities, effort, names) copied from")
    w("     ros-industrial/kuka_experimental kuka_kr6_support/urdf/kr6r900sixx_macro.xacro")
    w("     @ 62c4af1c3a02141002db9de59e0c8536fab2f28b, ${radians(..)} evaluated exactly.")
    w("     Collision/visual primitives and all inertials are ESTIMATES (see README.md here).")
    w("     Added for the fenceless cell, not the maker's: the link gripper (a 35 mm x 100 mm")
    w("     cylinder, 0.6 kg, ESTIMATE) on tool0 and its tool centre point tcp, 0.1 m out.")
    w('     effort="0" is the maker\'s (no torque published); fenceless never applies torques.')
    w("     Generated by tools/kr6_urdf.py - edit that, not this file. -->")
    w('<robot name="kuka_kr6r900sixx">')
    w('  <material name="kuka_orange"><color rgba="0.9647 0.4706 0.1569 1.0"/></material>')
    w('  <material name="kuka_pedestal"><color rgba="0.5059 0.4706 0.3882 1.0"/></material>')
    summary = {}
    for link, prims in GEOM.items():
        mass = MASS[link]
        com, inertia, ms = composite_inertial(prims, mass)
        summary[link] = (mass, com, inertia, ms)
        mat = COLOURS.get(link, "kuka_orange")
        w(f'  <link name="{link}">')
        w("    <inertial>")
        w(f'      <origin xyz="{v3(com)}" rpy="0 0 0"/>')
        w(f'      <mass value="{f(mass)}"/>')
        w(
            f'      <inertia ixx="{f(inertia[0, 0])}" ixy="{f(inertia[0, 1])}" '
            f'ixz="{f(inertia[0, 2])}" '
            f'iyy="{f(inertia[1, 1])}" iyz="{f(inertia[1, 2])}" izz="{f(inertia[2, 2])}"/>'
        )
        w("    </inertial>")
        for kind, dims, xyz, rpy in prims:
            w("    <visual>")
            w(f'      <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>')
            w(f"      <geometry>{geom_xml(kind, dims)}</geometry>")
            w(f'      <material name="{mat}"/>')
            w("    </visual>")
        for kind, dims, xyz, rpy in prims:
            w("    <collision>")
            w(f'      <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>')
            w(f"      <geometry>{geom_xml(kind, dims)}</geometry>")
            w("    </collision>")
        w("  </link>")
    for link in FRAME_LINKS:
        note = {
            "flange": "REP-199 flange frame (xacro: link_6 -> flange, identity)",
            "tool0": "KUKA $TOOL frame (xacro: flange -> tool0, rpy 0 90deg 0)",
            "base": "KUKA $ROBROOT frame (xacro: base_link -> base, identity)",
            "tcp": "the cell's tool centre point (not the maker's): 0.100 m beyond the "
            "flange face along tool0 z",
        }[link]
        w(f"  <!-- {note}; a massless frame, tiny placeholder inertial here -->")
        w(f'  <link name="{link}">')
        w("    <inertial>")
        w('      <origin xyz="0 0 0" rpy="0 0 0"/>')
        w(f'      <mass value="{f(FRAME_MASS)}"/>')
        fi = f(FRAME_I)
        w(f'      <inertia ixx="{fi}" ixy="0" ixz="0" iyy="{fi}" iyz="0" izz="{fi}"/>')
        w("    </inertial>")
        w("  </link>")
    for name, parent, child, xyz, rpy, axis, lo, hi, vel, eff in JOINTS:
        w(f'  <joint name="{name}" type="revolute">')
        w(f'    <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>')
        w(f'    <parent link="{parent}"/>')
        w(f'    <child link="{child}"/>')
        w(f'    <axis xyz="{v3(axis)}"/>')
        w('    <!-- effort="0" is what the maker xacro says (no torque data published there) -->')
        w(f'    <limit effort="{f(eff)}" lower="{f(lo)}" upper="{f(hi)}" velocity="{f(vel)}"/>')
        w("  </joint>")
    for name, parent, child, xyz, rpy in FIXED:
        w(f'  <joint name="{name}" type="fixed">')
        w(f'    <origin xyz="{v3(xyz)}" rpy="{v3(rpy)}"/>')
        w(f'    <parent link="{parent}"/>')
        w(f'    <child link="{child}"/>')
        w("  </joint>")
    w("</robot>")
    return "\n".join(out) + "\n", summary


if __name__ == "__main__":
    txt, summary = build()
    out = Path(__file__).resolve().parents[1] / "urdf" / "kr6" / "kr6r900sixx.urdf"
    out.write_text(txt)
    tot = 0
    for link, (m, com, inertia, ms) in summary.items():
        tot += m
        print(
            f"{link:10s} m={m:5.2f} com={np.round(com, 4)} "
            f"Ixx,Iyy,Izz={np.round(np.diag(inertia), 5)} "
            f"Ixy,Ixz,Iyz={np.round([inertia[0, 1], inertia[0, 2], inertia[1, 2]], 6)} "
            f"prim masses={np.round(ms, 3)}"
        )
    print("total arm mass", tot, "(+", len(FRAME_LINKS) * FRAME_MASS, "kg placeholder frames)")
