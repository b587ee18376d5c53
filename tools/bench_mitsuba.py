"""Mitsuba 3 peer of the benchmark: `python bench_mitsuba.py JOB` in the venv of
tools/bench_setup.sh, with DRJIT_LIBLLVM_PATH pointing at Debian's libLLVM-19 (llvm_ad_rgb).

Mitsuba reads no VDB: the density grid is written densely as a .vol by vdb_photon_vdb_to_vol
(one voxel of background around the active box) and becomes a `gridvolume` sigma_t texture
(scale = (sigma_a + sigma_s) * density_scale, albedo sigma_s / (sigma_a + sigma_s)) of a
`heterogeneous` medium inside a null-BSDF cube over the same box; HG phase; `volpath` with
unbounded depth and no Russian roulette (see build()); `directional` (irradiance, direction of travel) and `constant` emitters; a
perspective camera with a vertical fov, box filter. Prints BENCH_TIMES and BENCH_CPU
{"spp": seconds}: wall and process CPU time of each render call.
"""
import json
import os
import subprocess
import sys
import time

import mitsuba as mi

mi.set_variant(os.environ.get("VDBP_MITSUBA_VARIANT", "llvm_ad_rgb"))
import drjit as dr  # noqa: E402


def rgb(v):
    return {"type": "rgb", "value": v if isinstance(v, list) else [v, v, v]}


def build(job):
    with open(job["scene"]) as f:
        s = json.load(f)
    c = s["camera"]
    w, h = job["res"]
    T = mi.ScalarTransform4f
    d = {"type": "scene",
         # No Russian roulette (rr_depth past any real path; VDBP_MITSUBA_RR_DEPTH overrides):
         # with volpath's default rr_depth 5 the dense, albedo-0.95 smoke's error fell irregularly
         # (relMSE 0.19, 0.19, 0.35, 0.031 at 1, 4, 16, 64 spp: survivors of a low survival
         # probability); without it 0.016, 0.0046, 0.0012 at 4, 16, 64 spp, as 1/spp should.
         "integrator": {"type": "volpath", "max_depth": -1,
                        "rr_depth": int(os.environ.get("VDBP_MITSUBA_RR_DEPTH", "100000"))},
         "sensor": {"type": "perspective", "fov": c.get("fov", 40), "fov_axis": "y",
                    "near_clip": 1e-3, "far_clip": 1e6,
                    "to_world": T().look_at(origin=c["position"], target=c["look_at"],
                                            up=c.get("up", [0, 1, 0])),
                    "film": {"type": "hdrfilm", "width": w, "height": h, "pixel_format": "rgb",
                             "rfilter": {"type": "box"}},
                    "sampler": {"type": "independent", "sample_count": 1}}}
    v = s["volumes"][0]
    vdb = os.path.join(os.path.dirname(job["scene"]), v["file"])
    vol = os.path.join(job["work"], "density.vol")
    r = subprocess.run([job["vdb_to_vol"], vdb, v.get("density_grid", "density"), vol],
                       capture_output=True, text=True, check=True)
    box = json.loads(r.stdout)
    lo, hi = box["bbox_min"], box["bbox_max"]
    sa, ss = float(v.get("sigma_a", 0.0)), float(v.get("sigma_s", 1.0))
    st = sa + ss
    centre = [(a + b) / 2 for a, b in zip(lo, hi)]
    half = [(b - a) / 2 for a, b in zip(lo, hi)]
    d["medium_box"] = {
        "type": "cube", "to_world": T().translate(centre).scale(half), "bsdf": {"type": "null"},
        "interior": {"type": "heterogeneous",
                     "albedo": ss / st if st > 0 else 0.0,
                     "sigma_t": {"type": "gridvolume", "filename": vol,
                                 "to_world": T().translate(lo).scale(
                                     [b - a for a, b in zip(lo, hi)])},
                     "scale": st * float(v.get("density_scale", 1.0)),
                     "phase": {"type": "hg", "g": float(v.get("phase_g", 0.0))}}}
    for i, l in enumerate(s.get("lights", [])):
        if l["type"] == "environment":
            if not l.get("visible", True):
                raise SystemExit("bench_mitsuba: an invisible environment is not translated")
            d["light%d" % i] = {"type": "constant", "radiance": rgb(l.get("radiance", 1.0))}
        elif l["type"] == "directional":
            d["light%d" % i] = {"type": "directional", "direction": l.get("direction", [0, -1, 0]),
                                "irradiance": rgb(l.get("irradiance", 1.0))}
        else:
            raise SystemExit("bench_mitsuba: light type %s is not translated" % l["type"])
    return mi.load_dict(d)


def main():
    with open(sys.argv[1]) as f:
        job = json.load(f)
    scene = build(job)
    times, cpus = {}, {}
    for i, spp in enumerate([1] + job["spps"]):
        t0, c0 = time.perf_counter(), time.process_time()
        img = mi.render(scene, spp=spp, seed=1)
        dr.eval(img)
        dr.sync_thread()
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
        if i > 0:  # the first render is the warm-up (JIT compilation)
            mi.util.write_bitmap(job["out"] % spp, img)
            times[str(spp)] = dt
            cpus[str(spp)] = dc
            if dc > job.get("budget_cpu_s", 1e30):  # the next (4x the spp) would take too long
                break
    print("BENCH_TIMES " + json.dumps(times), flush=True)
    print("BENCH_CPU " + json.dumps(cpus), flush=True)


main()
