#!/usr/bin/env python3
"""Generates the board build's model header from a URDF.

The board has no file system and no XML parser, so the URDF is compiled in: this script
writes the URDF's numbers as constexpr wbc::UrdfLinkRecord / UrdfJointRecord tables
(core/include/wbc/core/urdf_records.hpp); wbc::buildModel() turns them into a Model at start-up,
exactly as it does for the records tools/urdf_loader reads with urdfdom on the host.
Numbers are written with repr() (shortest round-trip), and rpy is turned into a quaternion
with urdfdom's formula and operation order, so both paths give bit-identical Models.

A malformed or unsupported URDF stops the build with a message naming the element.

  urdf_to_header.py MODEL.urdf --output HEADER.hpp --namespace NAME
"""
import argparse
import math
import re
import sys
import xml.etree.ElementTree as ET

SUPPORTED = {"revolute": "kRevolute", "continuous": "kContinuous", "fixed": "kFixed"}
KNOWN = {"revolute", "continuous", "prismatic", "fixed", "floating", "planar"}


class UrdfError(Exception):
    pass


def numbers(text, count, where):
    try:
        values = [float(v) for v in text.split()]
    except (ValueError, AttributeError):
        raise UrdfError(f"{where}: cannot read numbers from '{text}'")
    if len(values) != count:
        raise UrdfError(f"{where}: expected {count} numbers, got '{text}'")
    if not all(math.isfinite(v) for v in values):
        raise UrdfError(f"{where}: non-finite number in '{text}'")
    return values


def attr_number(elem, name, where, default=None):
    text = elem.get(name)
    if text is None:
        if default is None:
            raise UrdfError(f"{where}: missing attribute '{name}'")
        return default
    return numbers(text, 1, f"{where} attribute '{name}'")[0]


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


def origin(elem, where):
    o = elem.find("origin") if elem is not None else None
    if o is None:
        return [0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]
    xyz = numbers(o.get("xyz", "0 0 0"), 3, f"{where} <origin xyz>")
    rpy = numbers(o.get("rpy", "0 0 0"), 3, f"{where} <origin rpy>")
    return xyz, quaternion_from_rpy(*rpy)


def parse(path):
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
            mass = attr_number(mass_elem, "value", f"{where} <mass>")
            inertia = [attr_number(inertia_elem, k, f"{where} <inertia>") for k in
                       ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]
            rec["inertial"] = (origin(inertial, where), mass, inertia)
        collision = l.find("collision")
        if collision is not None:
            box = collision.find("geometry/box")
            if box is not None:
                rec["box"] = numbers(box.get("size"), 3, f"{where} <box size>")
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
        axis = numbers(axis_elem.get("xyz"), 3, f"{where} <axis>") if axis_elem is not None else [1.0, 0.0, 0.0]
        limit = j.find("limit")
        lim = None
        if limit is not None:
            lim = [attr_number(limit, "lower", f"{where} <limit>", 0.0),
                   attr_number(limit, "upper", f"{where} <limit>", 0.0),
                   attr_number(limit, "effort", f"{where} <limit>"),
                   attr_number(limit, "velocity", f"{where} <limit>")]
        elif jtype == "revolute":
            raise UrdfError(f"{where}: revolute joint without <limit>")
        joints.append({"name": jname, "type": jtype, "parent": parent.get("link"), "child": child.get("link"),
                       "origin": origin(j, where), "axis": axis, "limit": lim})
    check_tree(links, joints)
    return name, links, joints


def check_tree(links, joints):
    names = [l["name"] for l in links]
    for n in names:
        if names.count(n) > 1:
            raise UrdfError(f"link '{n}': defined twice")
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


def num(x):
    r = repr(float(x))
    return r if ("." in r or "e" in r or "inf" in r or "nan" in r) else r + ".0"


def arr(values):
    return "{" + ", ".join(num(v) for v in values) + "}"


def cstr(s):
    if not re.fullmatch(r"[A-Za-z0-9_.\-/ ]*", s):
        raise UrdfError(f"name '{s}' has characters the generator does not emit")
    return '"' + s + '"'


def emit(robot, links, joints, namespace, source):
    ident = "".join(p.capitalize() for p in re.split(r"[_\-]", namespace))
    out = ["#pragma once",
           f"// Generated from {source} by tools/urdf_to_header.py. Do not edit.",
           '#include "wbc/core/urdf_records.hpp"', "",
           "namespace wbc::generated {", "",
           f"inline constexpr UrdfLinkRecord k{ident}Links[] = {{"]
    for l in links:
        if l["inertial"]:
            (xyz, quat), mass, i = l["inertial"]
            inertial = f"true, {{{arr(xyz)}, {arr(quat)}}}, {num(mass)}, {', '.join(num(v) for v in i)}"
        else:
            inertial = "false, {}, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0"
        box = f"true, {arr(l['box'])}" if l["box"] else "false, {0.0, 0.0, 0.0}"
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
            f"inline constexpr int k{ident}MovableJointCount = {movable};", "",
            "}  // namespace wbc::generated", ""]
    return "\n".join(out)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("urdf")
    ap.add_argument("--output", required=True)
    ap.add_argument("--namespace", required=True, help="identifier stem, e.g. toro_like")
    args = ap.parse_args()
    try:
        robot, links, joints = parse(args.urdf)
        text = emit(robot, links, joints, args.namespace, args.urdf.split("/")[-1])
    except UrdfError as e:
        print(f"urdf_to_header: error: {e}", file=sys.stderr)
        return 1
    import os
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    with open(args.output, "w") as f:
        f.write(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
