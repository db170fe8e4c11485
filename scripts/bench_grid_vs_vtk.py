#!/usr/bin/env python3
"""Side-by-side ray casting of a uniform grid: tetvis's native grid ray caster against the ray
cast of the same grid's tetrahedralization (tetvis, exact), and against VTK 9.7's
vtkFixedPointVolumeRayCastMapper (../shared/peers/vtk_render_grid.py), on the same .vti, the
same camera and the same transfer function.

The grid: the Marschner-Lobb test function (Marschner & Lobb 1994; f_M = 6, alpha = 0.25) on
[-1, 1]^3 at N^3 points (--n, default 128), point field `ml`, written by VTK's
vtkXMLImageDataWriter (so the .vti is VTK's own). `tetvis convert grid.vti grid.vtu` makes its
tetrahedralization (Grid::to_tet_mesh: 6 tetrahedra per cell).

The transfer function is VTK's in vtk_render_grid.py: colour grey ramp black -> white over
[0, max], extinction per unit length tau * f (VTK: opacity per unit distance 1 - exp(-tau f) at
16 points, unit distance 1). tetvis gets the same as a ParaView preset (colour ramp, opacity
f / max) with --absorb tau * max, so kappa = tau * f in both.

Runs, in interleaved rounds (fresh processes; the order alternates):
  native:    tetvis render grid.vti  --method raycast (exact, the grid walked natively)
  tets:      tetvis render grid.vtu  --method raycast (exact, the tetrahedra)
  trilinear: tetvis render grid.vti  --interp trilinear --sampling even:H (H = the spacing,
             VTK's work: one trilinear sample per voxel)
  vtk:       vtk_render_grid.py grid.vti (fixed-point ray cast, trilinear, one sample per voxel)
each rendering a cold first frame and --repeat more (tetvis render --repeat), and prints a
markdown table of the medians, the ratios, the peak memory, and the image differences:
native against tets (max |difference| over the maximum, the exactness check), trilinear and
VTK against native (RMSE over the maximum; VTK's 8-bit PNG against tetvis's PNG).

usage: bench_grid_vs_vtk.py [--n 128] [--size 512] [--repeat 3] [--rounds 3]
                            [--peers ~/tetvis-peers] [--tetvis target/release/tetvis]
                            [--absorb 2.0] [--keep DIR]
Build first: cargo build --release --bin tetvis
"""
import argparse, json, math, os, statistics, struct, subprocess, sys, tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_VTK = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "peers", "vtk_render_grid.py"))

EYE = (2.6, 1.9, 3.4)
LOOK_AT = (0.0, 0.0, 0.0)
UP = (0.0, 1.0, 0.0)
FOV = 30.0

MAKE_GRID = r"""
import sys, numpy as np, vtk
from vtk.util.numpy_support import numpy_to_vtk
n = int(sys.argv[1]); out = sys.argv[2]
x = np.linspace(-1.0, 1.0, n)
z, y, xx = np.meshgrid(x, x, x, indexing="ij")   # i fastest in the flattened order
r = np.sqrt(xx * xx + y * y)
a, fm = 0.25, 6.0
f = (1.0 - np.sin(np.pi * z / 2.0) + a * (1.0 + np.cos(2.0 * np.pi * fm * np.cos(np.pi * r / 2.0)))) / (2.0 * (1.0 + a))
im = vtk.vtkImageData()
im.SetDimensions(n, n, n)
im.SetOrigin(-1.0, -1.0, -1.0)
h = 2.0 / (n - 1)
im.SetSpacing(h, h, h)
arr = numpy_to_vtk(f.astype(np.float32).ravel(), deep=1)
arr.SetName("ml")
im.GetPointData().AddArray(arr)
w = vtk.vtkXMLImageDataWriter()
w.SetFileName(out)
w.SetInputData(im)
w.SetDataModeToAppended()
w.EncodeAppendedDataOff()
w.Write()
print(float(f.max()))
"""


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    return p.stdout


