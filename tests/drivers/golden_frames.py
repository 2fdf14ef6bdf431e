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
def show(name, cid, p):
    print(f"// {name}: id 0x{cid:03X}, {len(p)} bytes")
    print("{" + ", ".join(f"0x{b:02X}" for b in p) + "}")
if __name__ == "__main__":
    show("command", *command(2, 0x2A, [(1, False, 12.34, 1.5), (2, True, 0.0, 3.0), (0, False, 0.0, 0.0),
                                       (1, False, -100.0, 0.25), (1, False, 327.67, 655.35), (1, False, -327.68, 0.0),
                                       (1, False, 0.01, 0.01)]))
    show("state ok", *state(1, 4, 200, 0x29, 1, False, 41, 0, 1.234567, -2.5, 45.67))
    show("state latched", *state(3, 6, 0, 0xFF, 2, True, -5, 0x20, -3.0, 0.001, -0.01))
