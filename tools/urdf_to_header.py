#!/usr/bin/env python3
"""Generates the board build's model header from a URDF.

The board has no file system and no XML parser, so the URDF is compiled in: this script
writes the URDF's numbers as constexpr wbc::UrdfLinkRecord / UrdfJointRecord tables
(core/include/wbc/core/urdf_records.hpp); wbc::buildModel() turns them into a Model at start-up,
exactly as it does for the records tools/urdf_loader reads with urdfdom on the host.
Numbers are written with repr() (shortest round-trip), and rpy is turned into a quaternion
with urdfdom's formula and operation order, so both paths give bit-identical Models.

A malformed, unsupported or physically invalid URDF stops the build with a message naming the
element, before anything is written:
  - every number is a finite decimal number (no nan, inf, hex, "3,5", trailing text), with the
    same grammar as tools/urdf_loader.cpp;
  - a link with <inertial> has a positive mass and an inertia that is positive definite and
    satisfies the triangle inequality (with --inertia-policy nearest-valid, an inertia that only
    breaks the triangle inequality passes with a note, and the header tells buildModel to use the
    nearest valid inertia: InertiaPolicy::kNearestValid); moving links and the root have an
    <inertial>;
  - a movable joint has a non-zero axis and a <limit> with lower <= upper, effort > 0 and
    velocity > 0 (a continuous joint the description locks may have none); joint types
    revolute, continuous or fixed; one tree, no loops;
  - with --config ROBOT.toml (tools/robot_config.py; the build passes models/toro_like/robot.toml)
    or --description HEADER (a hand-written description header): the URDF is the robot described
    -- its base link is the root, its joints and locked joints are exactly the URDF's movable
    joints, listed parents first, and its frames are URDF links or sound frame definitions; the
    names the Model stores (robot, base, torque-controlled joints and the links they move,
    frames) fit a wbc::Name; torque-controlled joints have a <limit>. With --config the
    robot-description header is written to --description-output.

  urdf_to_header.py MODEL.urdf --output HEADER.hpp --namespace NAME
                    [--description ROBOT.hpp | --config ROBOT.toml --description-output DESC.hpp]
                    [--inertia-policy reject|nearest-valid]

Exit status: 0 written; 1 the URDF or the description was rejected (nothing written);
2 bad arguments (e.g. a namespace that is not an identifier); 3 the output cannot be written.
The output is written to a temporary file and renamed, so it is never left half-written.
"""
import argparse
import math
import os
import re
import sys
import tempfile
import xml.etree.ElementTree as ET

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import robot_config  # noqa: E402  (beside this script, installed with it)

SUPPORTED = {"revolute": "kRevolute", "continuous": "kContinuous", "fixed": "kFixed"}
KNOWN = {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"}


class UrdfError(Exception):
    pass


# A decimal number as the URDF spec writes them; the same grammar as tools/urdf_loader.cpp.
NUMBER = re.compile(r"[+-]?([0-9]+(\.[0-9]*)?|\.[0-9]+)([eE][+-]?[0-9]+)?")


def numbers(text, count, where):
    if text is None:
        raise UrdfError(f"{where}: missing")
    values = []
    for token in text.split():
        value = float(token) if NUMBER.fullmatch(token) else math.nan
        if not math.isfinite(value):  # also 1e999, which overflows
            if count == 1:
                raise UrdfError(f"{where} '{text}' is not a finite decimal number")
            raise UrdfError(f"{where} '{text}': '{token}' is not a finite decimal number")
        values.append(value)
    if len(values) != count:
        raise UrdfError(f"{where} '{text}': expected {count} number{'s' if count > 1 else ''}, found {len(values)}")
    return values


def attr_number(elem, name, where, default=None):
    text = elem.get(name)
    if text is None:
        if default is None:
            raise UrdfError(f"{where}: missing attribute '{name}'")
        return default
    return numbers(text, 1, f"{where[:-1]} {name}>" if where.endswith(">") else f"{where} {name}")[0]


def quaternion_from_rpy(roll, pitch, yaw):
    # Same formula and operation order as urdf::Rotation::setFromRPY (urdfdom), then normalise.
    phi, the, psi = roll / 2.0, pitch / 2.0, yaw / 2.0
    x = math.sin(phi) * math.cos(the) * math.cos(psi) - math.cos(phi) * math.sin(the) * math.sin(psi)
    y = math.cos(phi) * math.sin(the) * math.cos(psi) + math.sin(phi) * math.cos(the) * math.sin(psi)
    z = math.cos(phi) * math.cos(the) * math.sin(psi) - math.sin(phi) * math.sin(the) * math.cos(psi)
    w = math.cos(phi) * math.cos(the) * math.cos(psi) + math.sin(phi) * math.sin(the) * math.sin(psi)
    s = math.sqrt(x * x + y * y + z * z + w * w)
    if s == 0.0:
        return [0.0, 0.0, 0.0, 1.0]
    return [x / s, y / s, z / s, w / s]


def origin(elem, where, kind=""):
    o = elem.find("origin") if elem is not None else None
    if o is None:
        return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]
    xyz = numbers(o.get("xyz", "0 0 0"), 3, f"{where}: <{kind}origin xyz>")
    rpy = numbers(o.get("rpy", "0 0 0"), 3, f"{where}: <{kind}origin rpy>")
    return xyz, quaternion_from_rpy(*rpy)


