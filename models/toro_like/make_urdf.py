#!/usr/bin/env python3
"""Writes models/toro_like.urdf: a TORO-like humanoid for this project.

The numbers are a design of this project, not DLR's data. Sources and reasoning are in
models/README.md. Every link's inertia is that of a solid box of the link's mass and
stated size, so every inertia tensor is positive definite and satisfies the triangle
inequality by construction. Run:  python3 models/toro_like/make_urdf.py > models/toro_like.urdf
"""
import math

# ---------------------------------------------------------------- geometry (m) -------
ANKLE_H = 0.10      # sole -> ankle axes
SHANK_L = 0.40      # ankle -> knee
THIGH_L = 0.40      # knee -> hip axes
HIP_DZ = 0.05       # hip axes below pelvis origin
HIP_DY = 0.09       # hip axes lateral offset
TORSO_DZ = 0.10     # pelvis origin -> torso yaw axis
SHOULDER_DZ = 0.38  # torso yaw axis -> shoulder
SHOULDER_DY = 0.22
UPPER_ARM_L = 0.30
FOREARM_L = 0.26
TCP_L = 0.10        # wrist pitch axis -> grasp point
NECK_DZ = 0.46      # torso yaw axis -> neck yaw axis
NECK2_DZ = 0.06     # neck yaw -> neck pitch
HEAD_H = 0.17       # neck pitch axis -> top of head
SOLE = (0.22, 0.12)  # sole rectangle, length x width

# ------------------------------------------------------------------- links ----------
# name: (mass kg, com offset in link frame, box size for the inertia, inertial rpy)
LINKS = {
    "pelvis":        (8.0, (0.0, 0.0, -0.01), (0.20, 0.30, 0.15), (0, 0, 0)),
    "torso":         (17.0, (-0.02, 0.0, 0.22), (0.24, 0.36, 0.46), (0, 0.05, 0)),
    "neck":          (0.6, (0.0, 0.0, 0.03), (0.06, 0.06, 0.06), (0, 0, 0)),
    "head":          (4.0, (0.01, 0.0, 0.08), (0.20, 0.18, 0.20), (0, 0, 0)),
}
for s, y in (("l", 1.0), ("r", -1.0)):
    LINKS.update({
        f"{s}_hip_yaw_link":   (1.5, (0.0, 0.0, 0.03), (0.10, 0.08, 0.08), (0, 0, 0)),
        f"{s}_hip_roll_link":  (1.8, (0.0, y * 0.01, 0.0), (0.12, 0.10, 0.10), (0, 0, 0)),
        f"{s}_thigh":          (5.5, (0.0, y * 0.01, -0.18), (0.12, 0.12, THIGH_L), (0.04, 0, 0)),
        f"{s}_shank":          (3.5, (0.0, 0.0, -0.16), (0.10, 0.10, SHANK_L), (0, 0, 0)),
        f"{s}_ankle_link":     (0.8, (0.0, 0.0, 0.0), (0.08, 0.08, 0.06), (0, 0, 0)),
        f"{s}_foot":           (1.6, (0.02, 0.0, -0.06), (SOLE[0], SOLE[1], 0.06), (0, 0, 0)),
        f"{s}_shoulder_pitch_link": (1.6, (0.0, y * 0.04, 0.0), (0.10, 0.10, 0.10), (0, 0, 0)),
        f"{s}_shoulder_roll_link":  (1.8, (0.0, 0.0, -0.05), (0.10, 0.10, 0.12), (0, 0, 0)),
        f"{s}_upper_arm":      (2.3, (0.0, 0.0, -0.14), (0.09, 0.09, UPPER_ARM_L), (0, 0, 0)),
        f"{s}_forearm":        (1.5, (0.0, 0.0, -0.12), (0.08, 0.08, FOREARM_L), (0, 0, 0)),
        f"{s}_wrist_link":     (0.7, (0.0, 0.0, -0.02), (0.06, 0.06, 0.06), (0, 0, 0)),
        f"{s}_hand":           (0.8, (0.0, 0.0, -0.06), (0.04, 0.09, 0.12), (0, 0, y * 0.1)),
    })