def read_exr(path):
    """(width, height, [R, G, B] rows from the top) of an uncompressed scanline FLOAT EXR."""
    data = open(path, "rb").read()
    if data[:4] != bytes([0x76, 0x2F, 0x31, 0x01]):
        sys.exit(f"{path}: not an OpenEXR file")
    pos, attrs = 8, {}
    while data[pos] != 0:
        end = data.index(0, pos)
        name = data[pos:end].decode()
        pos = end + 1
        end = data.index(0, pos)
        pos = end + 1
        size = struct.unpack_from("<i", data, pos)[0]
        pos += 4
        attrs[name] = data[pos:pos + size]
        pos += size
    pos += 1
    x0, y0, x1, y1 = struct.unpack("<4i", attrs["dataWindow"])
    w, h = x1 - x0 + 1, y1 - y0 + 1
    chans, c = [], attrs["channels"]
    k = 0
    while c[k] != 0:
        end = c.index(0, k)
        chans.append((c[k:end].decode(), struct.unpack_from("<i", c, end + 1)[0]))
        k = end + 1 + 16
    if any(t != 2 for _, t in chans) or attrs["compression"][0] != 0:
        sys.exit(f"{path}: expected uncompressed FLOAT channels")
    offsets = struct.unpack_from(f"<{h}Q", data, pos)
    img = {}
    for off in offsets:
        y = struct.unpack_from("<i", data, off)[0] - y0
        q = off + 8
        for name, _ in chans:
            img[(name, y)] = struct.unpack_from(f"<{w}f", data, q)
            q += 4 * w
    rgb = [[img[(ch, y)] for ch in ("R", "G", "B")] for y in range(h)]
    return w, h, rgb


def exr_max_rel(a, b):
    """max |a - b| over max |a| over all channels, and max |a|."""
    _, _, ra = read_exr(a)
    _, _, rb = read_exr(b)
    worst, peak = 0.0, 0.0
    for ya, yb in zip(ra, rb):
        for ca, cb in zip(ya, yb):
            for u, v in zip(ca, cb):
                worst = max(worst, abs(u - v))
                peak = max(peak, abs(u))
    return worst / peak if peak > 0 else 0.0, peak


def exr_rmse_rel(a, b):
    _, _, ra = read_exr(a)
    _, _, rb = read_exr(b)
    s, n, peak = 0.0, 0, 0.0
    for ya, yb in zip(ra, rb):
        for ca, cb in zip(ya, yb):
            for u, v in zip(ca, cb):
                s += (u - v) ** 2
                n += 1
                peak = max(peak, abs(u))
    return math.sqrt(s / n) / peak if peak > 0 else 0.0


