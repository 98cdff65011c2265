#!/usr/bin/env python3
"""Writes robots/a1.urdf (from the MuJoCo Menagerie MJCF numbers) and robots/paper-b.urdf.

Standard library only. Run from the repository root:

    python3 robots/generate_urdfs.py [path/to/a1.xml]

The default MJCF is the repository's copy, robots/reference/unitree_a1/a1.xml.
The generated files are committed; this script documents exactly how their numbers were made.
"""

import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_MJCF = ROOT / "robots" / "reference" / "unitree_a1" / "a1.xml"

LEGS = ["FR", "FL", "RR", "RL"]
# Not in the MJCF: velocity limits of Unitree's own A1 URDF (a1_unitree_mujoco_2022.urdf).
A1_VELOCITY = {"hip": 52.4, "thigh": 28.6, "calf": 28.6}
A1_EFFORT = 33.5  # MJCF position-actuator forcerange
A1_FRICTION = 0.2  # MJCF frictionloss
A1_DAMPING = {"hip": 1.0, "thigh": 2.0, "calf": 2.0}  # MJCF joint damping (abduction / others)
A1_RANGE = {
    "hip": (-0.802851, 0.802851),
    "thigh": (-1.0472, 4.18879),
    "calf": (-2.69653, -0.916298),
}
FOOT_RADIUS = 0.02
# One colour for every visual, defined once at the top of each file.
VISUAL_MATERIAL = ("kennel_grey", "0.55 0.57 0.6 1")
# A1 visuals: the MJCF's collision primitives, not its meshes (no mesh files to ship).
A1_HIP_VISUAL = dict(radius=0.04, length=0.08, y=0.055)  # MJCF hip_left / hip_right cylinder
A1_THIGH_RADIUS = 0.015  # MJCF thigh capsules
A1_CALF_RADIUS = 0.01  # MJCF calf capsules


def vec(s, n=3):
    v = [float(x) for x in s.split()]
    assert len(v) == n, s
    return v


def quat_to_mat(q):
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]


def mat_to_rpy(r):
    """URDF rpy: R = Rz(yaw) Ry(pitch) Rx(roll)."""
    pitch = math.asin(max(-1.0, min(1.0, -r[2][0])))
    if abs(math.cos(pitch)) > 1e-9:
        roll = math.atan2(r[2][1], r[2][2])
        yaw = math.atan2(r[1][0], r[0][0])
    else:
        roll = math.atan2(-r[1][2], r[1][1])
        yaw = 0.0
    return [roll, pitch, yaw]


def inertia_from_mjcf(inertial):
    """Returns (ixx, iyy, izz, ixy, ixz, iyz) in the body frame, as URDF wants with rpy = 0."""
    if inertial.get("fullinertia") is not None:
        # MJCF fullinertia order: ixx iyy izz ixy ixz iyz
        return vec(inertial.get("fullinertia"), 6)
    d = vec(inertial.get("diaginertia"))
    q = vec(inertial.get("quat", "1 0 0 0"), 4)
    r = quat_to_mat(q)
    # I = R diag(d) R^T: the principal frame rotated into the body frame.
    i = [[sum(r[a][k] * d[k] * r[b][k] for k in range(3)) for b in range(3)] for a in range(3)]
    return [i[0][0], i[1][1], i[2][2], i[0][1], i[0][2], i[1][2]]


def fmt(x):
    s = f"{x:.12g}"
    return "0" if s == "-0" else s


def fmtv(v):
    return " ".join(fmt(x) for x in v)


def inertial_xml(mass, com, inertia, indent="    "):
    ixx, iyy, izz, ixy, ixz, iyz = inertia
    return (
        f"{indent}<inertial>\n"
        f'{indent}  <origin xyz="{fmtv(com)}" rpy="0 0 0"/>\n'
        f'{indent}  <mass value="{fmt(mass)}"/>\n'
        f'{indent}  <inertia ixx="{fmt(ixx)}" ixy="{fmt(ixy)}" ixz="{fmt(ixz)}" '
        f'iyy="{fmt(iyy)}" iyz="{fmt(iyz)}" izz="{fmt(izz)}"/>\n'
        f"{indent}</inertial>\n"
    )