def symmetric_eigenvalues(m):
    """Eigenvalues of a symmetric 3x3 matrix, ascending (closed form, no numpy)."""
    p1 = m[0][1] ** 2 + m[0][2] ** 2 + m[1][2] ** 2
    q = (m[0][0] + m[1][1] + m[2][2]) / 3.0
    if p1 == 0.0:
        return sorted([m[0][0], m[1][1], m[2][2]])
    p2 = sum((m[i][i] - q) ** 2 for i in range(3)) + 2.0 * p1
    p = math.sqrt(p2 / 6.0)
    b = [[(m[i][j] - (q if i == j else 0.0)) / p for j in range(3)] for i in range(3)]
    det_b = (b[0][0] * (b[1][1] * b[2][2] - b[1][2] * b[2][1]) - b[0][1] * (b[1][0] * b[2][2] - b[1][2] * b[2][0]) +
             b[0][2] * (b[1][0] * b[2][1] - b[1][1] * b[2][0]))
    r = max(-1.0, min(1.0, det_b / 2.0))
    phi = math.acos(r) / 3.0
    e_max = q + 2.0 * p * math.cos(phi)
    e_min = q + 2.0 * p * math.cos(phi + 2.0 * math.pi / 3.0)
    return sorted([e_min, 3.0 * q - e_max - e_min, e_max])


def check_mass_properties(where, mass, inertia, repair=False):
    """Same rule as buildModel (core/src/model_builder.cpp) and tools/urdf_loader.cpp. With
    repair (--inertia-policy nearest-valid), an inertia that only breaks the triangle inequality
    passes with a note: buildModel replaces it by the nearest valid one (InertiaPolicy)."""
    if not mass > 0.0:
        raise UrdfError(f"{where}: invalid mass or inertia: mass {mass!r} kg (must be positive and finite)")
    ixx, ixy, ixz, iyy, iyz, izz = inertia
    e = symmetric_eigenvalues([[ixx, ixy, ixz], [ixy, iyy, iyz], [ixz, iyz, izz]])
    moments = f"principal moments {e[0]:.6g}, {e[1]:.6g}, {e[2]:.6g} kg m^2"
    if not e[0] > 0.0:
        raise UrdfError(f"{where}: invalid mass or inertia: inertia not positive definite ({moments})")
    tol = 1e-12 * e[2]
    if not (e[0] + e[1] >= e[2] - tol):
        if repair:
            print(f"urdf_to_header: note: {where}: inertia violates the triangle inequality ({moments}); "
                  f"buildModel uses the nearest valid one (--inertia-policy nearest-valid)", file=sys.stderr)
            return
        raise UrdfError(f"{where}: invalid mass or inertia: inertia violates the triangle inequality ({moments})")


