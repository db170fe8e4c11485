#!/usr/bin/env python3
"""Renders one mesh with VTK's Bunyk ray caster and with `tetvis render` (same camera,
transfer function and background), and prints the per-channel difference of the two 8-bit
PNGs (mean and max, in 1/255).

usage: compare_render_vs_vtk.py MESH.vtu [--peers ~/tetvis-peers] [--tetvis target/release/tetvis]
The transfer function is the peers' (vtk_render.py): grey ramp and opacity 0 -> 1 over the
range of `rho`, unit distance 0.5, i.e. `--tf fixtures/render/presets/grey_ramp.json
--absorb 2 --background 0.1,0.1,0.2`. Pure Python PNG decoding (no numpy needed).
"""
import argparse, os, struct, subprocess, sys, tempfile, zlib

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def read_png(path):
    d = open(path, "rb").read()
    i, idat, w, h, ct = 8, b"", 0, 0, 2
    while i < len(d):
        n = struct.unpack(">I", d[i:i + 4])[0]
        t, c = d[i + 4:i + 8], d[i + 8:i + 8 + n]
        if t == b"IHDR":
            w, h, _, ct = struct.unpack(">IIBB", c[:10])
        elif t == b"IDAT":
            idat += c
        i += 12 + n
    raw, bpp = zlib.decompress(idat), {2: 3, 6: 4}[ct]
    stride, rows, prev, p = w * bpp, [], bytearray(w * bpp), 0
    for _ in range(h):
        f, line = raw[p], bytearray(raw[p + 1:p + 1 + stride])
        p += 1 + stride
        for x in range(stride):
            a = line[x - bpp] if x >= bpp else 0
            b = prev[x]
            c = prev[x - bpp] if x >= bpp else 0
            if f == 1:
                line[x] = (line[x] + a) & 255
            elif f == 2:
                line[x] = (line[x] + b) & 255
            elif f == 3:
                line[x] = (line[x] + (a + b) // 2) & 255
            elif f == 4:
                q = a + b - c
                pa, pb, pc = abs(q - a), abs(q - b), abs(q - c)
                line[x] = (line[x] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(bytes(line))
        prev = line
    return w, h, bpp, rows


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mesh")
    ap.add_argument("--peers", default=os.path.expanduser("~/tetvis-peers"))
    ap.add_argument("--tetvis", default=os.path.join(ROOT, "target", "release", "tetvis"))
    a = ap.parse_args()
    py = os.path.join(a.peers, ".data", "venv", "bin", "python")
    vtk_render = os.path.normpath(os.path.join(ROOT, "..", "shared", "peers", "vtk_render.py"))
    with tempfile.TemporaryDirectory() as tmp:
        vp, tp = os.path.join(tmp, "vtk.png"), os.path.join(tmp, "tetvis.png")
        subprocess.run([py, vtk_render, a.mesh, "--mapper", "bunyk", "--repeat", "0", "--out", vp],
                       check=True, capture_output=True)
        subprocess.run([a.tetvis, "-q", "render", a.mesh, "--field", "rho", "--tf",
                        os.path.join(ROOT, "fixtures", "render", "presets", "grey_ramp.json"),
                        "--absorb", "2", "--background", "0.1,0.1,0.2", "-o", tp], check=True)
        w, h, b1, v = read_png(vp)
        w2, h2, b2, t = read_png(tp)
        if (w, h) != (w2, h2):
            sys.exit(f"sizes differ: {w}x{h} and {w2}x{h2}")
        total = n = worst = 0
        for y in range(h):
            for x in range(w):
                for k in range(3):
                    d = abs(v[y][x * b1 + k] - t[y][x * b2 + k])
                    total, n, worst = total + d, n + 1, max(worst, d)
        print(f"{os.path.basename(a.mesh)}: mean |VTK - tetvis| = {total / n:.3f}/255, max {worst}/255")


if __name__ == "__main__":
    main()