def link_xml(name, inertial=None, collisions=(), visuals=()):
    s = f'  <link name="{name}">\n'
    if inertial is not None:
        s += inertial_xml(*inertial)
    # Drawn only (a viewer's URDF layer); nothing that simulates the robot reads <visual>.
    for xyz, rpy, geom in visuals:
        s += (
            "    <visual>\n"
            f'      <origin xyz="{fmtv(xyz)}" rpy="{fmtv(rpy)}"/>\n'
            f"      <geometry>{geom}</geometry>\n"
            f'      <material name="{VISUAL_MATERIAL[0]}"/>\n'
            "    </visual>\n"
        )
    for xyz, rpy, geom in collisions:
        s += (
            "    <collision>\n"
            f'      <origin xyz="{fmtv(xyz)}" rpy="{fmtv(rpy)}"/>\n'
            f"      <geometry>{geom}</geometry>\n"
            "    </collision>\n"
        )
    return s + "  </link>\n"


def joint_xml(name, kind, parent, child, xyz, rpy=(0, 0, 0), axis=None, limit=None, dyn=None):
    s = f'  <joint name="{name}" type="{kind}">\n'
    s += f'    <origin xyz="{fmtv(xyz)}" rpy="{fmtv(rpy)}"/>\n'
    s += f'    <parent link="{parent}"/>\n    <child link="{child}"/>\n'
    if axis is not None:
        s += f'    <axis xyz="{fmtv(axis)}"/>\n'
    if limit is not None:
        lo, hi, effort, vel = limit
        s += f'    <limit lower="{fmt(lo)}" upper="{fmt(hi)}" effort="{fmt(effort)}" velocity="{fmt(vel)}"/>\n'
    if dyn is not None:
        s += f'    <dynamics damping="{fmt(dyn[0])}" friction="{fmt(dyn[1])}"/>\n'
    return s + "  </joint>\n"


def material_xml():
    name, rgba = VISUAL_MATERIAL
    return f'  <material name="{name}">\n    <color rgba="{rgba}"/>\n  </material>\n'


def rod_visual(end, radius):
    """A cylinder from the link's origin to `end` (the next joint, in the link frame)."""
    length = math.sqrt(sum(x * x for x in end))
    centre = [x / 2 for x in end]
    # URDF cylinders lie along z: tilt z onto the rod (pitch about y, then yaw about z); a
    # cylinder has no direction, so a rod pointing down needs no tilt.
    d = [x / length for x in end]
    if d[2] < 0:
        d = [-x for x in d]
    pitch = math.acos(max(-1.0, min(1.0, d[2])))
    yaw = math.atan2(d[1], d[0]) if abs(d[0]) + abs(d[1]) > 1e-12 else 0.0
    return (centre, (0, pitch, yaw), f'<cylinder radius="{fmt(radius)}" length="{fmt(length)}"/>')


def body_pose(body):
    xyz = vec(body.get("pos", "0 0 0"))
    rpy = mat_to_rpy(quat_to_mat(vec(body.get("quat", "1 0 0 0"), 4)))
    return xyz, rpy


