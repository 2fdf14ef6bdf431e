#!/usr/bin/env python3
# Writes the seed inputs of each fuzz target into fuzz/corpus/<target>/seed-*: valid frames of
# every kind (built by the independent reference tests/drivers/golden_frames.py) in the record
# format of fuzz/targets/fuzz_input.hpp: flags, id (2 bytes), length, payload.
#   python3 fuzz/make_seeds.py     (scripts/fuzz-run.sh --merge then grows the corpus)
import os, struct, sys
here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "tests", "drivers"))
import golden_frames as g  # noqa: E402

FD, BRS, ERR = 0x01, 0x02, 0x10
def record(flags, can_id, payload):
    return bytes([flags, can_id & 0xFF, (can_id >> 8) & 0x07, len(payload)]) + payload

def write(target, name, data):
    d = os.path.join(here, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "seed-" + name), "wb") as f:
        f.write(data)

states = [g.state(1, 4, 200, 0x29, 1, False, 41, 0, 1.234567, -2.5, 45.67),
          g.state(3, 6, 0, 0xFF, 2, True, -5, 0x20, -3.0, 0.001, -0.01),
          g.state(0, 1, 7, 7, 0, False, 30, 0, 0.0, 0.0, 0.0)]
for i, (cid, p) in enumerate(states):
    write("state_decoder", f"valid{i}", record(FD | BRS, cid, p))
write("state_decoder", "classic", record(0, 0x214, states[0][1][:8]))
slots = [(1, False, 12.34, 1.5), (2, True, 0.0, 3.0), (0, False, 0.0, 0.0), (1, False, -100.0, 0.25),
         (1, False, 327.67, 655.35), (1, False, -327.68, 0.0), (1, False, 0.01, 0.01)]
cmd = g.command(2, 0x2A, slots)
write("command_decoder", "valid7", record(FD | BRS, *cmd))
write("command_decoder", "valid1", record(FD, *g.command(0, 0, slots[:1])))
write("command_decoder", "valid8", record(FD | BRS, *g.command(7, 255, slots + [(2, True, 0.0, 9.0)])))
for cls, ctrl in [(0x40, 0), (0x100, 0), (0x04, 0x20), (0x04, 0x40), (0x204, 0x10)]:
    payload = bytes([0, ctrl, 0, 0, 0, 0, 130, 12])
    write("error_frame", f"class{cls:x}-{ctrl:x}", record(ERR, cls & 0x7FF, payload) + bytes([cls >> 11]))
# engine stream: op byte (bits 0-1 bus, bits 2-3 kind), then the record or fields it needs
stream = b""
for cycle in range(6):
    stream += bytes([(2 << 2) | 0, 5])                      # a cycle (finishRead + write)
    for bus, n in [(0, 6), (1, 6), (2, 7), (3, 6)]:
        for node in range(1, n + 1):
            cid, p = g.state(bus, node, cycle, cycle, 1, False, 30, 0, 0.1 * node, 0.0, 0.0)
            stream += bytes([bus]) + record(FD | BRS, cid, p)   # kind 0: a raw frame
stream += bytes([0]) + record(ERR, 0x04, bytes([0, 0x20, 0, 0, 0, 0, 0, 0]))  # error passive on bus 0
stream += bytes([1]) + record(ERR, 0x40, bytes(8))                            # bus-off on bus 1
stream += bytes([(2 << 2) | 1, 0]) * 8
write("engine_stream", "cycles", stream)
write("engine_stream", "synthetic", bytes([(3 << 2) | 2, 1, 0, 1, 5, (2 << 2) | 2, 0, (3 << 2) | 2, 2, 1, 1, 5]))
bus1 = [s for s in slots[:6]]
for i, counter in enumerate([0, 1, 1, 3, 2]):
    write("emulator_bus", f"cmd{i}", record(FD | BRS, *g.command(1, counter, bus1)) + bytes([5]))
write("emulator_bus", "sequence", b"".join(record(FD | BRS, *g.command(1, c, bus1)) + bytes([c]) for c in range(10)))
write("sensor_decoder", "imu", record(FD | BRS, *g.imu(3, 1, 0x11, 0x2A, (0.1, -0.2, 0.3), (1.5, -0.25, 0.00123), (0.5, -1.25, 9.81))))
write("sensor_decoder", "imu_identity", record(FD | BRS, *g.imu(3, 1, 0, 0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 9.81))))
write("sensor_decoder", "ft", record(FD | BRS, *g.ft(0, 1, 0xFE, 0x07, (-12.3456, 7.5, 375.25, 1.2345, -0.5, 0.0123), fault=True, code=3)))
write("sensor_decoder", "ft_right", record(FD | BRS, *g.ft(1, 1, 3, 4, (0.0, 0.0, 400.0, 0.0, 0.0, 0.0))))
print("seeds written under", os.path.join(here, "corpus"))