def parse(path, repair_inertia=False):
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise UrdfError(f"{path}: malformed XML: {e}")
    except OSError as e:
        raise UrdfError(f"{path}: {e.strerror}")
    if root.tag != "robot":
        raise UrdfError(f"{path}: root element is <{root.tag}>, expected <robot>")
    name = root.get("name")
    if not name:
        raise UrdfError(f"{path}: <robot> has no name")

    links, joints = [], []
    for l in root.findall("link"):
        lname = l.get("name")
        if not lname:
            raise UrdfError("a <link> has no name")
        where = f"link '{lname}'"
        rec = {"name": lname, "inertial": None, "box": None}
        inertial = l.find("inertial")
        if inertial is not None:
            mass_elem = inertial.find("mass")
            inertia_elem = inertial.find("inertia")
            if mass_elem is None:
                raise UrdfError(f"{where}: <inertial> without <mass>")
            if inertia_elem is None:
                raise UrdfError(f"{where}: <inertial> without <inertia>")
            frame = origin(inertial, where, "inertial ")
            mass = attr_number(mass_elem, "value", f"{where}: <mass>")
            inertia = [attr_number(inertia_elem, k, f"{where}: <inertia>") for k in
                       ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]
            check_mass_properties(where, mass, inertia, repair_inertia)
            rec["inertial"] = (frame, mass, inertia)
        collision = l.find("collision")
        if collision is not None:
            box = collision.find("geometry/box")
            if box is not None:
                size = numbers(box.get("size"), 3, f"{where}: <collision box size>")
                if min(size) < 0.0:
                    raise UrdfError(f"{where}: <collision box size> '{box.get('size')}': a negative side")
                rec["box"] = (size, origin(collision, where, "collision "))
        links.append(rec)

    for j in root.findall("joint"):
        jname = j.get("name")
        if not jname:
            raise UrdfError("a <joint> has no name")
        where = f"joint '{jname}'"
        jtype = j.get("type")
        if jtype not in KNOWN:
            raise UrdfError(f"{where}: unknown joint type '{jtype}'")
        if jtype not in SUPPORTED:
            raise UrdfError(f"{where}: unsupported joint type '{jtype}' (only revolute, continuous, fixed)")
        parent, child = j.find("parent"), j.find("child")
        if parent is None or parent.get("link") is None:
            raise UrdfError(f"{where}: missing <parent link>")
        if child is None or child.get("link") is None:
            raise UrdfError(f"{where}: missing <child link>")
        axis_elem = j.find("axis")
        axis = numbers(axis_elem.get("xyz"), 3, f"{where}: <axis xyz>") if axis_elem is not None else [1.0, 0.0, 0.0]
        limit = j.find("limit")
        lim = None
        if limit is not None:
            lim = [attr_number(limit, "lower", f"{where}: <limit>", 0.0),
                   attr_number(limit, "upper", f"{where}: <limit>", 0.0),
                   attr_number(limit, "effort", f"{where}: <limit>"),
                   attr_number(limit, "velocity", f"{where}: <limit>")]
        elif jtype == "revolute":
            raise UrdfError(f"{where}: revolute joint without <limit>")
        if jtype != "fixed":
            if math.sqrt(sum(a * a for a in axis)) < 1e-9:
                raise UrdfError(f"{where}: zero joint axis '{axis_elem.get('xyz')}'")
        # The limits' values are checked by check_limits: only torque-controlled joints need
        # usable ones (a locked joint is frozen), which only the description tells.
        joints.append({"name": jname, "type": jtype, "parent": parent.get("link"), "child": child.get("link"),
                       "origin": origin(j, where), "axis": axis, "limit": lim})
    check_tree(links, joints)
    return name, links, joints


MAX_URDF_ELEMENTS = 128  # wbc::kMaxUrdfElements (core/include/wbc/core/model_builder.hpp)


