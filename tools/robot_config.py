"""The robot configuration file: what the controller needs to know about a robot besides its
URDF, as data (TOML), from which urdf_to_header.py --config generates the robot-description
header (wbc::RobotDescription, core/include/wbc/core/robot_description.hpp).

    base_link = "pelvis"
    joints = ["l_hip_yaw", ...]        # torque-controlled joints, controller (and bus) order
    frames = ["l_sole", "imu", ...]    # operational frames: URDF links or frame_definitions
    locked_joints = [{ name = "neck_yaw", position_rad = 0.0 }]      # optional
    [[frame_definitions]]                                             # optional, repeated
    name = "l_contact"                 # a frame that is not a URDF link
    link = "l_foot"                    # the link it is attached to
    xyz_m = [0.02, 0.0, -0.1]          # its origin in the link frame (default 0 0 0)
    rpy_rad = [0.0, 0.0, 0.0]          # URDF roll-pitch-yaw (default 0 0 0)
    rectangle_m = [0.22, 0.12]         # contact rectangle, length x width (default: none)
    [[buses]]                                                         # optional, repeated
    joints = ["l_hip_yaw", ...]        # the CAN bus's nodes 1..n (1 to 8), in order; with buses,
                                       # every joint is on exactly one bus (at most 8 buses)

Unknown keys and wrong types are errors (a misspelt key is never ignored); the names are then
checked against the URDF by urdf_to_header.check_description, as buildModel checks them.
"""
import math
import re

try:
    import tomllib
except ImportError:  # Python < 3.11
    tomllib = None


class RobotConfigError(Exception):
    pass


TOP_KEYS = {"base_link", "joints", "frames", "locked_joints", "frame_definitions", "buses"}
BUS_KEYS = {"joints"}
MAX_BUSES, MAX_NODES_PER_BUS = 8, 8  # wbc::drivers::proto::kMaxBuses, kMaxNodesPerBus
LOCKED_KEYS = {"name", "position_rad"}
DEFINITION_KEYS = {"name", "link", "xyz_m", "rpy_rad", "rectangle_m"}


def _number(value, where):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise RobotConfigError(f"{where}: {value!r} is not a finite number")
    return float(value)


def _numbers(value, count, where):
    if not isinstance(value, list) or len(value) != count:
        raise RobotConfigError(f"{where}: expected a list of {count} numbers, found {value!r}")
    return [_number(v, f"{where}[{k}]") for k, v in enumerate(value)]


def _string(value, where):
    if not isinstance(value, str) or not value:
        raise RobotConfigError(f"{where}: expected a non-empty string, found {value!r}")
    return value


def _strings(value, where):
    if not isinstance(value, list) or not value:
        raise RobotConfigError(f"{where}: expected a non-empty list of strings, found {value!r}")
    names = [_string(v, f"{where}[{k}]") for k, v in enumerate(value)]
    for n in names:
        if names.count(n) > 1:
            raise RobotConfigError(f"{where}: '{n}' is listed twice")
    return names


def _table(value, keys, required, where):
    if not isinstance(value, dict):
        raise RobotConfigError(f"{where}: expected a table, found {value!r}")
    unknown = sorted(set(value) - keys)
    if unknown:
        raise RobotConfigError(f"{where}: unknown key{'s' if len(unknown) > 1 else ''} {unknown} "
                               f"(known: {sorted(keys)})")
    missing = [k for k in required if k not in value]
    if missing:
        raise RobotConfigError(f"{where}: missing {missing}")
    return value


def read_config(path):
    """The configuration as a dict: base_link, joints, frames, locked (list of (name, angle)),
    definitions (dicts as urdf_to_header.check_frames takes them)."""
    if tomllib is None:
        raise RobotConfigError(f"{path}: reading a robot configuration needs Python 3.11 or later (tomllib)")
    try:
        with open(path, "rb") as f:
            data = tomllib.load(f)
    except OSError as e:
        raise RobotConfigError(f"{path}: {e.strerror}")
    except tomllib.TOMLDecodeError as e:
        raise RobotConfigError(f"{path}: not valid TOML: {e}")
    where = f"robot configuration {path}"
    _table(data, TOP_KEYS, ["base_link", "joints", "frames"], where)
    config = {"base_link": _string(data["base_link"], f"{where}: base_link"),
              "joints": _strings(data["joints"], f"{where}: joints"),
              "frames": _strings(data["frames"], f"{where}: frames"), "locked": [], "definitions": []}
    locked = data.get("locked_joints", [])
    if not isinstance(locked, list):
        raise RobotConfigError(f"{where}: locked_joints: expected a list of tables")
    for k, entry in enumerate(locked):
        at = f"{where}: locked_joints[{k}]"
        _table(entry, LOCKED_KEYS, ["name"], at)
        config["locked"].append((_string(entry["name"], f"{at}.name"),
                                 _number(entry.get("position_rad", 0.0), f"{at}.position_rad")))
    definitions = data.get("frame_definitions", [])
    if not isinstance(definitions, list):
        raise RobotConfigError(f"{where}: frame_definitions: expected an array of tables ([[frame_definitions]])")
    for k, entry in enumerate(definitions):
        at = f"{where}: frame_definitions[{k}]"
        _table(entry, DEFINITION_KEYS, ["name", "link"], at)
        rectangle = entry.get("rectangle_m", [0.0, 0.0])
        config["definitions"].append({
            "name": _string(entry["name"], f"{at}.name"), "link": _string(entry["link"], f"{at}.link"),
            "xyz": _numbers(entry.get("xyz_m", [0.0, 0.0, 0.0]), 3, f"{at}.xyz_m"),
            "rpy": _numbers(entry.get("rpy_rad", [0.0, 0.0, 0.0]), 3, f"{at}.rpy_rad"),
            "rectangle": tuple(_numbers(rectangle, 2, f"{at}.rectangle_m"))})
    config["buses"] = _buses(data.get("buses", []), config["joints"], where)
    names = [n for n, _ in config["locked"]]
    for n in names:
        if names.count(n) > 1 or n in config["joints"]:
            raise RobotConfigError(f"{where}: locked joint '{n}' is listed twice, or also in joints")
    return config


