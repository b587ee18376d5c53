"""Mitsuba 3 peer of the benchmark: `python bench_mitsuba.py JOB` in the venv of
tools/bench_setup.sh, with DRJIT_LIBLLVM_PATH pointing at Debian's libLLVM-19 (llvm_ad_rgb).

Mitsuba reads no VDB: the density grid is written densely as a .vol by vdb_photon_vdb_to_vol
(one voxel of background around the active box) and becomes a `gridvolume` sigma_t texture
(scale = (sigma_a + sigma_s) * density_scale, albedo sigma_s / (sigma_a + sigma_s)) of a
`heterogeneous` medium inside a null-BSDF cube over the same box; HG phase; `volpath` with
unbounded depth and no Russian roulette (see build()); `directional` (irradiance, direction of
travel), `point` (intensity) and `constant` emitters, and our spot light as a Python emitter
(SmoothSpot: Mitsuba's own `spot` falls off linearly in the angle, ours by a smoothstep in its
cosine); a perspective camera with a vertical fov, box filter. Prints BENCH_TIMES and BENCH_CPU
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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_peers import rgb3, spot_cosines, unit  # noqa: E402


def rgb(v):
    return {"type": "rgb", "value": rgb3(v)}


class SmoothSpot(mi.Emitter):
    """Our spot light (src/lights/spot_light.cpp): intensity I on the axis times
    smoothstep((c - cos_end) / (cos_start - cos_end)), c the cosine to the axis. Only what volpath
    asks of a delta-position light: sample_direction (next-event estimation); nothing hits it."""

    def __init__(self, props):
        mi.Emitter.__init__(self, props)
        self.pos = mi.Point3f(props["position"])
        self.axis = mi.Vector3f(props["axis"])
        self.I = mi.Color3f(props["intensity"])
        self.cos_end = props["cos_end"]
        self.cos_start = props["cos_start"]
        self.m_flags = mi.EmitterFlags.DeltaPosition

    def falloff(self, c):
        if self.cos_start <= self.cos_end:  # a hard edge
            return dr.select(c > self.cos_end, 1.0, 0.0)
        t = dr.clip((c - self.cos_end) / (self.cos_start - self.cos_end), 0.0, 1.0)
        return t * t * (3.0 - 2.0 * t)

    def sample_direction(self, it, sample, active=True):
        d = self.pos - it.p
        dist2 = dr.squared_norm(d)
        dist = dr.sqrt(dist2)
        ds = dr.zeros(mi.DirectionSample3f)
        ds.p = self.pos
        ds.n = mi.Normal3f(0.0)
        ds.time = it.time
        ds.pdf = 1.0
        ds.delta = True
        ds.d = d / dist
        ds.dist = dist
        ds.emitter = mi.EmitterPtr(self)
        f = self.falloff(-dr.dot(ds.d, self.axis))
        return ds, dr.select(active, self.I * (f / dist2), 0.0)

    def pdf_direction(self, it, ds, active=True):
        return 0.0

    def eval_direction(self, it, ds, active=True):
        d = self.pos - it.p
        dist2 = dr.squared_norm(d)
        f = self.falloff(-dr.dot(dr.normalize(d), self.axis))
        return dr.select(active, self.I * (f / dist2), 0.0)

    def eval(self, si, active=True):
        return mi.Color3f(0.0)

    def sample_ray(self, time, sample1, sample2, sample3, active=True):
        raise NotImplementedError("bench_mitsuba: SmoothSpot emits no rays (volpath needs none)")

    def bbox(self):
        return mi.ScalarBoundingBox3f(mi.ScalarPoint3f(self.pos), mi.ScalarPoint3f(self.pos))

    def to_string(self):
        return "SmoothSpot[]"


mi.register_emitter("vdbp_spot", lambda props: SmoothSpot(props))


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
                    "to_world": T().look_at(origin=c.get("position", [0, 0, 5]),
                                            target=c.get("look_at", [0, 0, 0]),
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
        elif l["type"] == "point":
            d["light%d" % i] = {"type": "point", "position": l.get("position", [0, 0, 0]),
                                "intensity": rgb(l.get("intensity", 1.0))}
        elif l["type"] == "spot":
            cos_end, cos_start = spot_cosines(l)
            d["light%d" % i] = {"type": "vdbp_spot", "position": l.get("position", [0, 0, 0]),
                                "axis": unit(l.get("direction", [0, -1, 0])),
                                "intensity": rgb3(l.get("intensity", 1.0)),
                                "cos_end": cos_end, "cos_start": cos_start}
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