def check_tree(links, joints):
    if len(links) > MAX_URDF_ELEMENTS or len(joints) > MAX_URDF_ELEMENTS:
        raise UrdfError(f"{len(links)} links and {len(joints)} joints: buildModel takes at most {MAX_URDF_ELEMENTS} "
                        f"of each (wbc::kMaxUrdfElements)")
    names = [l["name"] for l in links]
    for n in names:
        if names.count(n) > 1:
            raise UrdfError(f"link '{n}': defined twice")
    joint_names = [j["name"] for j in joints]
    for n in joint_names:
        if joint_names.count(n) > 1:
            raise UrdfError(f"joint '{n}': defined twice")
    parent_of = {}
    for j in joints:
        for end in ("parent", "child"):
            if j[end] not in names:
                raise UrdfError(f"joint '{j['name']}': {end} link '{j[end]}' does not exist")
        if j["child"] in parent_of:
            raise UrdfError(f"link '{j['child']}': kinematic loop, child of joints "
                            f"'{parent_of[j['child']]['name']}' and '{j['name']}'")
        parent_of[j["child"]] = j
    for n in names:
        seen, cur = set(), n
        while cur in parent_of:
            if cur in seen:
                raise UrdfError(f"link '{n}': kinematic loop through joint '{parent_of[cur]['name']}'")
            seen.add(cur)
            cur = parent_of[cur]["parent"]
    roots = [n for n in names if n not in parent_of]
    if len(roots) != 1:
        raise UrdfError(f"the URDF must have exactly one root link, found {roots}")
    movable = {j["child"] for j in joints if j["type"] != "fixed"}
    for l in links:
        if (l["name"] in movable or l["name"] == roots[0]) and l["inertial"] is None:
            raise UrdfError(f"link '{l['name']}': missing <inertial> on a moving link")


def read_description(path):
    """Base link, joint names, locked joint names, frame names and frame definitions of a
    robot-description header (arrays kJointNames, kFrameNames, kLockedJoints, kFrameDefinitions
    and kDescription, as wbc/generated/<robot>_description.hpp has them)."""
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read()
    except OSError as e:
        raise UrdfError(f"robot description {path}: {e.strerror}")
    text = re.sub(r"//[^\n]*", "", text)

    def array(name):
        m = re.search(name + r"\s*\[[^\]]*\]\s*=\s*\{(.*?)\};", text, re.S)
        if m is None:
            raise UrdfError(f"robot description {path}: no {name}[] array found")
        return m.group(1)

    joints = re.findall(r'"([^"]*)"', array("kJointNames"))
    frames = re.findall(r'"([^"]*)"', array("kFrameNames"))
    locked = re.findall(r'\{\s*"([^"]*)"\s*,', array("kLockedJoints")) if "kLockedJoints" in text else []
    base = re.search(r'RobotDescription\s+kDescription\s*\{\s*"([^"]*)"', text)
    if base is None or not joints or not frames:
        raise UrdfError(f"robot description {path}: cannot read kDescription / kJointNames / kFrameNames")
    # The definitions buildModel will see: those kDescription passes ("kFrameDefinitions, N").
    init = re.search(r"RobotDescription\s+kDescription\s*\{(.*?)\};", text, re.S)
    passed = re.search(r"kFrameDefinitions\s*,\s*(\d+)", init.group(1)) if init else None
    definitions = []
    if passed:
        definitions = read_frame_definitions(array("kFrameDefinitions"), path)
        if int(passed.group(1)) != len(definitions):
            raise UrdfError(f"robot description {path}: kDescription passes {passed.group(1)} frame definitions, "
                            f"kFrameDefinitions[] has {len(definitions)}")
    return base.group(1), joints, locked, frames, definitions


