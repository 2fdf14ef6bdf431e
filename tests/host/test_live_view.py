#!/usr/bin/env python3
"""GIVEN an X server (Xvfb) WHEN `wbc_sim --visualize --scenario stand --duration 1` runs in it
THEN it exits 0, writes its logs and replay.html, and a screenshot of the screen taken while it
runs shows the robot: Simbody's visualizer window with the links' orange boxes in it (pixels of
the links' colour, counted), not a blank or a window without the robot. Also: without $DISPLAY
the flag is refused with exit 2 and a message that names the display.

Usage: test_live_view.py WBC_SIM SCREENSHOT_PNG    (exit 0 pass, 1 fail; standard library only)
Needs Xvfb (package xvfb) and xwd (package x11-apps): missing, the test FAILS and says so.
"""
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time
import zlib

MIN_ROBOT_PIXELS = 3000  # the robot fills ~ 2-5 % of a 1024 x 768 screen


def read_xwd(blob):
    """(width, height, rgb bytes) of an XWD dump of a TrueColor screen (xwd -root) with 8-bit channels."""
    h = struct.unpack(">25I", blob[:100])
    header_size, version, width, height = h[0], h[1], h[4], h[5]
    byte_order, bpp, bytes_per_line, ncolors = h[7], h[11], h[12], h[19]
    masks = h[14], h[15], h[16]
    n = bpp // 8
    shifts = [(m & -m).bit_length() - 1 for m in masks]
    if version != 7 or bpp not in (24, 32) or any(m >> s != 0xFF for m, s in zip(masks, shifts)) or any(s % 8 for s in shifts):
        raise ValueError(f"unsupported XWD (version {version}, {bpp} bits per pixel, masks {masks})")
    # the byte of each channel inside a pixel
    offsets = [s // 8 if byte_order == 0 else n - 1 - s // 8 for s in shifts]
    data = blob[header_size + 12 * ncolors:]
    rgb = bytearray(width * height * 3)
    for y in range(height):
        row = data[y * bytes_per_line:y * bytes_per_line + n * width]
        for c in range(3):
            rgb[3 * width * y + c:3 * width * (y + 1):3] = row[offsets[c]::n]
    return width, height, bytes(rgb)


def robot_pixels(rgb):
    """Pixels of the links' orange (SceneDrawer's kLinkColour, shaded)."""
    r, g, b = rgb[0::3], rgb[1::3], rgb[2::3]
    return sum(1 for i in range(len(r)) if r[i] > 120 and r[i] > g[i] + 40 and g[i] > b[i] + 30)


def write_png(path, width, height, rgb):
    def chunk(kind, payload):
        c = kind + payload
        return struct.pack(">I", len(payload)) + c + struct.pack(">I", zlib.crc32(c) & 0xFFFFFFFF)
    raw = b"".join(b"\0" + rgb[3 * width * y:3 * width * (y + 1)] for y in range(height))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)) +
                chunk(b"IDAT", zlib.compress(raw, 6)) + chunk(b"IEND", b""))


def main():
    sim, shot = os.path.realpath(sys.argv[1]), os.path.abspath(sys.argv[2])
    failures = []
    missing = [t for t in ("Xvfb", "xwd") if shutil.which(t) is None]
    if missing:
        print(f"FAIL: {' and '.join(missing)} not found: install xvfb and x11-apps (scripts/install-deps.sh)")
        return 1
    tmp = tempfile.mkdtemp(prefix="wbc-live-view-")
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    # Without a display: refused (exit 2, docs/errors.md), with a message naming it; nothing written.
    p = subprocess.run([sim, "--visualize", "--scenario", "stand", "--duration", "1", "--out", f"{tmp}/nodisplay"],
                       env=env, capture_output=True, text=True, timeout=60)
    if p.returncode == 2 and "DISPLAY" in p.stderr and not os.path.exists(f"{tmp}/nodisplay"):
        print("ok   no $DISPLAY: exit 2, " + p.stderr.splitlines()[0])
    else:
        failures.append(f"no $DISPLAY: exit {p.returncode}, stderr {p.stderr.strip()[:300]!r}")

    display = f":{100 + os.getpid() % 800}"
    xvfb = subprocess.Popen(["Xvfb", display, "-screen", "0", "1024x768x24", "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        env["DISPLAY"] = display
        for _ in range(50):  # the server is up when xwd can read the root window
            if subprocess.run(["xwd", "-root", "-silent"], env=env, capture_output=True).returncode == 0:
                break
            time.sleep(0.1)
        else:
            print(f"FAIL: Xvfb {display} did not start")
            return 1
        t0 = time.monotonic()
        log = open(f"{tmp}/wbc_sim.log", "w+")  # a file, not a pipe: a child left running cannot hold the test
        run = subprocess.Popen([sim, "--visualize", "--scenario", "stand", "--duration", "1", "--no-plots", "--out", f"{tmp}/out"],
                               env=env, stdout=log, stderr=subprocess.STDOUT, cwd=tmp)
        best = (0, None)
        while run.poll() is None and time.monotonic() - t0 < 50:  # screenshots while it runs; the best one counts
            x = subprocess.run(["xwd", "-root", "-silent"], env=env, capture_output=True)
            if x.returncode == 0 and len(x.stdout) > 100:
                w, h, rgb = read_xwd(x.stdout)
                n = robot_pixels(rgb)
                if n >= best[0]:
                    best = (n, (w, h, rgb))
            time.sleep(0.2)
        try:
            run.wait(timeout=30)
        except subprocess.TimeoutExpired:
            run.kill()
            run.wait()
            failures.append("wbc_sim --visualize did not end within 80 s")
        log.seek(0)
        out = log.read()
        seconds = time.monotonic() - t0
        if run.returncode == 0 and os.path.isfile(f"{tmp}/out/stand.csv") and os.path.isfile(f"{tmp}/out/replay.html"):
            print(f"ok   wbc_sim --visualize --scenario stand --duration 1: exit 0 in {seconds:.1f} s, stand.csv and replay.html written")
        else:
            failures.append(f"wbc_sim --visualize: exit {run.returncode}; its output:\n{out[-1500:]}")
        n, image = best
        if image is not None:
            write_png(shot, *image)
        if n >= MIN_ROBOT_PIXELS:
            print(f"ok   the screenshot shows the robot: {n} link-coloured pixels ({shot})")
        else:
            failures.append(f"no screenshot shows the robot: at most {n} link-coloured pixels (need {MIN_ROBOT_PIXELS}); {shot}")
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=10)
        shutil.rmtree(tmp, ignore_errors=True)
    for f in failures:
        print("FAIL " + f)
    print("PASS" if not failures else f"FAIL: {len(failures)} check(s)")
    return 0 if not failures else 1


if __name__ == "__main__":
    sys.exit(main())