# ------------------------------------------------------------------ joints ----------
# name: (parent, child, origin xyz, origin rpy, axis, lower, upper, torque Nm, speed rad/s)
JOINTS = {}
def j(name, parent, child, xyz, rpy, axis, lo, hi, tau, vel, kind="revolute"):
    JOINTS[name] = (parent, child, xyz, rpy, axis, lo, hi, tau, vel, kind)

for s, y in (("l", 1.0), ("r", -1.0)):
    # The legs of TORO: hip yaw-roll-pitch, knee, ankle pitch-roll (Englsberger et al. 2014).
    j(f"{s}_hip_yaw", "pelvis", f"{s}_hip_yaw_link", (0, y * HIP_DY, -HIP_DZ), (0, 0, 0), (0, 0, 1),
      -0.7, 0.7, 130, 2.5)
    j(f"{s}_hip_roll", f"{s}_hip_yaw_link", f"{s}_hip_roll_link", (0, 0, 0), (0, 0, 0), (1, 0, 0),
      -0.5 if y > 0 else -0.8, 0.8 if y > 0 else 0.5, 200, 2.5)
    j(f"{s}_hip_pitch", f"{s}_hip_roll_link", f"{s}_thigh", (0, 0, 0), (0, 0, 0), (0, 1, 0),
      -1.9, 0.7, 200, 2.5)
    j(f"{s}_knee", f"{s}_thigh", f"{s}_shank", (0, 0, -THIGH_L), (0, 0, 0), (0, 1, 0),
      0.0, 2.3, 200, 2.5)
    j(f"{s}_ankle_pitch", f"{s}_shank", f"{s}_ankle_link", (0, 0, -SHANK_L), (0, 0, 0), (0, 1, 0),
      -1.0, 0.7, 150, 2.5)
    j(f"{s}_ankle_roll", f"{s}_ankle_link", f"{s}_foot", (0, 0, 0), (0, 0, 0), (1, 0, 0),
      -0.4, 0.4, 100, 2.5)

j("torso_yaw", "pelvis", "torso", (0, 0, TORSO_DZ), (0, 0, 0), (0, 0, 1), -1.0, 1.0, 150, 2.0)

for s, y in (("r", -1.0), ("l", 1.0)):
    # Shoulders are mounted tilted 10 deg forward-down, as on the DLR arms (rpy exercised).
    j(f"{s}_shoulder_pitch", "torso", f"{s}_shoulder_pitch_link", (0.0, y * SHOULDER_DY, SHOULDER_DZ),
      (y * 0.17, 0, 0), (0, 1, 0), -3.0, 3.0, 100, 2.5)
    j(f"{s}_shoulder_roll", f"{s}_shoulder_pitch_link", f"{s}_shoulder_roll_link", (0, y * 0.02, 0),
      (0, 0, 0), (1, 0, 0), -0.3 if y > 0 else -2.8, 2.8 if y > 0 else 0.3, 100, 2.5)
    j(f"{s}_shoulder_yaw", f"{s}_shoulder_roll_link", f"{s}_upper_arm", (0, 0, -0.08), (0, 0, 0),
      (0, 0, 1), -2.9, 2.9, 80, 2.5)
    j(f"{s}_elbow", f"{s}_upper_arm", f"{s}_forearm", (0, 0, -UPPER_ARM_L + 0.08), (0, 0, 0), (0, 1, 0),
      -2.4, 0.0, 80, 2.5)
    j(f"{s}_wrist_roll", f"{s}_forearm", f"{s}_wrist_link", (0, 0, -FOREARM_L), (0, 0, 0), (0, 0, 1),
      -2.9, 2.9, 40, 3.0)
    j(f"{s}_wrist_pitch", f"{s}_wrist_link", f"{s}_hand", (0, 0, -0.03), (0, 0, 0), (0, 1, 0),
      -1.5, 1.5, 40, 3.0)

