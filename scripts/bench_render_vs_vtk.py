#!/usr/bin/env python3
"""Side-by-side volume-rendering benchmark of tetvis against VTK 9.7 on the same meshes, the
same camera and the same transfer function, for three pairs (--pairs):
  raycast: tetvis faces-exact (exact ray caster)  vs  VTK Bunyk ray caster
           (vtkUnstructuredGridVolumeRayCastMapper, partial pre-integration);
  pt:      tetvis pt-exact (projected tetrahedra, exact MPVO sort, exact exponential, Psi
           table for colour)  vs  VTK's projected tetrahedra (vtkProjectedTetrahedraMapper on
           software OpenGL, centroid sort, TF per vertex);
  scan:    tetvis scan (exact scan conversion, exact sort)  vs  VTK ZSweep
           (vtkUnstructuredGridVolumeZSweepMapper, exact).

For each mesh, runs interleaved rounds (round-robin, fresh processes, so both see the same
machine load) of
  tetvis:  tetvis bench --meshes DIR --shapes S --sizes N --settings SETTING
           --size SIZE --repeat R --out TMP   (reads TMP/bench.json: first_s = the cold first
           frame, adjacency built; median_s = the median of R more), and
  VTK:     PEERS/.data/venv/bin/python ../shared/peers/vtk_render.py MESH.vtu --mapper bunyk
           --size SIZE --repeat R   (one JSON line: first_s, median_s),
then prints a markdown table of medians over the rounds and the ratios VTK / tetvis (> 1
means tetvis is faster), with tetvis's peak memory over the mesh's bytes.

Both read the same .vtu (the peers' gmsh meshes with point field rho). tetvis's reported
material is shown: "transfer" is the peer's ramp (grey, opacity 0 -> 1, unit distance 0.5);
"constant" means the integrator refused the transfer function and tetvis fell back to one
material, which makes its images (not its walk) differ from VTK's.

usage: bench_render_vs_vtk.py [--pairs raycast,pt,scan] [--peers ~/tetvis-peers] [--meshes DIR]
                              [--sizes 10k,100k,1m]
                              [--shapes ball,boxhole,torus] [--size 512] [--repeat 3]
                              [--rounds 3] [--tetvis target/release/tetvis]
                              [--baseline OLD/target/release/tetvis]
--baseline runs a second tetvis binary (for example a build of the previous commit) in the
same interleaved rounds and adds its medians and the ratios baseline / tetvis (> 1: the new
build is faster), so a change is measured before and after in one run.
Build first: cargo build --release --bin tetvis
"""
import argparse, json, os, statistics, subprocess, sys, tempfile

# pair -> (tetvis bench setting, VTK mapper)
PAIRS = {"raycast": ("faces-exact", "bunyk"), "pt": ("pt-exact", "pt"), "scan": ("scan", "zsweep")}

HERE = os.path.dirname(os.path.abspath(__file__))
DEFAULT_VTK_RENDER = os.path.normpath(os.path.join(HERE, "..", "..", "shared", "peers", "vtk_render.py"))


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"failed ({p.returncode}): {' '.join(cmd)}\n{p.stderr}")
    return p.stdout


def tetvis_round(a, meshes, shape, size_label, tmp, setting, binary=None):
    binary = binary or a.tetvis
    out = os.path.join(tmp, f"{shape}_{size_label}_{setting}")
    run([binary, "-q", "bench", "--meshes", meshes, "--shapes", shape, "--sizes", size_label,
         "--settings", setting, "--size", str(a.size), "--repeat", str(a.repeat),
         "--out", out])
    with open(os.path.join(out, "bench.json")) as f:
        j = json.load(f)
    m = j["meshes"][0]
    r = m["rows"][0]
    if "skipped" in r:
        sys.exit(f"tetvis skipped {setting} on {m['mesh']}: {r['skipped']}")
    return j, m, r


def vtk_round(a, py, vtk_render, mesh, mapper):
    lines = run([py, vtk_render, mesh, "--mapper", mapper, "--size", str(a.size),
                 "--repeat", str(a.repeat)]).strip().splitlines()
    v = json.loads(lines[-1])
    if v.get("error"):
        sys.exit(f"VTK failed on {mesh}: {v['error']}")
    return v


def fmt_mib(b):
    return f"{b / 2**20:.1f}" if b else "?"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--peers", default=os.path.expanduser("~/tetvis-peers"))
    ap.add_argument("--meshes", default=None, help="default: PEERS/.data/meshes")
    ap.add_argument("--vtk-render", default=DEFAULT_VTK_RENDER)
    ap.add_argument("--tetvis", default="target/release/tetvis")
    ap.add_argument("--sizes", default="10k,100k,1m")
    ap.add_argument("--shapes", default="ball,boxhole,torus")
    ap.add_argument("--size", type=int, default=512)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--pairs", default="raycast", help="raycast, pt, scan (comma-separated)")
    ap.add_argument("--baseline", default=None,
                    help="a second tetvis binary measured in the same rounds (before/after)")
    a = ap.parse_args()
    for pair in a.pairs.split(","):
        if pair not in PAIRS:
            sys.exit(f"unknown pair {pair!r} (expected {', '.join(PAIRS)})")
        run_pair(a, pair)