def _buses(buses, joints, where):
    """[[buses]]: lists of joint names, node 1 first; every joint on exactly one bus."""
    if not isinstance(buses, list):
        raise RobotConfigError(f"{where}: buses: expected an array of tables ([[buses]])")
    if len(buses) > MAX_BUSES:
        raise RobotConfigError(f"{where}: buses: {len(buses)} buses, at most {MAX_BUSES}")
    layout, seen = [], {}
    for b, entry in enumerate(buses):
        at = f"{where}: buses[{b}]"
        _table(entry, BUS_KEYS, ["joints"], at)
        nodes = _strings(entry["joints"], f"{at}.joints")
        if len(nodes) > MAX_NODES_PER_BUS:
            raise RobotConfigError(f"{at}.joints: {len(nodes)} nodes, at most {MAX_NODES_PER_BUS} on a bus")
        for n in nodes:
            if n not in joints:
                raise RobotConfigError(f"{at}.joints: '{n}' is not one of the torque-controlled joints")
            if n in seen:
                raise RobotConfigError(f"{at}.joints: '{n}' is on bus {seen[n]} already")
            seen[n] = b
        layout.append([joints.index(n) for n in nodes])
    missing = [j for j in joints if j not in seen]
    if buses and missing:
        raise RobotConfigError(f"{where}: buses: joints on no bus: {missing}")
    return layout


def frame_constant(name):
    """kFrame<CamelCase>: 'l_sole' -> kFrameLSole."""
    return "kFrame" + "".join(p[:1].upper() + p[1:] for p in re.split(r"[_.\-/ ]+", name) if p)


def emit_description(config, namespace, source, num, cstr):
    """The robot-description header: sizes, names, frame indices, locked joints, frame
    definitions and kDescription, in namespace wbc::<namespace> (num, cstr: the URDF
    generator's number and string writers)."""
    ns = namespace.replace("-", "_")
    joints, frames, locked, definitions = config["joints"], config["frames"], config["locked"], config["definitions"]
    constants = [frame_constant(f) for f in frames]
    for c in constants:
        if c in ("kFrameNames", "kFrameDefinitions"):
            raise RobotConfigError(f"frames: '{frames[constants.index(c)]}' gives the constant {c}, which the "
                                   f"header uses for an array (rename the frame)")
        if constants.count(c) > 1 or not re.fullmatch(r"kFrame[A-Za-z0-9_]+", c):
            raise RobotConfigError(f"frames: {[f for f, k in zip(frames, constants) if k == c]} give one constant "
                                   f"name '{c}' (rename a frame)")
    out = ["#pragma once",
           f"// Generated from {source} by tools/urdf_to_header.py --config. Do not edit.",
           '#include "wbc/core/robot_description.hpp"', "",
           f"namespace wbc::{ns} {{", "",
           f"inline constexpr int kNumJoints = {len(joints)};",
           f"inline constexpr int kNumFrames = {len(frames)};",
           "/// Torque-controlled joints in controller (and bus) order.",
           "inline constexpr const char* kJointNames[kNumJoints] = {" + ", ".join(cstr(j) for j in joints) + "};",
           "inline constexpr const char* kFrameNames[kNumFrames] = {" + ", ".join(cstr(f) for f in frames) + "};",
           "/// Frame indices (Model::frames, Data::X_world_frame).",
           *[f"inline constexpr int {c} = {k};" for k, c in enumerate(constants)]]
    locked_ref, definitions_ref = "nullptr, 0", "nullptr, 0"
    if locked:
        out.append("inline constexpr LockedJoint kLockedJoints[] = {" +
                   ", ".join(f"{{{cstr(n)}, {num(a)}}}" for n, a in locked) + "};")
        locked_ref = f"kLockedJoints, {len(locked)}"
    if definitions:
        out.append("inline constexpr FrameDefinition kFrameDefinitions[] = {")
        for d in definitions:
            xyz, rpy, (length, width) = d["xyz"], d["rpy"], d["rectangle"]
            out.append(f"    {{{cstr(d['name'])}, {cstr(d['link'])}, {{{', '.join(num(v) for v in xyz)}}}, "
                       f"{{{', '.join(num(v) for v in rpy)}}}, {num(length)}, {num(width)}}},")
        out.append("};")
        definitions_ref = f"kFrameDefinitions, {len(definitions)}"
    buses = config["buses"]
    out.append(f"/// CAN buses ([[buses]]): node i + 1 of bus b is joint kBusJointOfNode[kBusNodeCounts[0] + ... + "
               f"kBusNodeCounts[b - 1] + i] (wbc::drivers::driverConfigFromBuses).")
    out.append(f"inline constexpr int kNumBuses = {len(buses)};")
    if buses:
        out.append("inline constexpr int kBusNodeCounts[kNumBuses] = {" + ", ".join(str(len(b)) for b in buses) + "};")
        out.append("inline constexpr int kBusJointOfNode[kNumJoints] = {" +
                   ", ".join(str(j) for b in buses for j in b) + "};")
    out += [f"inline constexpr RobotDescription kDescription{{{cstr(config['base_link'])}, kJointNames, kNumJoints, "
            f"kFrameNames, kNumFrames, {locked_ref}, {definitions_ref}}};", "",
            f"}}  // namespace wbc::{ns}", ""]
    return "\n".join(out)