def read_frame_definitions(body, path):
    """kFrameDefinitions[] entries {"name", "link", {x, y, z}, {r, p, y}, length, width}, with
    plain decimal numbers (what the generator can check; anything else stops the build)."""
    entry = re.compile(r'\{\s*"([^"]*)"\s*,\s*"([^"]*)"\s*,\s*\{([^{}]*)\}\s*,\s*\{([^{}]*)\}\s*,'
                       r'\s*([^,{}]+?)\s*,\s*([^,{}]+?)\s*\}')
    definitions = []
    for m in entry.finditer(body):
        name, where = m.group(1), f"robot description {os.path.basename(path)}: frame definition '{m.group(1)}'"
        try:
            xyz = [float(v) for v in m.group(3).split(",")]
            rpy = [float(v) for v in m.group(4).split(",")]
            length, width = float(m.group(5)), float(m.group(6))
        except ValueError:
            raise UrdfError(f"{where}: cannot read its numbers (plain decimal numbers only)")
        if len(xyz) != 3 or len(rpy) != 3:
            raise UrdfError(f"{where}: xyz and rpy need 3 numbers each")
        definitions.append({"name": name, "link": m.group(2), "xyz": xyz, "rpy": rpy, "rectangle": (length, width)})
    if entry.sub("", body).strip(" \t\n,"):
        raise UrdfError(f"robot description {path}: cannot read every kFrameDefinitions entry "
                        f'(expected {{"name", "link", {{x, y, z}}, {{r, p, y}}, length, width}})')
    return definitions


def check_frames(robot, link_names, frames, definitions, where, keys=("kFrameNames", "kFrameDefinitions")):
    """Each frame is listed once, and is a URDF link or defined; each definition is listed, not a
    link, defined once, on a URDF link, finite, with a rectangle of two positive sides or none (as
    buildModel). keys: what the messages call the frame list and the definitions."""
    frames_key, definitions_key = keys
    for f in frames:
        if frames.count(f) > 1:
            raise UrdfError(f"{where}: frame '{f}' is listed twice in {frames_key}")
    seen = set()
    for d in definitions:
        n, at = d["name"], f"{where}: frame definition '{d['name']}'"
        if n not in frames:
            raise UrdfError(f"{at} is not listed in {frames_key} (misspelt?)")
        if n in link_names:
            raise UrdfError(f"{at} has the name of a link of robot '{robot}' (ambiguous; rename it)")
        if n in seen:
            raise UrdfError(f"{at} is defined twice")
        seen.add(n)
        if d["link"] not in link_names:
            raise UrdfError(f"{at}: link '{d['link']}' is not a link of robot '{robot}'")
        length, width = d["rectangle"]
        values = d["xyz"] + d["rpy"] + [length, width]
        if not all(math.isfinite(v) for v in values) or length < 0.0 or width < 0.0 or (length > 0.0) != (width > 0.0):
            raise UrdfError(f"{at}: a non-finite number, or a rectangle {length!r} x {width!r} m that is not two "
                            f"positive sides (or 0 x 0 for none)")
    for f in frames:
        if f not in link_names and f not in seen:
            raise UrdfError(f"{where}: frame '{f}' is neither a link of robot '{robot}' nor in {definitions_key}")


NAME_CAPACITY = 48  # wbc::Name::kCapacity (core/include/wbc/core/model.hpp)


def check_limits(joints, names=None):
    """A torque-controlled joint (one of `names`; every movable joint if None) needs a <limit>
    with effort > 0 and velocity > 0, and lower <= upper if revolute, as buildModel checks."""
    for j in joints:
        if j["type"] == "fixed" or (names is not None and j["name"] not in names):
            continue
        where, lim = f"joint '{j['name']}'", j["limit"]
        if lim is None:
            raise UrdfError(f"{where}: {j['type']} joint without <limit> (effort and velocity are required for a "
                            f"torque-controlled joint; a locked one needs none)")
        if j["type"] == "revolute" and lim[0] > lim[1]:
            raise UrdfError(f"{where}: <limit> lower {lim[0]!r} > upper {lim[1]!r}")
        if not (lim[2] > 0.0 and lim[3] > 0.0):
            raise UrdfError(f"{where}: <limit> effort {lim[2]!r} and velocity {lim[3]!r} must be positive")


