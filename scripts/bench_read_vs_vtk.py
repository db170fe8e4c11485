#!/usr/bin/env python3
"""Side-by-side read benchmark: tetvis against VTK's vtkXMLUnstructuredGridReader.

For each mesh, runs interleaved repetitions of
  tetvis:  `tetvis info --json -q MESH` (read + convert + build the face adjacency), and
  VTK:     vtkXMLUnstructuredGridReader.Update() in a fresh Python process (read only),
each in its own process, and prints one JSON line per mesh with the medians, the ratio
VTK/tetvis (> 1 means tetvis is faster), tetvis's peak RSS and the size of its mesh in memory.

usage: bench_read_vs_vtk.py [--tetvis target/release/tetvis] [--python VENV_PYTHON]
                            [--repeat 5] MESH.vtu [MESH.vtu ...]

The VTK Python is the peers venv (../shared/peers/setup.sh, copied somewhere writable):
default ~/tetvis-peers/.data/venv/bin/python.
"""
import argparse, json, os, statistics, subprocess, sys

VTK_SNIPPET = r"""
import resource, sys, time, json
import vtk
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
r = vtk.vtkXMLUnstructuredGridReader()
r.SetFileName(sys.argv[1])
t = time.perf_counter()
r.Update()
dt = time.perf_counter() - t
o = r.GetOutput()
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"seconds": dt, "cells": o.GetNumberOfCells(), "points": o.GetNumberOfPoints(),
                  "peak_rss_above_import_bytes": (peak - base) * 1024}))
"""


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("meshes", nargs="+")
    ap.add_argument("--tetvis", default="target/release/tetvis")
    ap.add_argument("--python", default=os.path.expanduser("~/tetvis-peers/.data/venv/bin/python"))
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args()
    env = dict(os.environ, VTK_DEFAULT_OPENGL_WINDOW="vtkOSOpenGLRenderWindow")
    for mesh in a.meshes:
        tv, vk = [], []
        for _ in range(a.repeat):
            out = subprocess.run([a.tetvis, "info", "--json", "-q", mesh], check=True,
                                 capture_output=True, text=True).stdout
            tv.append(json.loads(out))
            out = subprocess.run([a.python, "-c", VTK_SNIPPET, mesh], check=True,
                                 capture_output=True, text=True, env=env).stdout
            vk.append(json.loads(out.strip().splitlines()[-1]))
        t_tv = statistics.median(r["seconds"] for r in tv)
        t_rd = statistics.median(r["read_seconds"] for r in tv)
        t_vk = statistics.median(r["seconds"] for r in vk)
        mesh_bytes = tv[0]["mesh_bytes"]
        peak = max(r["peak_rss_bytes"] or 0 for r in tv)
        print(json.dumps({
            "mesh": os.path.basename(mesh), "tets": tv[0]["cells"], "points": tv[0]["points"],
            "vtk_cells": vk[0]["cells"], "repeat": a.repeat,
            "tetvis_read_adjacency_s": round(t_tv, 4), "tetvis_read_only_s": round(t_rd, 4),
            "vtk_reader_s": round(t_vk, 4),
            "ratio_vtk_over_tetvis": round(t_vk / t_tv, 3),
            "tetvis_mesh_bytes": mesh_bytes, "tetvis_peak_rss_bytes": peak,
            "peak_over_mesh": round(peak / mesh_bytes, 3),
            "vtk_peak_rss_above_import_bytes": max(r["peak_rss_above_import_bytes"] for r in vk),
        }), flush=True)


if __name__ == "__main__":
    sys.exit(main())