def run_pair(a, pair):
    setting, mapper = PAIRS[pair]
    meshes = a.meshes or os.path.join(a.peers, ".data", "meshes")
    py = os.path.join(a.peers, ".data", "venv", "bin", "python")
    checks = [(a.tetvis, "tetvis binary"), (py, "peers' venv python"),
              (a.vtk_render, "vtk_render.py")]
    if a.baseline:
        checks.append((a.baseline, "baseline tetvis binary"))
    for p, what in checks:
        if not os.path.exists(p):
            sys.exit(f"no {what} at {p}")
    rows = []
    before = []
    machine = None
    with tempfile.TemporaryDirectory(prefix="tetvis-bench-") as tmp:
        for size_label in a.sizes.split(","):
            for shape in a.shapes.split(","):
                name = f"{shape}_{size_label}"
                mesh = os.path.join(meshes, name + ".vtu")
                if not os.path.exists(mesh):
                    sys.exit(f"no {mesh} (make it with the peers' make_meshes.py)")
                vf, vm, tf, tm, bf, bm = [], [], [], [], [], []
                info = None
                for k in range(a.rounds):
                    # Alternate which goes first, so neither always runs on a cold cache.
                    order = ["tetvis", "vtk"] if k % 2 == 0 else ["vtk", "tetvis"]
                    if a.baseline:
                        order = order + ["baseline"] if k % 2 == 0 else ["baseline"] + order
                    for who in order:
                        if who == "baseline":
                            _, _, r = tetvis_round(a, meshes, shape, size_label, tmp, setting,
                                                   a.baseline)
                            bf.append(r["first_s"])
                            bm.append(r["median_s"])
                            continue
                        if who == "vtk":
                            v = vtk_round(a, py, a.vtk_render, mesh, mapper)
                            vf.append(v["first_s"])
                            if v["median_s"] is not None:
                                vm.append(v["median_s"])
                            vinfo = v
                        else:
                            j, m, r = tetvis_round(a, meshes, shape, size_label, tmp, setting)
                            machine = j["machine"]
                            tf.append(r["first_s"])
                            tm.append(r["median_s"])
                            info = (m, r)
                    print(f"{name} round {k + 1}: VTK first {vf[-1]:.3f} median "
                          f"{vm[-1] if vm else float('nan'):.3f} s; tetvis first {tf[-1]:.3f} "
                          f"median {tm[-1]:.3f} s"
                          + (f"; baseline first {bf[-1]:.3f} median {bm[-1]:.3f} s" if bf else ""),
                          file=sys.stderr, flush=True)
                med = statistics.median
                rows.append((name, info, vinfo, med(vf), med(vm) if vm else None, med(tf), med(tm),
                             vf, vm, tf, tm))
                if bf:
                    before.append((name, med(bf), med(bm), med(tf), med(tm), bf, bm))
    print(f"## {pair}: tetvis {setting} against VTK {mapper}")
    print()
    print(f"Side by side, {a.size}x{a.size}, medians over {a.rounds} interleaved rounds of "
          f"(first frame + median of {a.repeat}); tetvis {machine['threads']} threads "
          f"({machine.get('cpu') or '?'}), VTK {mapper} "
          f"({rows[0][2].get('threads', '?')} threads). Ratios are VTK / tetvis (> 1: tetvis faster). "
          f"tetvis error: RMSE against its exact ray caster, over the maximum intensity.")
    print()
    print("| mesh | tets | tetvis material | VTK first s | VTK median s | tetvis first s | "
          "tetvis median s | VTK/tetvis median | VTK/tetvis first | tetvis RMSE/max | "
          "tetvis steps/ray | tetvis peak RSS MiB | mesh MiB | memory/mesh | VTK non-bg frac |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, (m, r), v, vf, vm, tf, tm, *_ in rows:
        steps_ray = r["rays"]["steps"] / max(1, r["rays"]["hit"]) if r["rays"]["hit"] else float("nan")
        err = r.get("error") or {}
        # PSNR = 20 log10(peak / RMSE): RMSE over the reference's maximum.
        rel = None if "psnr_db" not in err else (0.0 if err["psnr_db"] is None else 10 ** (-err["psnr_db"] / 20))
        mpm = r.get("memory_per_mesh")
        print(f"| {name} | {m['cells']} | {m['material']} | {vf:.3f} | "
              f"{vm if vm is None else f'{vm:.3f}'} | {tf:.3f} | {tm:.3f} | "
              f"{'?' if vm is None else f'{vm / tm:.2f}'} | {vf / tf:.2f} | {'?' if rel is None else f'{rel:.2e}'} | "
              f"{steps_ray:.1f} | {fmt_mib(r.get('peak_rss_bytes'))} | {fmt_mib(r['mesh_bytes'])} | "
              f"{'?' if mpm is None else f'{mpm:.1f}'} | {v.get('nonbg_frac', '?')} |")
    print()
    for name, _, _, _, _, _, _, vf, vm, tf, tm in rows:
        print(f"{name}: VTK first {vf} median {vm}; tetvis first {tf} median {tm}")
    if before:
        print()
        print(f"### {pair}: before ({a.baseline}) and after ({a.tetvis}), same rounds")
        print()
        print("| mesh | before first s | after first s | before/after first | before median s | "
              "after median s | before/after median |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        for name, b_first, b_med, t_first, t_med, _, _ in before:
            print(f"| {name} | {b_first:.3f} | {t_first:.3f} | {b_first / t_first:.3f} | "
                  f"{b_med:.3f} | {t_med:.3f} | {b_med / t_med:.3f} |")
        print()
        for name, _, _, _, _, bf, bm in before:
            print(f"{name}: baseline first {bf} median {bm}")


if __name__ == "__main__":
    main()