def check_description(robot, links, joints, description, path):
    """The URDF must be the robot the description names (what buildModel checks at start-up,
    checked here at build time so that a different robot stops the build)."""
    base, names, locked, frames, definitions = description
    where = f"robot {'configuration' if path.endswith('.toml') else 'description'} {os.path.basename(path)}"
    link_names = {l["name"] for l in links}
    by_name = {j["name"]: j for j in joints}
    parent_of = {j["child"]: j for j in joints}
    if base not in link_names:
        raise UrdfError(f"{where}: base link '{base}' is not a link of robot '{robot}'")
    if base in parent_of:
        raise UrdfError(f"{where}: base link '{base}' is the child of joint '{parent_of[base]['name']}'")
    for kind, group in (("joint", names), ("locked joint", locked)):
        for n in group:
            j = by_name.get(n)
            if j is None or j["type"] == "fixed":
                raise UrdfError(f"{where}: {kind} '{n}' is not a movable joint of robot '{robot}' "
                                f"(a different robot?)")
    movable = [j["name"] for j in joints if j["type"] != "fixed"]
    extra = [n for n in movable if n not in names and n not in locked]
    if extra or len(movable) != len(names) + len(locked):
        raise UrdfError(f"{where}: robot '{robot}' has {len(movable)} movable joints, the description "
                        f"{len(names)} + {len(locked)} locked; not in the description: {extra}")
    # The names the Model stores must fit a Name (47 characters), as buildModel checks.
    stored = [("robot", robot), ("link", base)] + [("frame", f) for f in frames]
    for n in names:
        stored += [("joint", n), ("link", by_name[n]["child"])]
    for kind, n in stored:
        if len(n) > NAME_CAPACITY - 1:
            raise UrdfError(f"{kind} '{n}': name longer than {NAME_CAPACITY - 1} characters (the Model stores it in "
                            f"a wbc::Name); only the names of the robot, its base, torque-controlled joints and the "
                            f"links they move, and frames are limited")
    check_limits(joints, set(names))  # a torque-controlled joint needs its limits; a locked one is frozen
    keys = ("frames", "[[frame_definitions]]") if path.endswith(".toml") else ("kFrameNames", "kFrameDefinitions")
    check_frames(robot, link_names, frames, definitions, where, keys)
    # Parents first: the nearest description joint above each one must come earlier.
    order = {n: i for i, n in enumerate(names)}
    for n in names:
        link = by_name[n]["parent"]
        while link in parent_of and parent_of[link]["name"] not in order:
            link = parent_of[link]["parent"]
        if link in parent_of and order[parent_of[link]["name"]] > order[n]:
            raise UrdfError(f"{where}: joint '{n}' is listed before its parent joint '{parent_of[link]['name']}'")


def num(x):
    r = repr(float(x))
    return r if ("." in r or "e" in r or "inf" in r or "nan" in r) else r + ".0"


def arr(values):
    return "{" + ", ".join(num(v) for v in values) + "}"


def cstr(s):
    if not re.fullmatch(r"[A-Za-z0-9_.\-/ ]*", s):
        raise UrdfError(f"name '{s}' has characters the generator does not emit")
    return '"' + s + '"'


