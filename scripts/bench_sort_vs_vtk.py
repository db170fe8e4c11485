#!/usr/bin/env python3
"""Side-by-side visibility-sort benchmark: tetvis's exact MPVO against VTK 9.7's
vtkCellCenterDepthSort (approximate), on the same meshes and the same camera.

For each mesh, runs interleaved repetitions (round-robin, fresh processes) of
  VTK:     ../shared/peers/vtk_sort.py MESH --repeat R   (median of R sorts after 1e-3 degree
           nudges; the fixed camera of vtk_render.py), and
  tetvis:  the `sort_timing` example of tetvis-sort with the same camera: the MPVO sort from
           scratch (no state from an earlier view), the re-sort after a 1-degree azimuth
           move, tetvis's own centroid sort, and the sorter's memory,
then prints a markdown table of medians and ratios (VTK time / tetvis time: > 1 means
tetvis is faster).

usage: bench_sort_vs_vtk.py [--peers ~/tetvis-peers] [--repeat 5] [--rounds 3]
                            [--baseline OLD/target/release/examples/sort_timing] [MESH ...]

--baseline runs a second sort_timing binary (a build of the previous commit) in the same
rounds and prints its medians with the ratios baseline / tetvis (> 1: the new build is faster).

MESH is a name under PEERS/.data/meshes (default: ball_1m torus_1m boxhole_1m), made by
the peers' make_meshes.py (see ../shared/peers/README.md). Build first:
  cargo build --release -p tetvis-sort --example sort_timing
"""
import argparse, json, os, statistics, subprocess, sys


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    return p.stdout


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--peers", default=os.path.expanduser("~/tetvis-peers"))
    ap.add_argument("--timing", default="target/release/examples/sort_timing")
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--baseline", default=None,
                    help="a second sort_timing binary measured in the same rounds (before/after)")
    ap.add_argument("meshes", nargs="*", default=["ball_1m", "torus_1m", "boxhole_1m"])
    a = ap.parse_args()
    py = os.path.join(a.peers, ".data/venv/bin/python")
    vtk_sort = os.path.join(a.peers, "vtk_sort.py")
    rows = []
    before = []
    for name in a.meshes:
        mesh = os.path.join(a.peers, ".data/meshes", name + ".vtu")
        vtk, fresh, resort, cent, new = [], [], [], [], []
        b_fresh, b_resort, b_new = [], [], []
        info = None
        for _ in range(a.rounds):
            if a.baseline:
                t = json.loads(run([a.baseline, mesh, str(a.repeat)]).strip().splitlines()[-1])
                b_fresh.append(t["fresh_sort_median_s"])
                b_resort.append(t["resort_1deg_median_s"])
                b_new.append(t["sorter_new_s"])
            v = json.loads(run([py, vtk_sort, mesh, "--repeat", str(a.repeat)]).strip().splitlines()[-1])
            vtk.append(v["sorters"]["vtkCellCenterDepthSort"]["median_s"])
            t = json.loads(run([a.timing, mesh, str(a.repeat)]).strip().splitlines()[-1])
            fresh.append(t["fresh_sort_median_s"])
            resort.append(t["resort_1deg_median_s"])
            cent.append(t["centroid_median_s"])
            new.append(t["sorter_new_s"])
            info = t
        m = statistics.median
        rows.append((name, info, m(vtk), m(fresh), m(resort), m(cent), m(new), vtk, fresh, resort))
        if b_fresh:
            before.append((name, m(b_fresh), m(fresh), m(b_resort), m(resort), m(b_new), m(new)))
    print("| mesh | cells | convex | exact | boundary constraints | VTK centroid s | tetvis MPVO s (fresh) | VTK/MPVO | re-sort 1° s | fresh/re-sort | tetvis centroid s | VTK/centroid | Sorter::new s | bytes/cell |")
    print("|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, t, v, f, r, c, n, *_ in rows:
        print(f"| {name} | {t['cells']} | {t['convex']} | {t['exact']} | {t['boundary_constraints']} | "
              f"{v:.4f} | {f:.4f} | {v / f:.2f} | {r:.4f} | {f / r:.2f} | {c:.4f} | {v / c:.2f} | {n:.3f} | "
              f"{t['sorter_bytes_per_cell']:.1f} |")
    print()
    for name, _, _, _, _, _, _, vtk, fresh, resort in rows:
        print(f"{name}: VTK {vtk}, MPVO fresh {fresh}, re-sort {resort}")
    if before:
        print()
        print(f"Before ({a.baseline}) and after ({a.timing}), same rounds; ratios before/after "
              "(> 1: the new build is faster).")
        print()
        print("| mesh | MPVO fresh before s | after s | before/after | re-sort before s | after s | "
              "before/after | Sorter::new before s | after s | before/after |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
        for name, bf, f, br, r, bn, n in before:
            print(f"| {name} | {bf:.4f} | {f:.4f} | {bf / f:.3f} | {br:.4f} | {r:.4f} | {br / r:.3f} | "
                  f"{bn:.3f} | {n:.3f} | {bn / n:.3f} |")


if __name__ == "__main__":
    main()
