#!/usr/bin/env python3
"""The build-time generator rejects the same bad URDFs as the host loader, with a message naming
the element and a non-zero exit, writes nothing then, and accepts the good ones; a URDF of another
robot than the description, a bad namespace and an unwritable output are refused too; and a
failing run stops a CMake build. Run by ctest:
  test_urdf_to_header.py GENERATOR BAD_URDF_DIR TORO_URDF [TORO_DESCRIPTION CORE_CMAKELISTS ROBOT_MODULE]
(TORO_DESCRIPTION: the description header the build generated from models/toro_like/robot.toml.)"""
import os
import shutil
import subprocess
import sys
import tempfile

gen, bad_dir, toro = (os.path.abspath(a) for a in sys.argv[1:4])
toro_description = os.path.abspath(sys.argv[4]) if len(sys.argv) > 4 else None
core_cmakelists = sys.argv[5] if len(sys.argv) > 5 else None
robot_module = sys.argv[6] if len(sys.argv) > 6 else None  # cmake/WbcRobot.cmake
mini_description = os.path.join(bad_dir, "mini_description.hpp")

# file -> (exit status, text the message must contain)
CASES = {
    "missing_inertia.urdf": (1, "link 'b': missing <inertial>"),
    "unknown_joint_type.urdf": (1, "joint 'j2': unknown joint type 'screw'"),
    "prismatic_joint.urdf": (1, "joint 'j2': unsupported joint type 'prismatic'"),
    "kinematic_loop.urdf": (1, "link 'a': kinematic loop"),
    "missing_limit.urdf": (1, "joint 'j2': revolute joint without <limit>"),
    "unknown_link.urdf": (1, "joint 'j2': child link 'ghost' does not exist"),
    "malformed_xml.urdf": (1, "malformed XML"),
    # issue 10 item 9: what the docstring promised but the script let through
    "mass_zero.urdf": (1, "link 'a': invalid mass or inertia: mass 0.0 kg (must be positive and finite)"),
    "mass_negative.urdf": (1, "link 'a': invalid mass or inertia: mass -1.0 kg"),
    "inertia_not_positive_definite.urdf": (1, "link 'a': invalid mass or inertia: inertia not positive definite"),
    "triangle_inequality.urdf": (1, "link 'b': invalid mass or inertia: inertia violates the triangle inequality"),
    "axis_zero.urdf": (1, "joint 'j2': zero joint axis '0 0 0'"),
    "limit_reversed.urdf": (1, "joint 'j2': <limit> lower 1.0 > upper -1.0"),
    # unreadable numbers: the same strict grammar as the host loader
    "mass_nan.urdf": (1, "link 'a': <mass value> 'nan' is not a finite decimal number"),
    "mass_text.urdf": (1, "link 'a': <mass value> 'abc' is not a finite decimal number"),
    "mass_comma.urdf": (1, "link 'a': <mass value> '1,5' is not a finite decimal number"),
    "mass_inf.urdf": (1, "link 'a': <mass value> '1e999' is not a finite decimal number"),
    "mass_missing.urdf": (1, "link 'a': <inertial> without <mass>"),
    "inertial_origin_text.urdf": (1, "link 'a': <inertial origin xyz> '0 0 x': 'x' is not a finite decimal number"),
    "inertia_text.urdf": (1, "link 'a': <inertia iyy> '0.01kg' is not a finite decimal number"),
    "axis_text.urdf": (1, "joint 'j2': <axis xyz> '0 1 zero': 'zero'"),
    "box_size_text.urdf": (1, "link 'b': <collision box size> '0.2 0.1 thin': 'thin'"),
}

failures = 0
passed = 0


def report(ok, what):
    global failures, passed
    print(f"{'PASS' if ok else 'FAIL'} {what}")
    failures += not ok
    passed += bool(ok)


def run(*args):
    return subprocess.run([sys.executable, gen, *args], capture_output=True, text=True)


def first_line(text):
    return text.strip().splitlines()[-1] if text.strip() else ""