def a1_urdf(mjcf_path):
    tree = ET.parse(mjcf_path)
    trunk = tree.find(".//body[@name='trunk']")
    ti = trunk.find("inertial")
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Unitree A1, generated by robots/generate_urdfs.py from the MuJoCo Menagerie MJCF\n"
        "     (unitree_a1/a1.xml, BSD-3-Clause). Masses, COMs and inertias are the MJCF's\n"
        "     (diaginertia+quat rotated into the link frame; fullinertia taken as is).\n"
        "     Total 12.453 kg: trunk 4.713, per leg hip 0.696, thigh 1.013, calf 0.226 (the MJCF\n"
        "     calf already includes the 0.06 kg foot, so the foot links are massless).\n"
        "     Limits: MJCF ranges, effort 33.5 N m (actuator forcerange); velocity 52.4 / 28.6\n"
        "     rad/s from Unitree's URDF (the MJCF has none). dynamics: MJCF damping (1 abduction,\n"
        "     2 others) and frictionloss 0.2. MJCF armature 0.01 has no URDF field. -->\n",
        '<robot name="a1">\n',
        material_xml(),
        link_xml(
            "trunk",
            (float(ti.get("mass")), vec(ti.get("pos")), inertia_from_mjcf(ti)),
            [((0, 0, 0), (0, 0, 0), '<box size="0.25 0.08 0.114"/>')],
            [((0, 0, 0), (0, 0, 0), '<box size="0.25 0.08 0.114"/>')],
        ),
    ]
    for leg in LEGS:
        hip = trunk.find(f"body[@name='{leg}_hip']")
        thigh = hip.find(f"body[@name='{leg}_thigh']")
        calf = thigh.find(f"body[@name='{leg}_calf']")
        foot = calf.find("geom[@class='foot']")
        foot_pos = vec(foot.get("pos")) if foot is not None and foot.get("pos") else [0, 0, -0.2]
        sy = 1.0 if leg[1] == "L" else -1.0
        hv = A1_HIP_VISUAL
        visuals = {
            "hip": [((0, sy * hv["y"], 0), (math.pi / 2, 0, 0),
                     f'<cylinder radius="{fmt(hv["radius"])}" length="{fmt(hv["length"])}"/>')],
            "thigh": [rod_visual(body_pose(calf)[0], A1_THIGH_RADIUS)],
            "calf": [rod_visual(foot_pos, A1_CALF_RADIUS)],
        }
        parent = "trunk"
        for part, body in (("hip", hip), ("thigh", thigh), ("calf", calf)):
            inertial = body.find("inertial")
            joint = body.find("joint")
            assert joint.get("name") == f"{leg}_{part}_joint"
            axis = (1, 0, 0) if part == "hip" else (0, 1, 0)
            xyz, rpy = body_pose(body)
            lo, hi = A1_RANGE[part]
            out.append(
                joint_xml(
                    f"{leg}_{part}_joint",
                    "revolute",
                    parent,
                    f"{leg}_{part}",
                    xyz,
                    rpy,
                    axis,
                    (lo, hi, A1_EFFORT, A1_VELOCITY[part]),
                    (A1_DAMPING[part], A1_FRICTION),
                )
            )
            out.append(
                link_xml(
                    f"{leg}_{part}",
                    (float(inertial.get("mass")), vec(inertial.get("pos")), inertia_from_mjcf(inertial)),
                    visuals=visuals[part],
                )
            )
            parent = f"{leg}_{part}"
        out.append(joint_xml(f"{leg}_foot_fixed", "fixed", f"{leg}_calf", f"{leg}_foot", foot_pos))
        sphere = [((0, 0, 0), (0, 0, 0), f'<sphere radius="{FOOT_RADIUS}"/>')]
        out.append(link_xml(f"{leg}_foot", None, sphere, sphere))
    out.append("</robot>\n")
    return "".join(out)


# ---- paper B's robot (Table 3: 16.440 kg, body 14.668 kg, legs 1.772 kg, 0.545 x 0.315 m, 0.18 m links)
PB_BODY = dict(mass=14.668, lx=0.545, ly=0.315, lz=0.12)
PB_HIP_X, PB_HIP_Y, PB_HIP_OFFSET = 0.2225, 0.1075, 0.06
PB_L1 = PB_L2 = 0.18
PB_HIP = dict(mass=0.100, radius=0.04, length=0.06)  # cylinder along x, centre at half the offset
PB_THIGH = dict(mass=0.223, radius=0.015)  # rod along -z over the link length
PB_CALF = dict(mass=0.100, radius=0.010)
PB_FOOT = dict(mass=0.020, radius=0.02)  # solid sphere, separate fixed link (merged by loaders)


def box_inertia(m, a, b, c):
    return [m * (b * b + c * c) / 12, m * (a * a + c * c) / 12, m * (a * a + b * b) / 12, 0, 0, 0]


def cylinder_inertia(m, r, length, axis):
    along = m * r * r / 2
    across = m * (3 * r * r + length * length) / 12
    d = [across, across, across]
    d["xyz".index(axis)] = along
    return d + [0, 0, 0]


