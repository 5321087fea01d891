#!/usr/bin/env python3
"""Writes the shipped arm URDFs of scenarios/arms/ from their makers' published kinematic
parameters (the sources are named in each file and below). Run from the repository root:
    /usr/bin/python3 scripts/make-arm-urdfs.py
Frames: each joint's <origin> is the fixed transform from the previous joint's frame, its axis z
(the DH / modified-DH joint axis); visuals are plain cylinders (not the makers' meshes)."""
import math
import pathlib

import numpy as np

OUT = pathlib.Path(__file__).resolve().parent.parent / "scenarios" / "arms"


def rz(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rx(t):
    c, s = math.cos(t), math.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def tr(x, y, z):
    m = np.eye(4)
    m[:3, 3] = [x, y, z]
    return m


def rpy(m):
    """URDF rpy of R = Rz(yaw) Ry(pitch) Rx(roll)."""
    r = m[:3, :3]
    pitch = math.atan2(-r[2, 0], math.hypot(r[0, 0], r[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:
        return 0.0, pitch, math.atan2(-r[0, 1], r[1, 1])
    return math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])


def num(v):
    v = 0.0 if abs(v) < 1e-15 else v
    return repr(float(v))


def origin(m):
    r, p, y = rpy(m)
    return f'<origin xyz="{num(m[0,3])} {num(m[1,3])} {num(m[2,3])}" rpy="{num(r)} {num(p)} {num(y)}"/>'


def link(name, length=0.0, radius=0.04):
    if length <= 0:
        return f'  <link name="{name}"/>\n'
    return (f'  <link name="{name}">\n    <visual>\n      <origin xyz="0 0 0" rpy="0 0 0"/>\n'
            f'      <geometry><cylinder radius="{radius}" length="{length:.3f}"/></geometry>\n'
            f'    </visual>\n  </link>\n')


def write(name, header, joints, tip, file):
    """joints: (name, origin 4x4, lower, upper, velocity, effort); tip: 4x4 after the last."""
    s = ['<?xml version="1.0"?>\n', header, f'<robot name="{name}">\n', link("base_link")]
    parent = "base_link"
    for i, (jn, m, lo, hi, vel, eff) in enumerate(joints):
        child = f"link{i + 1}"
        s.append(link(child, 0.1))
        s.append(f'  <joint name="{jn}" type="revolute">\n    <parent link="{parent}"/>\n'
                 f'    <child link="{child}"/>\n    {origin(m)}\n    <axis xyz="0 0 1"/>\n'
                 f'    <limit lower="{num(lo)}" upper="{num(hi)}" velocity="{num(vel)}" effort="{num(eff)}"/>\n'
                 f'  </joint>\n')
        parent = child
    s.append(link("flange"))
    s.append(f'  <joint name="flange_joint" type="fixed">\n    <parent link="{parent}"/>\n'
             f'    <child link="flange"/>\n    {origin(tip)}\n  </joint>\n')
    s.append("</robot>\n")
    (OUT / file).write_text("".join(s))


def from_standard_dh(dh):
    """dh rows (theta_offset, d, a, alpha): joint i origin = F_(i-1) Rz(offset_i), F = Tz Tx Rx."""
    def fixed(row):
        _, d, a, al = row
        return tr(0, 0, d) @ tr(a, 0, 0) @ rx(al)
    origins = []
    for i, row in enumerate(dh):
        prev = np.eye(4) if i == 0 else fixed(dh[i - 1])
        origins.append(prev @ rz(row[0]))
    return origins, fixed(dh[-1])


def main():
    OUT.mkdir(parents=True, exist_ok=True)
    deg = math.pi / 180
    # UR5e: Universal Robots, "DH parameters for calculations of kinematics and dynamics"
    # (universal-robots.com, UR5e column, standard DH); limits as in Universal Robots'
    # ur_description config/ur5e/joint_limits.yaml (positions +-2 pi, the elbow +-pi; speeds
    # pi rad/s; efforts 150, 150, 150, 28, 28, 28 N m).
    ur = [(0, 0.1625, 0, math.pi / 2), (0, 0, -0.425, 0), (0, 0, -0.3922, 0),
          (0, 0.1333, 0, math.pi / 2), (0, 0.0997, 0, -math.pi / 2), (0, 0.0996, 0, 0)]
    o, tip = from_standard_dh(ur)
    names = ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"]
    lim = [2 * math.pi, 2 * math.pi, math.pi, 2 * math.pi, 2 * math.pi, 2 * math.pi]
    eff = [150, 150, 150, 28, 28, 28]
    write("ur5e", "<!-- Universal Robots UR5e, kinematics only. Source: Universal Robots, 'DH parameters for\n"
          "     calculations of kinematics and dynamics' (UR5e: d1 = 0.1625, a2 = -0.425, a3 = -0.3922,\n"
          "     d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 m, alpha = 90, 0, 0, 90, -90, 0 deg, standard DH);\n"
          "     limits: ur_description config/ur5e/joint_limits.yaml. base_link = DH frame 0 (not\n"
          "     ur_description's base_link, which is turned by 180 deg about z); flange = DH frame 6.\n"
          "     Visuals are plain cylinders. Written by scripts/make-arm-urdfs.py. -->\n",
          [(names[i], o[i], -lim[i], lim[i], math.pi, eff[i]) for i in range(6)], tip, "ur5e.urdf")
    # Franka Emika Panda: Franka Control Interface documentation, "Robot and interface
    # specifications": modified (Craig) DH, T = Rx(alpha) Tx(a) Rz(theta) Tz(d), rows
    # (a, d, alpha) below, flange d = 0.107; joint limits q_min/q_max, speed limits and torque
    # limits of the same page.
    pa = [(0, 0.333, 0), (0, 0, -math.pi / 2), (0, 0.316, math.pi / 2), (0.0825, 0, math.pi / 2),
          (-0.0825, 0.384, -math.pi / 2), (0, 0, math.pi / 2), (0.088, 0, math.pi / 2)]
    qmax = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]
    qmin = [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]
    vel = [2.1750, 2.1750, 2.1750, 2.1750, 2.6100, 2.6100, 2.6100]
    tq = [87, 87, 87, 87, 12, 12, 12]
    o = [rx(al) @ tr(a, 0, 0) @ tr(0, 0, d) for a, d, al in pa]
    write("panda", "<!-- Franka Emika Panda, kinematics only. Source: Franka Control Interface documentation,\n"
          "     'Robot and interface specifications' (modified DH, Craig: a = 0, 0, 0, 0.0825, -0.0825, 0,\n"
          "     0.088 m; d = 0.333, 0, 0.316, 0, 0.384, 0, 0 m; alpha = 0, -90, 90, 90, -90, 90, 90 deg;\n"
          "     flange d = 0.107 m) and the joint position, velocity and torque limits of the same page.\n"
          "     Visuals are plain cylinders. Written by scripts/make-arm-urdfs.py. -->\n",
          [(f"panda_joint{i + 1}", o[i], qmin[i], qmax[i], vel[i], tq[i]) for i in range(7)],
          tr(0, 0, 0.107), "panda.urdf")
    # The DENSO VS-6556G from vservo's DH table (src/robots/denso_vs6556g.cpp); the test
    # test_urdf_arm compares its kinematics with the DH model's.
    de = [(0, 0.335, 0.075, -math.pi / 2), (-math.pi / 2, 0, 0.270, 0), (0, 0, 0.090, -math.pi / 2),
          (0, 0.295, 0, math.pi / 2), (0, 0, 0, -math.pi / 2), (0, 0.080, 0, 0)]
    dl = [(-170, 170, 262.5), (-100, 135, 240), (-119, 166, 300), (-190, 190, 300), (-120, 120, 300), (-360, 360, 480)]
    o, tip = from_standard_dh(de)
    write("denso_vs6556g", "<!-- DENSO VS-6556G written from vservo's DH table (src/robots/denso_vs6556g.cpp;\n"
          "     densoVs6556gParameters): base_link = DH frame 0, flange = DH frame 6. Efforts are not in\n"
          "     the table: 1000 N m is a placeholder (the kinematics ignore it). Written by\n"
          "     scripts/make-arm-urdfs.py. -->\n",
          [(f"joint{i + 1}", o[i], dl[i][0] * deg, dl[i][1] * deg, dl[i][2] * deg, 1000) for i in range(6)],
          tip, "denso_vs6556g.urdf")


if __name__ == "__main__":
    main()
