#!/usr/bin/env python3
"""Side-by-side Delaunay benchmark: `tetvis delaunay` against CGAL 6.0.1.

For each point set, runs interleaved repetitions (round-robin, fresh processes) of
  CGAL:    ../shared/peers/delaunay/bench_py.py cgal FILE.npy (Delaunay_triangulation_3,
           Epick, range insert; the time excludes building the Python Point_3 list), and
  tetvis:  `tetvis delaunay FILE.xyz -o OUT.vtu --threads T --stats-json S` for each T in
           --threads (the time is the tetrahedralization alone: `seconds` in the stats;
           reading and writing are reported apart),
then prints a markdown table of medians, points per second, ratios (tetvis rate / CGAL
rate, > 1 means tetvis is faster), the speedup of each thread count over one thread, cell
counts and tetvis's peak RSS (whole process, `peak_bytes`).

usage: bench_delaunay_vs_cgal.py [--tetvis target/release/tetvis] [--peers ~/tetvis-peers]
                                 [--repeat 3] [--threads 1,2] [SET ...]

SET is a name of ../shared/peers/delaunay/gen_points.py (default: uniform_1m grid50
grid50_dup uniform_100k), found as PEERS/.data/points/SET.npy. Setup, from a writable copy
of ../shared/peers: see delaunay/README.md (python3 -m venv ../.data/venv-delaunay && pip
install numpy scipy cgal; gen_points.py ../.data/points).
"""
import argparse, json, os, statistics, subprocess, sys, tempfile


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    return p.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tetvis", default="target/release/tetvis")
    ap.add_argument("--peers", default=os.path.expanduser("~/tetvis-peers"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("sets", nargs="*", default=["uniform_1m", "grid50", "grid50_dup", "uniform_100k"])
    a = ap.parse_args()
    py = os.path.join(a.peers, ".data/venv-delaunay/bin/python")
    bench = os.path.join(a.peers, "delaunay/bench_py.py")
    threads = [int(t) for t in a.threads.split(",")]
    tmp = tempfile.mkdtemp(prefix="tetvis-bench-")
    rows = []
    for name in a.sets:
        npy = os.path.join(a.peers, ".data/points", name + ".npy")
        xyz = os.path.join(tmp, name + ".xyz")
        run([py, "-c", "import numpy as np, sys; np.savetxt(sys.argv[2], np.load(sys.argv[1]), fmt='%.17g')", npy, xyz])
        cgal, tv = [], {t: [] for t in threads}
        cgal_cells = tv_cells = n = None
        peak = {t: 0 for t in threads}
        for _ in range(a.repeat):
            out = run([py, bench, "cgal", npy])
            kv = dict(f.split("=", 1) for f in out.split("RESULT", 1)[1].split())
            cgal.append(float(kv["delaunay_s"]))
            cgal_cells, n = int(kv["tets"]), int(kv["n"])
            for t in threads:
                stats = os.path.join(tmp, "stats.json")
                run([a.tetvis, "delaunay", "-q", xyz, "-o", os.path.join(tmp, "out.vtu"),
                     "--threads", str(t), "--stats-json", stats])
                s = json.load(open(stats))
                tv[t].append(s["seconds"])
                tv_cells = s["cells"]
                peak[t] = max(peak[t], s["peak_bytes"] or 0)
        c = statistics.median(cgal)
        row = {"set": name, "points": n, "cgal_s": c, "cgal_pts_per_s": n / c, "cgal_cells": cgal_cells,
               "tetvis_cells": tv_cells}
        for t in threads:
            m = statistics.median(tv[t])
            row[f"tetvis_{t}t_s"] = m
            row[f"ratio_{t}t"] = c / m
            row[f"speedup_{t}t"] = statistics.median(tv[threads[0]]) / m
            row[f"tetvis_{t}t_peak_mib"] = peak[t] / 2**20
        rows.append(row)
        print(json.dumps(row), flush=True)
    print()
    head = ["set", "points", "CGAL s"] + [f"tetvis {t}t s" for t in threads] + \
           [f"tetvis {t}t / CGAL" for t in threads] + [f"{t}t / {threads[0]}t" for t in threads[1:]] + \
           ["cells (tetvis = CGAL?)"] + [f"tetvis {t}t peak MiB" for t in threads]
    print("| " + " | ".join(head) + " |")
    print("|" + "---|" * len(head))
    for r in rows:
        cells = f"{r['tetvis_cells']} ({'yes' if r['tetvis_cells'] == r['cgal_cells'] else 'no: CGAL ' + str(r['cgal_cells'])})"
        vals = [r["set"], str(r["points"]), f"{r['cgal_s']:.3f}"] + \
               [f"{r[f'tetvis_{t}t_s']:.3f}" for t in threads] + \
               [f"**{r[f'ratio_{t}t']:.2f}×**" for t in threads] + \
               [f"{r[f'speedup_{t}t']:.2f}×" for t in threads[1:]] + \
               [cells] + [f"{r[f'tetvis_{t}t_peak_mib']:.0f}" for t in threads]
        print("| " + " | ".join(vals) + " |")


if __name__ == "__main__":
    main()