def emit(robot, links, joints, namespace, source, inertia_policy="kReject"):
    ident = "".join(p.capitalize() for p in re.split(r"[_\-]", namespace))
    out = ["#pragma once",
           f"// Generated from {source} by tools/urdf_to_header.py. Do not edit.",
           '#include "wbc/core/model_builder.hpp"',
           '#include "wbc/core/urdf_records.hpp"', "",
           "namespace wbc::generated {", "",
           f"inline constexpr UrdfLinkRecord k{ident}Links[] = {{"]
    for l in links:
        if l["inertial"]:
            (xyz, quat), mass, i = l["inertial"]
            inertial = f"true, {{{arr(xyz)}, {arr(quat)}}}, {num(mass)}, {', '.join(num(v) for v in i)}"
        else:
            inertial = "false, {}, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0"
        if l["box"]:
            size, (bxyz, bquat) = l["box"]
            box = f"true, {arr(size)}, {{{arr(bxyz)}, {arr(bquat)}}}"
        else:
            box = "false, {0.0, 0.0, 0.0}, {}"
        out.append(f"    {{{cstr(l['name'])}, {inertial}, {box}}},")
    out += ["};", "", f"inline constexpr UrdfJointRecord k{ident}Joints[] = {{"]
    for j in joints:
        xyz, quat = j["origin"]
        lim = j["limit"]
        limit = f"true, {', '.join(num(v) for v in lim)}" if lim else "false, 0.0, 0.0, 0.0, 0.0"
        out.append(f"    {{{cstr(j['name'])}, UrdfJointType::{SUPPORTED[j['type']]}, {cstr(j['parent'])}, "
                   f"{cstr(j['child'])}, {{{arr(xyz)}, {arr(quat)}}}, {arr(j['axis'])}, {limit}}},")
    movable = sum(1 for j in joints if j["type"] != "fixed")
    out += ["};", "",
            f"inline constexpr UrdfView k{ident}Urdf{{{cstr(robot)}, k{ident}Links, {len(links)}, "
            f"k{ident}Joints, {len(joints)}}};",
            f"inline constexpr int k{ident}MovableJointCount = {movable};",
            f"/// buildModel's option for this URDF (urdf_to_header.py --inertia-policy).",
            f"inline constexpr InertiaPolicy k{ident}InertiaPolicy = InertiaPolicy::{inertia_policy};", "",
            "}  // namespace wbc::generated", ""]
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("urdf")
    ap.add_argument("--output", required=True)
    ap.add_argument("--namespace", required=True, help="identifier stem, e.g. toro_like")
    ap.add_argument("--description", help="robot-description header the URDF must match, "
                                          "e.g. wbc/generated/toro_like_description.hpp")
    ap.add_argument("--config", help="robot configuration (TOML, tools/robot_config.py) the URDF must match, "
                                     "instead of --description; writes its description header to "
                                     "--description-output")
    ap.add_argument("--description-output", help="with --config: where to write the robot-description header")
    ap.add_argument("--inertia-policy", choices=("reject", "nearest-valid"), default="reject",
                    help="an inertia that breaks the triangle inequality: stop the build (default), or "
                         "accept it with a note and let buildModel use the nearest valid one")
    args = ap.parse_args()
    if not re.fullmatch(r"[A-Za-z][A-Za-z0-9]*([_-][A-Za-z0-9]+)*", args.namespace):
        ap.error(f"--namespace '{args.namespace}': must be an identifier stem (letters, digits, '_' or '-' "
                 f"between them, starting with a letter), e.g. toro_like")
    if args.config and args.description:
        ap.error("--config and --description: give one")
    if bool(args.config) != bool(args.description_output):
        ap.error("--config and --description-output go together")
    outputs = []
    try:
        repair = args.inertia_policy == "nearest-valid"
        robot, links, joints = parse(args.urdf, repair)
        if args.config:
            config = robot_config.read_config(args.config)
            description = (config["base_link"], config["joints"], [n for n, _ in config["locked"]], config["frames"],
                           config["definitions"])
            check_description(robot, links, joints, description, args.config)
            outputs.append((args.description_output, robot_config.emit_description(
                config, args.namespace, os.path.basename(args.config), num, cstr)))
        elif args.description:
            check_description(robot, links, joints, read_description(args.description), args.description)
        else:
            check_limits(joints)  # without a description every movable joint counts as torque-controlled
        outputs.append((args.output, emit(robot, links, joints, args.namespace, os.path.basename(args.urdf),
                                          "kNearestValid" if repair else "kReject")))
    except (UrdfError, robot_config.RobotConfigError) as e:
        print(f"urdf_to_header: error: {e}", file=sys.stderr)
        return 1
    for path, text in outputs:
        if not write_atomically(path, text):
            return 3
    return 0


def write_atomically(path, text):
    """Writes through a temporary file and a rename, so the file is never half-written."""
    tmp = None
    try:
        out_dir = os.path.dirname(os.path.abspath(path))
        os.makedirs(out_dir, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=out_dir, prefix=".urdf_to_header.", suffix=".tmp")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except OSError as e:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)
        print(f"urdf_to_header: error: cannot write {path}: {e.strerror or e}", file=sys.stderr)
        return False
    return True


if __name__ == "__main__":
    sys.exit(main())