# Neck: position-controlled on TORO, fixed in the controller model (see core robot description).
j("neck_yaw", "torso", "neck", (0.0, 0, NECK_DZ), (0, 0, 0), (0, 0, 1), -1.5, 1.5, 10, 2.0)
j("neck_pitch", "neck", "head", (0, 0, NECK2_DZ), (0, 0, 0), (0, 1, 0), -0.6, 0.8, 10, 2.0)

# Massless frames on fixed joints: (name, parent, xyz, rpy, sole box or None)
FRAMES = []
for s, y in (("l", 1.0), ("r", -1.0)):
    FRAMES.append((f"{s}_foot_ft", f"{s}_foot", (0, 0, -0.02), (0, 0, 0), None))
    FRAMES.append((f"{s}_sole", f"{s}_foot", (0.02, 0, -ANKLE_H), (0, 0, 0), SOLE))
    # TCP: z out of the palm towards the other hand, x along the fingers.
    FRAMES.append((f"{s}_hand_tcp", f"{s}_hand", (0, 0, -TCP_L + 0.03), (y * math.pi / 2, 0, 0), None))
FRAMES.append(("imu", "torso", (-0.05, 0.0, 0.20), (0, 0, math.pi), None))


def f(v):
    return " ".join(repr(float(x)) if x != 0 else "0" for x in v)


def box_inertia(m, size):
    a, b, c = size
    return (m / 12 * (b * b + c * c), m / 12 * (a * a + c * c), m / 12 * (a * a + b * b))


def main():
    out = ['<?xml version="1.0"?>',
           '<!-- Generated by models/toro_like/make_urdf.py; edit that script, not this file. -->',
           '<robot name="toro_like">']
    for name, (m, com, size, rpy) in LINKS.items():
        ixx, iyy, izz = box_inertia(m, size)
        out += [f'  <link name="{name}">',
                '    <inertial>',
                f'      <origin xyz="{f(com)}" rpy="{f(rpy)}"/>',
                f'      <mass value="{m!r}"/>',
                f'      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>',
                '    </inertial>',
                '    <visual>',
                f'      <origin xyz="{f(com)}" rpy="{f(rpy)}"/>',
                f'      <geometry><box size="{f(size)}"/></geometry>',
                '    </visual>',
                '  </link>']
    for name, parent, xyz, rpy, sole in FRAMES:
        out.append(f'  <link name="{name}">')
        if sole:
            out += ['    <collision>',
                    f'      <geometry><box size="{f((sole[0], sole[1], 0.0))}"/></geometry>',
                    '    </collision>']
        out.append('  </link>')
    for name, (parent, child, xyz, rpy, axis, lo, hi, tau, vel, kind) in JOINTS.items():
        out += [f'  <joint name="{name}" type="{kind}">',
                f'    <parent link="{parent}"/>',
                f'    <child link="{child}"/>',
                f'    <origin xyz="{f(xyz)}" rpy="{f(rpy)}"/>',
                f'    <axis xyz="{f(axis)}"/>',
                f'    <limit lower="{lo!r}" upper="{hi!r}" effort="{float(tau)!r}" velocity="{vel!r}"/>',
                '  </joint>']
    for name, parent, xyz, rpy, sole in FRAMES:
        out += [f'  <joint name="{name}_joint" type="fixed">',
                f'    <parent link="{parent}"/>',
                f'    <child link="{name}"/>',
                f'    <origin xyz="{f(xyz)}" rpy="{f(rpy)}"/>',
                '  </joint>']
    out.append('</robot>')
    print("\n".join(out))
    total = sum(v[0] for v in LINKS.values())
    assert abs(total - 76.4) < 1e-9, total


if __name__ == "__main__":
    main()
