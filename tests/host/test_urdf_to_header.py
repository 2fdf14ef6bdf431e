#!/usr/bin/env python3
"""The build-time generator rejects the same bad URDFs with a message naming the element,
and accepts the good ones. Run by ctest: test_urdf_to_header.py GENERATOR BAD_URDF_DIR TORO_URDF"""
import os
import subprocess
import sys
import tempfile

gen, bad_dir, toro = sys.argv[1:4]
CASES = {
    "missing_inertia.urdf": "link 'b': missing <inertial>",
    "unknown_joint_type.urdf": "joint 'j2': unknown joint type 'screw'",
    "prismatic_joint.urdf": "joint 'j2': unsupported joint type 'prismatic'",
    "kinematic_loop.urdf": "link 'a': kinematic loop",
    "missing_limit.urdf": "joint 'j2': revolute joint without <limit>",
    "unknown_link.urdf": "joint 'j2': child link 'ghost' does not exist",
    "malformed_xml.urdf": "malformed XML",
}
failures = 0
with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "h.hpp")
    for name in ("valid_mini.urdf", "triangle_inequality.urdf"):  # inertia values are checked by buildModel
        r = subprocess.run([sys.executable, gen, os.path.join(bad_dir, name), "--output", out, "--namespace", "mini"],
                           capture_output=True, text=True)
        ok = r.returncode == 0 and os.path.exists(out)
        print(f"{'PASS' if ok else 'FAIL'} {name}: accepted")
        failures += not ok
    r = subprocess.run([sys.executable, gen, toro, "--output", out, "--namespace", "toro_like"], capture_output=True,
                       text=True)
    ok = r.returncode == 0 and "kToroLikeMovableJointCount = 27" in open(out).read()
    print(f"{'PASS' if ok else 'FAIL'} toro_like.urdf: 27 movable joints")
    failures += not ok
    for name, expected in CASES.items():
        r = subprocess.run([sys.executable, gen, os.path.join(bad_dir, name), "--output", out + name, "--namespace",
                            "mini"], capture_output=True, text=True)
        ok = r.returncode != 0 and expected in r.stderr and not os.path.exists(out + name)
        print(f"{'PASS' if ok else 'FAIL'} {name}: {r.stderr.strip()}")
        failures += not ok
print(f"{len(CASES) + 3 - failures} passed, {failures} failed")
sys.exit(1 if failures else 0)