with tempfile.TemporaryDirectory() as tmp:
    out = os.path.join(tmp, "h.hpp")
    r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", out, "--namespace", "mini", "--description",
            mini_description)
    report(r.returncode == 0 and os.path.exists(out), f"valid_mini.urdf: accepted (rc {r.returncode}) {r.stderr.strip()}")
    r = run(toro, "--output", out, "--namespace", "toro_like", *(["--description", toro_description] if toro_description else []))
    report(r.returncode == 0 and "kToroLikeMovableJointCount = 27" in open(out).read(),
           f"toro_like.urdf: 27 movable joints (rc {r.returncode}) {r.stderr.strip()}")
    for name, (status, expected) in CASES.items():
        target = os.path.join(tmp, name + ".hpp")
        r = run(os.path.join(bad_dir, name), "--output", target, "--namespace", "mini")
        ok = r.returncode == status and expected in r.stderr and not os.path.exists(target) and "Traceback" not in r.stderr
        report(ok, f"{name}: rc {r.returncode}: {first_line(r.stderr)}")

    # A different robot: a mini URDF whose joint j1 is called 'hip'; and the TORO URDF with a
    # renamed joint, a missing frame, or an extra movable joint, against the TORO description.
    r = run(os.path.join(bad_dir, "other_robot.urdf"), "--output", out + "o", "--namespace", "mini", "--description",
            mini_description)
    report(r.returncode == 1 and "joint 'j1' is not a movable joint of robot 'mini'" in r.stderr and
           not os.path.exists(out + "o"), f"other_robot.urdf against the mini description: {first_line(r.stderr)}")
    r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", out + "m", "--namespace", "mini", "--description",
            toro_description or mini_description.replace("mini_", "none_"))
    report(r.returncode == 1 and "is not" in r.stderr and not os.path.exists(out + "m"),
           f"the mini URDF against the TORO description: {first_line(r.stderr)}")
    if toro_description:
        text = open(toro).read()

        def changed(new):  # a variant that is the unchanged URDF would test nothing
            assert new != text, "the URDF's text changed: this variant no longer applies"
            return new

        variants = {
            "a renamed joint": (text.replace('name="l_knee"', 'name="l_knee_joint"', 1), "joint 'l_knee' is not a movable joint"),
            "a missing frame": (text.replace('<link name="imu">', '<link name="imu_board">').replace(
                '<child link="imu"/>', '<child link="imu_board"/>'), "frame 'imu' is neither a link"),
            "an extra movable joint": (text.replace('<joint name="l_foot_ft_joint" type="fixed">',
                                                  '<joint name="l_foot_ft_joint" type="continuous">'
                                                  '<limit effort="1" velocity="1"/>', 1).replace(
                '<link name="l_foot_ft">', '<link name="l_foot_ft"><inertial><mass value="0.1"/>'
                '<inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>', 1),
                                    "robot 'toro_like' has 28 movable joints, the description 25 + 2 locked; "
                                    "not in the description: ['l_foot_ft_joint']"),
        }
        # A locked joint with an unusable <limit> (effort 0): buildModel ignores it, and so does
        # the generator; the same on a torque-controlled joint is refused.
        zero_effort = changed(text.replace('<limit lower="-1.5" upper="1.5" effort="10.0" velocity="2.0"/>',
                                           '<limit lower="-1.5" upper="1.5" effort="0.0" velocity="2.0"/>', 1))
        path = os.path.join(tmp, "locked_zero_effort.urdf")
        open(path, "w").write(zero_effort)
        r = run(path, "--output", out + "z", "--namespace", "toro_like", "--description", toro_description)
        report(r.returncode == 0, f"TORO with the locked neck_yaw's effort 0: accepted (rc {r.returncode}) {first_line(r.stderr)}")
        for what, (xml, expected) in variants.items():
            assert xml != text, what
            path = os.path.join(tmp, what.replace(" ", "_") + ".urdf")
            open(path, "w").write(xml)
            r = run(path, "--output", out + "v", "--namespace", "toro_like", "--description", toro_description)
            report(r.returncode == 1 and expected in r.stderr and not os.path.exists(out + "v"),
                   f"TORO with {what}: {first_line(r.stderr)}")
        # A continuous joint without <limit>: fine when the description locks it (the neck), refused
        # when it is torque-controlled (torso_yaw), as buildModel does at start-up.
        def continuous_without_limit(name, lim):
            new = text.replace(f'<joint name="{name}" type="revolute">', f'<joint name="{name}" type="continuous">', 1)
            assert lim in new, f"no {lim} in the URDF"
            return changed(new.replace(lim, "", 1))
        locked = continuous_without_limit("neck_yaw", '<limit lower="-1.5" upper="1.5" effort="10.0" velocity="2.0"/>')
        path = os.path.join(tmp, "locked_continuous.urdf")
        open(path, "w").write(locked)
        r = run(path, "--output", out + "l", "--namespace", "toro_like", "--description", toro_description)
        report(r.returncode == 0 and os.path.exists(out + "l"),
               f"TORO with the locked neck_yaw continuous, without <limit>: accepted (rc {r.returncode}) {first_line(r.stderr)}")
        moving = continuous_without_limit("torso_yaw", '<limit lower="-1.0" upper="1.0" effort="150.0" velocity="2.0"/>')
        path = os.path.join(tmp, "moving_continuous.urdf")
        open(path, "w").write(moving)
        r = run(path, "--output", out + "t", "--namespace", "toro_like", "--description", toro_description)
        report(r.returncode == 1 and "joint 'torso_yaw': continuous joint without <limit>" in r.stderr and
               not os.path.exists(out + "t"), f"TORO with torso_yaw continuous, without <limit>: {first_line(r.stderr)}")
        # Names the Model stores must fit a wbc::Name (47 characters); others may be longer.
        long_name = "x" * 60
        stored = changed(text.replace('"l_knee"', f'"{long_name}"'))
        path = os.path.join(tmp, "long_joint.urdf")
        open(path, "w").write(stored)
        locked_desc = os.path.join(tmp, "long_description.hpp")
        open(locked_desc, "w").write(open(toro_description).read().replace('"l_knee"', f'"{long_name}"'))
        r = run(path, "--output", out + "n", "--namespace", "toro_like", "--description", locked_desc)
        report(r.returncode == 1 and f"joint '{long_name}': name longer than 47 characters" in r.stderr and
               not os.path.exists(out + "n"), f"TORO with a 60-character torque-controlled joint: {first_line(r.stderr)}")
        unstored = changed(text.replace('"imu_joint"', f'"{long_name}"'))
        path = os.path.join(tmp, "long_fixed.urdf")
        open(path, "w").write(unstored)
        r = run(path, "--output", out + "f", "--namespace", "toro_like", "--description", toro_description)
        report(r.returncode == 0, f"TORO with a 60-character fixed joint: accepted (rc {r.returncode}) {first_line(r.stderr)}")
        r = run(toro, "--output", out + "d", "--namespace", "toro_like", "--description", os.path.join(tmp, "none.hpp"))
        report(r.returncode == 1 and "robot description" in r.stderr and "No such file" in r.stderr,
               f"a missing description header: {first_line(r.stderr)}")

    # --inertia-policy nearest-valid: an inertia that only breaks the triangle inequality passes
    # with a note, and the header tells buildModel to repair it; the default refuses it (CASES).
    r = run(os.path.join(bad_dir, "triangle_inequality.urdf"), "--output", out + "i", "--namespace", "mini",
            "--inertia-policy", "nearest-valid")
    report(r.returncode == 0 and "note: link 'b': inertia violates the triangle inequality" in r.stderr and
           "InertiaPolicy::kNearestValid" in open(out + "i").read(),
           f"triangle_inequality.urdf --inertia-policy nearest-valid: accepted (rc {r.returncode}) {first_line(r.stderr)}")
    r = run(os.path.join(bad_dir, "inertia_not_positive_definite.urdf"), "--output", out + "p", "--namespace", "mini",
            "--inertia-policy", "nearest-valid")
    report(r.returncode == 1 and "not positive definite" in r.stderr and not os.path.exists(out + "p"),
           f"not positive definite, --inertia-policy nearest-valid: still refused: {first_line(r.stderr)}")
    r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", out + "r", "--namespace", "mini")
    report(r.returncode == 0 and "InertiaPolicy::kReject" in open(out + "r").read(),
           f"valid_mini.urdf: the header's policy is kReject by default (rc {r.returncode})")

    # Frame definitions (issue 14 item 2): a description may define frames that are not links,
    # with an offset and a rectangle; the generator checks them as buildModel does.
    mini_text = open(mini_description).read()

    def with_frames(frames, definitions):
        path = os.path.join(tmp, "frames_description.hpp")
        text = mini_text.replace('kFrameNames[1] = {"b"}', f"kFrameNames[{len(frames)}] = {{" +
                                 ", ".join(f'"{f}"' for f in frames) + "}").replace("kFrameNames, 1", f"kFrameNames, {len(frames)}")
        if definitions:
            text = text.replace("nullptr, 0};", f"nullptr, 0, kFrameDefinitions, {len(definitions)}}};")
            text = text.replace("inline constexpr RobotDescription",
                                "inline constexpr FrameDefinition kFrameDefinitions[] = {\n" +
                                "".join(f"    {d},\n" for d in definitions) + "};\ninline constexpr RobotDescription")
        open(path, "w").write(text)
        return path

    contact = '{"b_contact", "b", {0.0, 0.0, -0.05}, {0.0, 0.0, 1.5707963267948966}, 0.2, 0.1}'
    frame_cases = [
        (["b", "b_contact"], [contact], 0, ""),
        (["b", "b_contact"], [contact.replace('"b", {', '"ghost", {')], 1,
         "frame definition 'b_contact': link 'ghost' is not a link of robot 'mini'"),
        (["b"], [contact], 1, "frame definition 'b_contact' is not listed in kFrameNames"),
        (["b", "a"], [contact.replace('"b_contact"', '"a"')], 1, "frame definition 'a' has the name of a link"),
        (["b", "b_contact"], [contact, contact], 1, "frame definition 'b_contact' is defined twice"),
        (["b", "b_contact"], [contact.replace("0.2, 0.1}", "0.2, 0.0}")], 1, "rectangle 0.2 x 0.0 m that is not two positive"),
        (["b", "b_contact"], [contact.replace("0.2, 0.1}", "-0.2, -0.1}")], 1, "rectangle -0.2 x -0.1 m"),
        (["b", "b_contact"], [contact.replace("-0.05", "kDrop")], 1, "frame definition 'b_contact': cannot read its numbers"),
        (["b", "b_contact"], [contact.replace(", 0.1}", "}")], 1, "cannot read every kFrameDefinitions entry"),
        (["b", "b_contact"], [], 1, "frame 'b_contact' is neither a link of robot 'mini' nor in kFrameDefinitions"),
        (["b", "b"], [], 1, "frame 'b' is listed twice in kFrameNames"),
    ]
    # kDescription must pass the definitions (what buildModel sees): a count that differs from
    # the array stops the build; an array kDescription does not pass is not checked.
    path = with_frames(["b", "b_contact"], [contact])
    text = open(path).read()
    open(path, "w").write(text.replace("kFrameDefinitions, 1}", "kFrameDefinitions, 2}"))
    r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", out + "fdn", "--namespace", "mini", "--description", path)
    report(r.returncode == 1 and "kDescription passes 2 frame definitions, kFrameDefinitions[] has 1" in r.stderr,
           f"kDescription's definition count differs from the array: {first_line(r.stderr)}")
    for k, (frames, definitions, status, expected) in enumerate(frame_cases):
        target = out + f"fd{k}"
        r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", target, "--namespace", "mini", "--description",
                with_frames(frames, definitions))
        ok = r.returncode == status and expected in r.stderr and os.path.exists(target) == (status == 0) and \
            "Traceback" not in r.stderr
        report(ok, f"frames {frames}, definitions {definitions}: rc {r.returncode}: {first_line(r.stderr)}")

    # A collision box's <origin> reaches the header (buildModel decides whether it lies on the
    # frame); a negative side stops the build.
    boxed = open(os.path.join(bad_dir, "valid_mini.urdf")).read().replace(
        '<link name="b">', '<link name="b"><collision><origin xyz="0.01 0 0.02" rpy="0 0 0"/>'
        '<geometry><box size="0.2 0.1 0.04"/></geometry></collision>')
    path = os.path.join(tmp, "boxed.urdf")
    open(path, "w").write(boxed)
    r = run(path, "--output", out + "bx", "--namespace", "mini")
    report(r.returncode == 0 and "true, {0.2, 0.1, 0.04}, {{0.01, 0.0, 0.02}, {0.0, 0.0, 0.0, 1.0}}" in open(out + "bx").read(),
           f"a collision box with an <origin>: its pose is in the header (rc {r.returncode}) {first_line(r.stderr)}")
    open(path, "w").write(boxed.replace('size="0.2 0.1 0.04"', 'size="0.2 -0.1 0.04"'))
    r = run(path, "--output", out + "bn", "--namespace", "mini")
    report(r.returncode == 1 and "link 'b': <collision box size> '0.2 -0.1 0.04': a negative side" in r.stderr and
           not os.path.exists(out + "bn"), f"a collision box with a negative side: {first_line(r.stderr)}")

    # More links or joints than buildModel's workspace (kMaxUrdfElements = 128) stop the build
    # instead of the board's start-up: 130 fixed sensor links hung from the pelvis.
    many = open(os.path.join(bad_dir, "valid_mini.urdf")).read().replace("</robot>", "".join(
        f'<link name="s{k}"/><joint name="s{k}_joint" type="fixed"><parent link="pelvis"/><child link="s{k}"/></joint>'
        for k in range(130)) + "</robot>")
    path = os.path.join(tmp, "many.urdf")
    open(path, "w").write(many)
    r = run(path, "--output", out + "many", "--namespace", "mini")
    report(r.returncode == 1 and "133 links and 132 joints: buildModel takes at most 128" in r.stderr and
           not os.path.exists(out + "many"), f"133 links: {first_line(r.stderr)}")

    # Robot configuration files (--config, tools/robot_config.py): TORO's own config writes both
    # headers; bad configurations are refused naming the key, and nothing is written.
    toro_config = os.path.join(os.path.dirname(toro), "toro_like", "robot.toml")
    r = run(toro, "--output", out + "cu", "--namespace", "toro_like", "--config", toro_config,
            "--description-output", out + "cd")
    report(r.returncode == 0 and "kToroLikeMovableJointCount = 27" in open(out + "cu").read() and
           'kDescription{"pelvis", kJointNames, kNumJoints' in open(out + "cd").read(),
           f"models/toro_like/robot.toml: both headers written (rc {r.returncode}) {first_line(r.stderr)}")
    mini_config = 'base_link = "pelvis"\njoints = ["j1", "j2"]\nframes = ["b"]\n'
    config_cases = [
        (mini_config, 0, ""),
        (mini_config + 'joint = ["j1"]\n', 1, "unknown key ['joint']"),
        (mini_config.replace('frames = ["b"]\n', ""), 1, "missing ['frames']"),
        (mini_config.replace('["j1", "j2"]', '"j1"'), 1, "joints: expected a non-empty list of strings"),
        (mini_config.replace('["j1", "j2"]', '["j1", "j1"]'), 1, "joints: 'j1' is listed twice"),
        (mini_config.replace('["j1", "j2"]', '["j1"]') + 'locked_joints = [{ name = "j1" }]\n', 1,
         "locked joint 'j1' is listed twice, or also in joints"),
        (mini_config.replace('["j1", "j2"]', '["j1"]') + 'locked_joints = [{ name = "j2", angle = 0.1 }]\n', 1,
         "locked_joints[0]: unknown key ['angle']"),
        (mini_config.replace('["j1", "j2"]', '["j1", "hip"]'), 1,
         "robot configuration c.toml: joint 'hip' is not a movable joint of robot 'mini'"),
        ("base_link = pelvis\n", 1, "not valid TOML"),
        (mini_config.replace('["b"]', '["b", "c"]') + '[[frame_definitions]]\nname = "c"\nlink = "ghost"\n', 1,
         "frame definition 'c': link 'ghost' is not a link of robot 'mini'"),
        (mini_config.replace('["b"]', '["b", "c"]') + '[[frame_definitions]]\nname = "c"\nlink = "b"\n'
         'xyz_m = [0.0, nan, 0.0]\n', 1, "frame_definitions[0].xyz_m[1]: nan is not a finite number"),
        (mini_config.replace('["b"]', '["b", "c"]') + '[[frame_definitions]]\nname = "c"\nlink = "b"\n'
         'rectangle_m = [0.2]\n', 1, "rectangle_m: expected a list of 2 numbers"),
        (mini_config.replace('["b"]', '["c_d", "c-d"]') + '[[frame_definitions]]\nname = "c_d"\nlink = "b"\n'
         '[[frame_definitions]]\nname = "c-d"\nlink = "b"\n', 1, "give one constant name 'kFrameCD'"),
        (mini_config.replace('["b"]', '["b", "names"]') + '[[frame_definitions]]\nname = "names"\nlink = "b"\n', 1,
         "'names' gives the constant kFrameNames, which the header uses for an array"),
        (mini_config.replace('["b"]', '["b", "c"]'), 1, "frame 'c' is neither a link of robot 'mini' nor in [[frame_definitions]]"),
        (mini_config + '[[buses]]\njoints = ["j2", "j1"]\n', 0, ""),
        (mini_config + '[[buses]]\njoints = ["j1"]\n', 1, "buses: joints on no bus: ['j2']"),
        (mini_config + '[[buses]]\njoints = ["j1"]\n[[buses]]\njoints = ["j1", "j2"]\n', 1,
         "buses[1].joints: 'j1' is on bus 0 already"),
        (mini_config + '[[buses]]\njoints = ["j1", "j3"]\n', 1, "buses[0].joints: 'j3' is not one of the torque-controlled joints"),
        (mini_config + '[[buses]]\njoints = ["j1", "j2"]\nnodes = 2\n', 1, "buses[0]: unknown key ['nodes']"),
        (mini_config + "".join('[[buses]]\njoints = ["j1"]\n' for _ in range(9)), 1, "buses: 9 buses, at most 8"),
    ]
    for k, (text, status, expected) in enumerate(config_cases):
        path = os.path.join(tmp, "c.toml")
        open(path, "w").write(text)
        r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", out + f"cu{k}", "--namespace", "mini",
                "--config", path, "--description-output", out + f"cd{k}")
        ok = r.returncode == status and expected in r.stderr and "Traceback" not in r.stderr and \
            os.path.exists(out + f"cu{k}") == (status == 0) and os.path.exists(out + f"cd{k}") == (status == 0)
        report(ok, f"config {text.splitlines()[-1]!r}: rc {r.returncode}: {first_line(r.stderr)}")
    # The bus table of the first bus case: node 1 of bus 0 is j2 (joint 1), node 2 is j1 (joint 0).
    open(path, "w").write(mini_config + '[[buses]]\njoints = ["j2", "j1"]\n')
    r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", out + "bu", "--namespace", "mini", "--config", path,
            "--description-output", out + "bd")
    text = open(out + "bd").read() if r.returncode == 0 else ""
    report("kNumBuses = 1;" in text and "kBusNodeCounts[kNumBuses] = {2};" in text and
           "kBusJointOfNode[kNumJoints] = {1, 0};" in text, f"[[buses]] -> kNumBuses, kBusNodeCounts, kBusJointOfNode (rc {r.returncode})")
    for args in (["--config", path], ["--config", path, "--description", mini_description, "--description-output", out + "x"],
                 ["--description-output", out + "x"]):
        r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", out + "ca", "--namespace", "mini", *args)
        report(r.returncode == 2 and not os.path.exists(out + "ca"), f"{args}: rc {r.returncode}: {first_line(r.stderr)}")

    # Arguments and output.
    for ns in ("a b;c", "1abc", "a::b", "", "x\"y"):
        r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", out + "n", "--namespace", ns)
        report(r.returncode == 2 and "--namespace" in r.stderr and not os.path.exists(out + "n"),
               f"--namespace {ns!r}: rc {r.returncode}: {first_line(r.stderr)}")
    for bad_out in ("/proc/no/such/dir/h.hpp", tmp, os.path.join(out, "below_a_file.hpp")):
        r = run(os.path.join(bad_dir, "valid_mini.urdf"), "--output", bad_out, "--namespace", "mini")
        report(r.returncode == 3 and "cannot write" in r.stderr and "Traceback" not in r.stderr,
               f"--output {bad_out}: rc {r.returncode}: {first_line(r.stderr)}")
    left = [f for f in os.listdir(tmp) if f.startswith(".urdf_to_header.")]
    report(not left, f"no temporary file left behind {left}")

    # The build stops: a CMake rule like core/CMakeLists.txt's around a bad URDF fails the build,
    # with the generator's message, and writes no header; the real rule passes --description.
    cmake, ninja = shutil.which("cmake"), shutil.which("ninja")
    if cmake and ninja:
        proj = os.path.join(tmp, "proj")
        os.makedirs(proj)
        with open(os.path.join(proj, "CMakeLists.txt"), "w") as f:
            f.write(f"""cmake_minimum_required(VERSION 3.22)
project(gen_check NONE)
add_custom_command(OUTPUT ${{CMAKE_BINARY_DIR}}/gen.hpp
  COMMAND "{sys.executable}" "{gen}" "{os.path.join(bad_dir, 'mass_zero.urdf')}" --output ${{CMAKE_BINARY_DIR}}/gen.hpp
          --namespace mini --description "{mini_description}"
  VERBATIM)
add_custom_target(gen ALL DEPENDS ${{CMAKE_BINARY_DIR}}/gen.hpp)
""")
        b = os.path.join(proj, "build")
        c = subprocess.run([cmake, "-S", proj, "-B", b, "-G", "Ninja"], capture_output=True, text=True)
        r = subprocess.run([cmake, "--build", b], capture_output=True, text=True)
        report(c.returncode == 0 and r.returncode != 0 and "invalid mass or inertia" in r.stdout + r.stderr and
               not os.path.exists(os.path.join(b, "gen.hpp")),
               f"a CMake build around a bad URDF stops (configure rc {c.returncode}, build rc {r.returncode}): "
               f"{first_line(c.stderr + r.stdout + r.stderr)}")
    else:
        print("SKIP the CMake build check (no cmake/ninja on PATH)")
    if core_cmakelists:
        # core/CMakeLists.txt calls wbc_generate_robot_header (cmake/WbcRobot.cmake) with a
        # CONFIG, which the function passes to the generator as --config.
        rule = open(core_cmakelists).read()
        module = open(robot_module).read() if robot_module else ""
        report("CONFIG ${PROJECT_SOURCE_DIR}/models/toro_like/robot.toml" in rule and "wbc_generate_robot_header(" in rule and
               "urdf_to_header" in module and '--config "${config}" --description-output' in module,
               "core/CMakeLists.txt runs the generator with --config models/toro_like/robot.toml (wbc_generate_robot_header)")

print(f"{passed} passed, {failures} failed")
sys.exit(1 if failures else 0)