def paper_b_urdf():
    leg_mass = PB_HIP["mass"] + PB_THIGH["mass"] + PB_CALF["mass"] + PB_FOOT["mass"]
    assert abs(leg_mass - 0.443) < 1e-12
    assert abs(PB_BODY["mass"] + 4 * leg_mass - 16.44) < 1e-9
    b = PB_BODY
    out = [
        '<?xml version="1.0"?>\n',
        "<!-- Paper B's quadruped (Table 3 of paper-b-vision-free-erkf-sawbc.md), generated by\n"
        "     robots/generate_urdfs.py. The paper gives only masses and lengths; everything else\n"
        "     is an assumption, stated here and in robots/README.md:\n"
        "     body: solid box 0.545 x 0.315 x 0.12 m (height assumed), 14.668 kg, COM at the origin;\n"
        "     hip joints at (+-0.2225, +-0.1075, 0) (0.05 m in from the box edges), abduction about x;\n"
        "     thigh joint 0.06 m outward of the hip joint, thigh 0.18 m, shank (calf) 0.18 m, both about y;\n"
        "     per leg 0.443 kg = hip 0.100 (solid cylinder r 0.04, l 0.06, axis x, centred 0.03 m out)\n"
        "     + thigh 0.223 (solid cylinder r 0.015 over the 0.18 m link) + calf 0.100 (cylinder r 0.01)\n"
        "     + foot 0.020 (solid sphere r 0.02 on a fixed link at the shank end, merged into the calf).\n"
        "     Limits, damping and friction copied from the A1 (ranges, 33.5 N m, damping 1/2, friction 0.2). -->\n",
        '<robot name="paper_b">\n',
        material_xml(),
        link_xml(
            "trunk",
            (b["mass"], (0, 0, 0), box_inertia(b["mass"], b["lx"], b["ly"], b["lz"])),
            [((0, 0, 0), (0, 0, 0), f'<box size="{b["lx"]} {b["ly"]} {b["lz"]}"/>')],
            [((0, 0, 0), (0, 0, 0), f'<box size="{b["lx"]} {b["ly"]} {b["lz"]}"/>')],
        ),
    ]
    for leg in LEGS:
        sx = 1.0 if leg[0] == "F" else -1.0
        sy = 1.0 if leg[1] == "L" else -1.0
        parts = [
            ("hip", "trunk", (sx * PB_HIP_X, sy * PB_HIP_Y, 0), (1, 0, 0),
             (PB_HIP["mass"], (0, sy * PB_HIP_OFFSET / 2, 0),
              cylinder_inertia(PB_HIP["mass"], PB_HIP["radius"], PB_HIP["length"], "x"))),
            ("thigh", f"{leg}_hip", (0, sy * PB_HIP_OFFSET, 0), (0, 1, 0),
             (PB_THIGH["mass"], (0, 0, -PB_L1 / 2),
              cylinder_inertia(PB_THIGH["mass"], PB_THIGH["radius"], PB_L1, "z"))),
            ("calf", f"{leg}_thigh", (0, 0, -PB_L1), (0, 1, 0),
             (PB_CALF["mass"], (0, 0, -PB_L2 / 2),
              cylinder_inertia(PB_CALF["mass"], PB_CALF["radius"], PB_L2, "z"))),
        ]
        # Each part drawn as the solid its inertia assumes.
        visuals = {
            "hip": [((0, sy * PB_HIP_OFFSET / 2, 0), (0, math.pi / 2, 0),
                     f'<cylinder radius="{fmt(PB_HIP["radius"])}" length="{fmt(PB_HIP["length"])}"/>')],
            "thigh": [rod_visual((0, 0, -PB_L1), PB_THIGH["radius"])],
            "calf": [rod_visual((0, 0, -PB_L2), PB_CALF["radius"])],
        }
        for part, parent, xyz, axis, inertial in parts:
            lo, hi = A1_RANGE[part]
            out.append(
                joint_xml(f"{leg}_{part}_joint", "revolute", parent, f"{leg}_{part}", xyz, (0, 0, 0), axis,
                          (lo, hi, A1_EFFORT, A1_VELOCITY[part]), (A1_DAMPING[part], A1_FRICTION))
            )
            out.append(link_xml(f"{leg}_{part}", inertial, visuals=visuals[part]))
        fm, fr = PB_FOOT["mass"], PB_FOOT["radius"]
        ifoot = 0.4 * fm * fr * fr
        out.append(joint_xml(f"{leg}_foot_fixed", "fixed", f"{leg}_calf", f"{leg}_foot", (0, 0, -PB_L2)))
        sphere = [((0, 0, 0), (0, 0, 0), f'<sphere radius="{fr}"/>')]
        out.append(link_xml(f"{leg}_foot", (fm, (0, 0, 0), [ifoot, ifoot, ifoot, 0, 0, 0]), sphere, sphere))
    out.append("</robot>\n")
    return "".join(out)


def main():
    mjcf = Path(sys.argv[1]) if len(sys.argv) > 1 else DEFAULT_MJCF
    (ROOT / "robots" / "a1.urdf").write_text(a1_urdf(mjcf))
    (ROOT / "robots" / "paper-b.urdf").write_text(paper_b_urdf())
    print("wrote robots/a1.urdf and robots/paper-b.urdf")


if __name__ == "__main__":
    main()