def png_rmse_rel(py, a, b):
    code = ("import sys, vtk\n"
            "from vtk.util.numpy_support import vtk_to_numpy\n"
            "import numpy as np\n"
            "def rd(p):\n"
            "  r = vtk.vtkPNGReader(); r.SetFileName(p); r.Update()\n"
            "  im = r.GetOutput(); d = im.GetDimensions()\n"
            "  a = vtk_to_numpy(im.GetPointData().GetScalars()).astype(float)\n"
            "  a = a.reshape(d[1], d[0], -1)[:, :, :3]\n"
            "  return a\n"
            "x, y = rd(sys.argv[1]), rd(sys.argv[2])\n"
            "print(float(np.sqrt(((x - y) ** 2).mean()) / max(1.0, x.max())))\n")
    return float(run([py, "-c", code, a, b]).strip())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--n", type=int, default=128)
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--absorb", type=float, default=2.0)
    ap.add_argument("--peers", default=os.path.expanduser("~/tetvis-peers"))
    ap.add_argument("--vtk-render", default=DEFAULT_VTK)
    ap.add_argument("--tetvis", default="target/release/tetvis")
    ap.add_argument("--keep", default=None, help="keep the grid and images in this directory")
    a = ap.parse_args()
    py = os.path.join(a.peers, ".data", "venv", "bin", "python")
    for p, what in [(a.tetvis, "tetvis binary"), (py, "peers' venv python"), (a.vtk_render, "vtk_render_grid.py")]:
        if not os.path.exists(p):
            sys.exit(f"no {what} at {p}")
    tmp_ctx = None
    if a.keep:
        os.makedirs(a.keep, exist_ok=True)
        tmp = a.keep
    else:
        tmp_ctx = tempfile.TemporaryDirectory(prefix="tetvis-grid-")
        tmp = tmp_ctx.name
    vti = os.path.join(tmp, "grid.vti")
    vtu = os.path.join(tmp, "grid.vtu")
    hi = float(run([py, "-c", MAKE_GRID, str(a.n), vti]).strip())
    run([a.tetvis, "-q", "convert", vti, vtu])
    preset = os.path.join(tmp, "grey.json")
    with open(preset, "w") as f:
        json.dump([{"Name": "grey", "ColorSpace": "RGB",
                    "RGBPoints": [0.0, 0, 0, 0, hi, 1, 1, 1],
                    "Points": [0.0, 0.0, 0.5, 0.0, hi, 1.0, 0.5, 0.0]}], f)
    h = 2.0 / (a.n - 1)
    cam = ["--eye", ",".join(map(str, EYE)), "--look-at", ",".join(map(str, LOOK_AT)),
           "--up", ",".join(map(str, UP)), "--fov", str(FOV), "--size", f"{a.size}x{a.size}"]
    common = ["--field", "ml", "--tf", preset, "--absorb", str(a.absorb * hi), "--repeat", str(a.repeat)] + cam
    runs = {
        "native": [vti],
        "tets": [vtu],
        "trilinear": [vti, "--interp", "trilinear", "--sampling", f"even:{h!r}"],
    }
    times = {k: ([], []) for k in list(runs) + ["vtk"]}
    info = {}
    for k in range(a.rounds):
        order = list(runs) + ["vtk"]
        if k % 2:
            order.reverse()
        for who in order:
            if who == "vtk":
                out = run([py, a.vtk_render, vti, "--field", "ml", "--eye", ",".join(map(str, EYE)),
                           "--look-at", ",".join(map(str, LOOK_AT)), "--up", ",".join(map(str, UP)),
                           "--fov", str(FOV), "--size", str(a.size), "--repeat", str(a.repeat),
                           "--absorb", str(a.absorb), "--out", os.path.join(tmp, "vtk.png")])
                v = json.loads(out.strip().splitlines()[-1])
                times["vtk"][0].append(v["first_s"])
                times["vtk"][1].append(v["median_s"])
                info["vtk"] = v
                continue
            stats = os.path.join(tmp, f"{who}.json")
            for ext in ("exr", "png"):
                img = os.path.join(tmp, f"{who}.{ext}")
                run([a.tetvis, "-q", "render"] + runs[who] + common + ["--stats-json", stats, "-o", img])
                if ext == "exr":
                    with open(stats) as f:
                        s = json.load(f)
                    times[who][0].append(s.get("first_seconds", s["seconds"]))
                    times[who][1].append(s.get("median_seconds", s["seconds"]))
                    info[who] = s
        print(f"round {k + 1}: " + "; ".join(f"{w} {t[1][-1]:.3f} s" for w, t in times.items()),
              file=sys.stderr, flush=True)
    med = statistics.median
    exact_rel, peak = exr_max_rel(os.path.join(tmp, "native.exr"), os.path.join(tmp, "tets.exr"))
    tri_rmse = exr_rmse_rel(os.path.join(tmp, "native.exr"), os.path.join(tmp, "trilinear.exr"))
    vtk_rmse = png_rmse_rel(py, os.path.join(tmp, "native.png"), os.path.join(tmp, "vtk.png"))
    vtk_tri = png_rmse_rel(py, os.path.join(tmp, "trilinear.png"), os.path.join(tmp, "vtk.png"))
    fields = 4 * a.n ** 3
    image = 16 * a.size * a.size
    print(f"## Grid ray casting: {a.n}^3 Marschner-Lobb, {a.size}x{a.size}")
    print()
    print(f"Medians over {a.rounds} interleaved rounds of (cold first frame + median of {a.repeat}); "
          f"VTK {info['vtk'].get('mapper')} ({info['vtk'].get('threads')} threads). Fields "
          f"{fields / 2**20:.1f} MiB (f32), image {image / 2**20:.1f} MiB (f32 RGBA).")
    print()
    print("| run | first s | median s | native speed-up (median) | peak RSS MiB | mesh MiB | frame MiB | image difference |")
    print("|---|---:|---:|---:|---:|---:|---:|---|")
    nat = med(times["native"][1])
    diffs = {"native": "reference", "tets": f"max abs {exact_rel:.2e} of max",
             "trilinear": f"RMSE {tri_rmse:.2e} of max (vs native)",
             "vtk": f"PNG RMSE {vtk_rmse:.2e} of 255 (vs native), {vtk_tri:.2e} (vs trilinear)"}
    for who, (first, median) in times.items():
        s = info[who]
        mib = lambda b: f"{b / 2**20:.1f}" if b else "?"
        print(f"| {who} | {med(first):.3f} | {med(median):.3f} | {med(median) / nat:.2f} | "
              f"{mib(s.get('peak_bytes'))} | {mib(s.get('mesh_bytes'))} | {mib(s.get('frame_bytes'))} | {diffs[who]} |")
    print()
    for who, (first, median) in times.items():
        print(f"{who}: first {first} median {median}")
    if tmp_ctx:
        tmp_ctx.cleanup()


if __name__ == "__main__":
    main()
