#!/usr/bin/env python3
# Independent reference of docs/can-protocol.md (bitwise CRCs, struct packing): prints the golden
# frames that test_joint_protocol.cpp checks the C++ codec against.  python3 golden_frames.py
import struct
def crc16(data, crc=0xFFFF):
    for b in data:
        crc ^= b << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) & 0xFFFF if crc & 0x8000 else (crc << 1) & 0xFFFF
    return crc
def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ 0x82F63B78 if crc & 1 else crc >> 1
    return crc ^ 0xFFFFFFFF
assert crc16(b"123456789") == 0x29B1
assert crc32c(b"123456789") == 0xE3069283
def did(can_id): return struct.pack("<H", (1 << 12) | can_id)
def q(x, s): return int(round(x * s))
def command(bus, counter, slots):
    cid = 0x100 + bus
    p = bytearray(48)
    p[0] = counter; p[1] = len(slots)
    for i, (mode, clear, tau, damp) in enumerate(slots):
        o = 4 + 5 * i
        p[o] = mode | (0x80 if clear else 0)
        struct.pack_into("<hH", p, o + 1, q(tau, 100), q(damp, 100))
    struct.pack_into("<I", p, 44, crc32c(did(cid) + bytes(p[:44])))
    return cid, bytes(p)
def state(bus, node, counter, echo, mode, fault, temp, code, pos, vel, tau):
    cid = 0x200 | bus << 4 | node
    p = bytearray(16)
    p[0] = cid & 0x7F; p[1] = counter; p[2] = echo; p[3] = mode | (4 if fault else 0)
    struct.pack_into("<bB", p, 4, temp, code)
    struct.pack_into("<ihh", p, 6, q(pos, 1e6), q(vel, 1e3), q(tau, 100))
    struct.pack_into("<H", p, 14, crc16(did(cid) + bytes(p[:14])))
    return cid, bytes(p)
def i24(x): return int(x).to_bytes(3, "little", signed=True)
def sensor_head(cid, counter, echo, kind, fault, saturated, code):
    return bytes([cid & 0x7F, counter, echo, kind | (4 if fault else 0) | (8 if saturated else 0) | code << 4])
def imu(bus, node, counter, echo, qxyz, gyro, acc, fault=False, code=0):
    # qxyz: the vector part of the unit quaternion with w >= 0
    cid = 0x280 | bus << 4 | node
    p = bytearray(sensor_head(cid, counter, echo, 1, fault, False, code))
    for v in qxyz: p += i24(q(v, 2 ** 23))
    for v in gyro: p += i24(q(v, 1e5))
    for v in acc: p += struct.pack("<h", q(v, 400))
    p += struct.pack("<I", crc32c(did(cid) + bytes(p)))
    return cid, bytes(p)
def ft(bus, node, counter, echo, wrench, fault=False, code=0):
    cid = 0x280 | bus << 4 | node
    p = bytearray(sensor_head(cid, counter, echo, 2, fault, False, code))
    for i, v in enumerate(wrench): p += struct.pack("<i", q(v, 1e3 if i < 3 else 1e4))
    p += struct.pack("<I", crc32c(did(cid) + bytes(p)))
    return cid, bytes(p)
def show(name, cid, p):
    print(f"// {name}: id 0x{cid:03X}, {len(p)} bytes")
    print("{" + ", ".join(f"0x{b:02X}" for b in p) + "}")
if __name__ == "__main__":
    show("command", *command(2, 0x2A, [(1, False, 12.34, 1.5), (2, True, 0.0, 3.0), (0, False, 0.0, 0.0),
                                       (1, False, -100.0, 0.25), (1, False, 327.67, 655.35), (1, False, -327.68, 0.0),
                                       (1, False, 0.01, 0.01)]))
    show("state ok", *state(1, 4, 200, 0x29, 1, False, 41, 0, 1.234567, -2.5, 45.67))
    show("state latched", *state(3, 6, 0, 0xFF, 2, True, -5, 0x20, -3.0, 0.001, -0.01))
    show("imu", *imu(3, 1, 0x11, 0x2A, (0.1, -0.2, 0.3), (1.5, -0.25, 0.00123), (0.5, -1.25, 9.81)))
    show("ft", *ft(0, 1, 0xFE, 0x07, (-12.3456, 7.5, 375.25, 1.2345, -0.5, 0.0123), fault=True, code=3))
