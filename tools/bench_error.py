#!/usr/bin/env python3
"""vdb_photon time-against-error benchmark.

For each scene it renders a reference once with the path integrator at high spp (cached on disk,
keyed by the scene's bytes, the VDB files' bytes, the binary's version with the git tree of src/
and the settings), then
sweeps the photon integrator (photon count, gather k, step, spp) and the path integrator (spp),
and, when they are installed (tools/bench_setup.sh), Blender Cycles and Mitsuba 3 on the same
scene. Each run records wall time, peak memory (the child's maximum resident set, from wait4) and
its error against the reference:

    relMSE = mean over pixels and channels of (x - ref)^2 / (ref^2 + 0.01)
    RMSE   = sqrt(mean (x - ref)^2)
    p99    = 99th percentile of |x - ref| over pixels and channels

Writes OUT/bench.csv, OUT/bench.png (log-log relMSE against time, each method's Pareto front) and
prints a summary: per scene the photon integrator's speed-up over the path integrator at equal
relMSE (interpolated on the Pareto fronts in log-log), and its relMSE against each peer's at equal
time. Figures only: nothing here asserts a time.

    tools/bench_error.py                      # full configuration (~30-60 min on 2 cores)
    tools/bench_error.py --config ci          # the small one CTest runs (~20 s, no peers)
    tools/bench_error.py --scenes cloud --peers none --out out/bench

Needs Python 3 with numpy and matplotlib (Debian: python3-numpy python3-matplotlib), the
vdb_photon binary and vdb_photon_exr_to_pfm (built with the project; Debian 12 has no Python
OpenEXR binding, so every EXR is read through it). Peers: tools/bench_setup.sh.
Exit codes: 0 ok, 2 usage, 3 bad input (missing binary or scene), 4 a render failed.
"""
import argparse
import csv
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import bench_peers  # noqa: E402  (tools/bench_peers.py: Cycles and Mitsuba 3)

CSV_FIELDS = ["scene", "method", "label", "photons", "photons_stored", "gather_k", "step", "spp",
              "wall_s", "cpu_s",
              "render_s", "peak_rss_mib", "relmse", "rmse", "p99", "mean_ratio", "load_avg"]


# The prefix of fail()'s messages; a tool importing this module sets its own.
PROG = {"name": "bench_error"}


def fail(code, msg):
    print(PROG["name"] + ": " + msg, file=sys.stderr)
    sys.exit(code)


# ---------------------------------------------------------------------------------------------
# Scenes and sweeps
# ---------------------------------------------------------------------------------------------

SHARED_VDB = os.path.normpath(os.path.join(ROOT, "..", "shared", "vdb"))


def smoke_scene_json(vdb):
    """A multiple-scattering smoke (albedo 0.95, no emission) on a Blender Mantaflow cache."""
    return {
        "camera": {"position": [2.0, -4.6, 2.0], "look_at": [2.0, 1.975, 2.0], "up": [0, 0, 1],
                   "fov": 40, "resolution": [96, 72]},
        "volumes": [{"file": vdb, "density_grid": "density", "density_scale": 1.0,
                     "sigma_a": 2.0, "sigma_s": 38.0, "phase_g": 0.3}],
        "lights": [
            {"type": "directional", "direction": [0.45, 0.55, -0.70], "irradiance": [3.0, 2.9, 2.7]},
            {"type": "environment", "radiance": [0.20, 0.30, 0.50], "visible": True}],
        "render": {"integrator": "photon", "photons": 500000, "spp": 8, "seed": 0},
    }


def lamps_scene_json():
    """The cloud sample lit by local lights instead of the sun: a warm point light under its
    front-left base and a cool spot from the upper right whose 8-degree smooth edge crosses the
    cloud, plus a dim sky. Checks the peers' point and spot translation against our reference."""
    return {
        "camera": {"position": [0.4, 0.35, 3.5], "look_at": [0.0, 0.12, 0.0], "up": [0, 1, 0],
                   "fov": 40, "resolution": [96, 72]},
        "volumes": [{"file": os.path.join(ROOT, "vdb_samples", "cloud.vdb"),
                     "density_grid": "density", "density_scale": 1.0,
                     "sigma_a": 0.1, "sigma_s": 9.0, "phase_g": 0.3}],
        "lights": [
            {"type": "point", "position": [-0.7, -0.8, 0.6], "intensity": [1.6, 1.0, 0.5]},
            {"type": "spot", "position": [1.2, 1.6, 1.2], "direction": [-1.0, -1.4, -1.2],
             "intensity": [8.0, 10.0, 14.0], "cone_angle": 25, "falloff_angle": 8},
            {"type": "environment", "radiance": [0.03, 0.04, 0.06], "visible": True}],
        "render": {"integrator": "photon", "photons": 500000, "spp": 8, "seed": 0},
    }


def write_scene(out_dir, name, scene):
    path = os.path.join(out_dir, "scenes", name + ".json")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(scene, f, indent=1)
    return path


def scene_list(config, out_dir):
    """[(name, scene path, resolution, reference spp, peers allowed, note)]."""
    if config == "ci":
        return [("cloud_tiny", os.path.join(ROOT, "vdb_samples", "cloud.json"), (32, 24), 256,
                 False, "cloud sample at 32x24")]
    scenes = [
        ("cloud", os.path.join(ROOT, "vdb_samples", "cloud.json"), (96, 72), 4096, True,
         "sample cloud, albedo 0.989, g 0.3, sun + sky"),
        ("fireball", os.path.join(ROOT, "vdb_samples", "fireball.json"), (96, 72), 16384, False,
         "sample fireball, albedo 0.56, blackbody emission"),
        ("cloud_lamps", write_scene(out_dir, "cloud_lamps", lamps_scene_json()), (96, 72), 4096,
         True, "sample cloud, albedo 0.989, g 0.3, point + spot lights + dim sky"),
    ]
    vdb = os.path.join(SHARED_VDB, "blender_fire_a", "fluid_data_0050.vdb")
    if os.path.exists(vdb):
        path = write_scene(out_dir, "smoke_a50", smoke_scene_json(vdb))
        scenes.append(("smoke_a50", path, (96, 72), 4096, True,
                       "Blender Mantaflow smoke frame 50, albedo 0.95, g 0.3, sun + sky"))
    return scenes


PHOTON_BASE = {"photons": 200000, "gather_k": 32, "step": 1.0, "spp": 2}


def photon_sweep(config):
    """One-at-a-time sweep around PHOTON_BASE (a full grid would take hours on 2 cores)."""
    if config == "ci":
        return [dict(PHOTON_BASE, photons=20000, spp=1), dict(PHOTON_BASE, photons=50000, spp=1)]
    runs = [dict(PHOTON_BASE)]
    for n in (50000, 100000, 500000, 1000000):
        runs.append(dict(PHOTON_BASE, photons=n))
    for k in (8, 16, 64):
        runs.append(dict(PHOTON_BASE, gather_k=k))
    for s in (0.5, 2.0, 4.0):
        runs.append(dict(PHOTON_BASE, step=s))
    for spp in (1, 4, 8):
        runs.append(dict(PHOTON_BASE, spp=spp))
    runs.append(dict(PHOTON_BASE, photons=1000000, spp=4))
    # The low-error end: on the dense smoke the frozen map noise dominates from ~4 spp on at
    # 200k photons (docs/performance.md), so the front there needs more photons.
    for n, spp in ((2000000, 4), (1000000, 8), (2000000, 8)):
        runs.append(dict(PHOTON_BASE, photons=n, spp=spp))
    runs.append(dict(PHOTON_BASE, photons=50000, gather_k=16, step=2.0, spp=1))
    # The final gather (the default) reads the map one scattering back, so fewer photons may do;
    # and the plain gather (Jensen & Christensen's estimate at the gather point) for comparison.
    runs.append(dict(PHOTON_BASE, photons=20000))
    runs.append(dict(PHOTON_BASE, photons=50000, spp=4))
    for extra in ({}, {"photons": 1000000}, {"spp": 8}, {"photons": 1000000, "spp": 4}):
        runs.append(dict(PHOTON_BASE, final_gather=False, **extra))
    # The final gather's far ends lit by the photon map alone (render.final_gather_direct).
    for extra in ({}, {"spp": 4}, {"spp": 8}, {"photons": 500000, "spp": 4}):
        runs.append(dict(PHOTON_BASE, direct_by_photons=True, **extra))
    # The sky through the photon map (render.environment_direct "photons": no phase-sampled
    # shadow ray towards it per step; what "auto" picks with a sun and >= 1e5 photons);
    # measured 2-3x less relMSE x CPU time on the sky-lit cloud and smoke at 200k-2M photons
    # (docs/performance.md). The other photon runs set "shadow_rays".
    for extra in ({"spp": 1}, {}, {"spp": 4}, {"photons": 500000}, {"photons": 500000, "spp": 4},
                  {"photons": 1000000, "spp": 4}, {"photons": 2000000, "spp": 8},
                  {"photons": 500000, "direct_by_photons": True},
                  # The cheap end of the front (the front's cheapest point was the
                  # 50k-photon, step-2, 1-spp run above with the sky's shadow rays, 1.45x below
                  # Cycles on the smoke).
                  {"photons": 50000, "gather_k": 16, "step": 2.0, "spp": 1},
                  {"photons": 100000, "gather_k": 16, "step": 2.0, "spp": 1},
                  {"photons": 200000, "step": 2.0, "spp": 1},
                  # ... and without the step halving (render.max_subdivisions 0): at step 2 on
                  # the smoke 23% less CPU and 7% less relMSE (50k photons, 1 spp).
                  {"photons": 50000, "gather_k": 16, "step": 2.0, "spp": 1, "max_subdivisions": 0},
                  {"photons": 100000, "gather_k": 16, "step": 2.0, "spp": 1, "max_subdivisions": 0},
                  {"photons": 200000, "step": 2.0, "spp": 1, "max_subdivisions": 0},
                  {"photons": 500000, "spp": 4, "max_subdivisions": 0}):
        runs.append(dict(PHOTON_BASE, env_by_photons=True, **extra))
    # The sun by ratio-tracked shadow rays (render.shadow_cache false; the default is true) at a
    # few points of the front, for comparison.
    for extra in ({"photons": 50000, "gather_k": 16, "step": 2.0, "spp": 1},
                  {"photons": 200000, "step": 2.0, "spp": 1}, {"photons": 500000, "spp": 4},
                  {"photons": 2000000, "spp": 8}):
        runs.append(dict(PHOTON_BASE, env_by_photons=True, shadow_cache=False, **extra))
    # The sky by the final gather's escaped rays (render.environment_direct "final_gather", what
    # "auto" picks below 1e5 photons with a sun, and for sky-only scenes: 7-33% less
    # relMSE at 5-30% less CPU than the sky's shadow rays on these scenes at 20k-50k photons),
    # and at a few points where "photons" is the default, for comparison.
    for extra in ({"photons": 20000}, {"photons": 50000, "spp": 4}, {"photons": 50000, "gather_k": 16,
                  "step": 2.0, "spp": 1}, {}, {"spp": 4}, {"photons": 500000, "spp": 4}):
        runs.append(dict(PHOTON_BASE, env_final_gather=True, **extra))
    return runs


def shortest_of(sweeps):
    """A peer's sweep run --repeat times: each render's row from the first sweep (its image and
    errors) with the shortest wall, render and CPU times any sweep measured for it, as
    measure_ours keeps the shortest of our repeated runs, so that --repeat treats both alike."""
    first = sweeps[0]
    for row in first:
        for other in sweeps[1:]:
            for o in other:
                if o["label"] != row["label"]:
                    continue
                for k in ("wall_s", "render_s", "cpu_s"):
                    if row.get(k, "") != "" and o.get(k, "") != "":
                        row[k] = min(row[k], o[k])
    return first


def path_sweep(config):
    return [1, 4, 16] if config == "ci" else [1, 2, 4, 8, 16, 32, 64, 128, 256, 512]


def peer_sweep(config, peer):
    """Spp values of a peer: enough to span our integrators' times (Mitsuba's are the shortest)."""
    if config == "ci":
        return []
    return [1, 4, 16, 64, 256, 1024] if peer == "mitsuba" else [1, 4, 16, 64, 256]


# ---------------------------------------------------------------------------------------------
# Running and measuring
# ---------------------------------------------------------------------------------------------

def run_child(cmd, env=None, nice=0):
    """Runs cmd; returns (wall s, peak RSS MiB of this child alone (os.wait4), stdout, stderr,
    exit code, CPU s (user + system) of the child)."""
    if nice:
        cmd = ["nice", "-n", str(nice)] + cmd
    outf = open(_tmpname("stdout"), "w+b")
    errf = open(_tmpname("stderr"), "w+b")
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, stdout=outf, stderr=errf, env=env)
    _, status, ru = os.wait4(p.pid, 0)
    wall = time.perf_counter() - t0
    p.returncode = os.waitstatus_to_exitcode(status)
    outf.seek(0)
    errf.seek(0)
    out, err = outf.read().decode(errors="replace"), errf.read().decode(errors="replace")
    outf.close()
    errf.close()
    return wall, ru.ru_maxrss / 1024.0, out, err, p.returncode, ru.ru_utime + ru.ru_stime


_TMP = {"dir": None}


def _tmpname(tag):
    return os.path.join(_TMP["dir"], "child." + tag)


def read_pfm(path):
    with open(path, "rb") as f:
        if f.readline().strip() != b"PF":
            raise ValueError(path + ": not an RGB PFM")
        w, h = (int(v) for v in f.readline().split())
        scale = float(f.readline())
        data = np.fromfile(f, dtype="<f4" if scale < 0 else ">f4", count=w * h * 3)
    return data.reshape(h, w, 3)[::-1].astype(np.float64)


def read_exr(tools, exr, pfm):
    """EXR -> float64 (H, W, 3) array and the header's string attributes."""
    r = subprocess.run([tools["exr_to_pfm"], exr, pfm], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(r.stderr.strip())
    return read_pfm(pfm), json.loads(r.stdout or "{}")


def relmse(img, ref, scale=None):
    """mean over pixels and channels of (img - ref)^2 / (scale^2 + 0.01); scale is ref unless
    given (e.g. the mean of two noisy images compared with each other)."""
    d = img - ref
    s = ref if scale is None else scale
    return float(np.mean(d * d / (s * s + 0.01)))


def errors(img, ref, medium=None):
    """relMSE, RMSE, p99 and the mean ratio over the medium's pixels: `medium`, an (H, W) bool
    mask, or when None those whose reference differs from the background (the median of the
    image's border), so that a bias in the volume is not hidden by the sky around it."""
    if img.shape != ref.shape:
        raise ValueError("image %s against reference %s" % (img.shape, ref.shape))
    d = img - ref
    if medium is None:
        border = np.concatenate([ref[0], ref[-1], ref[:, 0], ref[:, -1]])
        medium = np.any(np.abs(ref - np.median(border, axis=0)) > 0.02, axis=2)
    if not medium.any():
        medium = np.ones(ref.shape[:2], dtype=bool)
    return {"relmse": relmse(img, ref),
            "rmse": float(np.sqrt(np.mean(d * d))),
            "p99": float(np.percentile(np.abs(d), 99)),
            "mean_ratio": float(img[medium].mean() / max(ref[medium].mean(), 1e-30))}


def file_digest(path, h):
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)


def scene_vdbs(scene_path):
    with open(scene_path) as f:
        scene = json.load(f)
    base = os.path.dirname(os.path.abspath(scene_path))
    return scene, [os.path.join(base, v["file"]) for v in scene.get("volumes", [])]


def ours_cmd(tools, scene, res, exr, integrator, spp, photons=None, gather_k=None, step=None,
             seed=1):
    """vdb_photon's render command; an integrator or spp of None is left to the scene (and to
    its defaults)."""
    cmd = [tools["vdb_photon"], "render", scene, "-o", exr]
    if integrator is not None:
        cmd += ["--integrator", integrator]
    if spp is not None:
        cmd += ["--spp", str(spp)]
    cmd += ["--seed", str(seed), "-q", "--set", "camera.resolution=[%d,%d]" % tuple(res)]
    if photons is not None:
        cmd += ["--photons", str(photons)]
    if gather_k is not None:
        cmd += ["--set", "render.gather_k=%d" % gather_k]
    if step is not None:
        cmd += ["--set", "render.step=%g" % step]
    return cmd


def reference_key(version, scene, res, spp, seed=7):
    h = hashlib.sha256()
    file_digest(scene, h)
    for vdb in scene_vdbs(scene)[1]:
        if "#" not in vdb:
            file_digest(vdb, h)
    h.update(version.encode())
    h.update(json.dumps({"res": res, "spp": spp, "seed": seed, "integrator": "path"}).encode())
    return h.hexdigest()[:20]


def reference(tools, cache_dir, name, scene, res, spp, seed=7):
    """The path reference at `spp` and `seed`, rendered once per key; returns the (H, W, 3)
    array."""
    key = reference_key("" if REFS["any_version"] else tools["version"], scene, res, spp, seed)
    pfm = os.path.join(cache_dir, "%s-%s.pfm" % (name, key))
    if os.path.exists(pfm):
        print("  reference: cached %s" % os.path.relpath(pfm), flush=True)
        return read_pfm(pfm)
    exr = pfm[:-4] + ".exr"
    print("  reference: path tracer, %d spp at %dx%d (once; cached by content)..." %
          (spp, res[0], res[1]), flush=True)
    wall, rss, _, err, rc, _ = run_child(ours_cmd(tools, scene, res, exr, "path", spp,
                                                  seed=seed))
    if rc != 0:
        fail(4, "%s: reference render failed (%d): %s" % (name, rc, err.strip()))
    img, _ = read_exr(tools, exr, pfm + ".tmp")
    os.replace(pfm + ".tmp", pfm)
    os.remove(exr)
    print("  reference: %.1f s, %.0f MiB" % (wall, rss), flush=True)
    return img


def load_average():
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:
        return ""


def run_repeated(cmd, repeat=1, nice=0):
    """The shortest wall and CPU times of `repeat` runs of cmd (the same seed, so the same image):
    on a shared machine the minimum is the least disturbed figure. Returns (wall s, CPU s, peak
    RSS MiB, stderr, exit code); stops at the first failing run."""
    wall = cpu = math.inf
    for _ in range(max(1, repeat)):
        w, rss, _, err, rc, c = run_child(cmd, nice=nice)
        if rc != 0:
            return w, c, rss, err, rc
        wall, cpu = min(wall, w), min(cpu, c)
    return wall, cpu, rss, err, rc


def measure_ours(tools, work, name, scene, res, ref, method, params, repeat=1):
    exr = os.path.join(work, "run.exr")
    if method == "photon":
        cmd = ours_cmd(tools, scene, res, exr, "photon", params["spp"], params["photons"],
                       params["gather_k"], params["step"])
        label = "N=%dk k=%d step=%g spp=%d" % (params["photons"] // 1000, params["gather_k"],
                                                params["step"], params["spp"])
        if not params.get("final_gather", True):
            cmd += ["--set", "render.final_gather=false"]
            label += " plain"
        if params.get("direct_by_photons"):
            cmd += ["--set", 'render.final_gather_direct="photons"']
            label += " fg-direct=photons"
        # Each way explicitly (the default "auto" resolves by the scene and the photon count):
        # rows without env=photons or env=final_gather are the sky's shadow rays.
        if params.get("env_by_photons"):
            cmd += ["--set", 'render.environment_direct="photons"']
            label += " env=photons"
        elif params.get("env_final_gather"):
            cmd += ["--set", 'render.environment_direct="final_gather"']
            label += " env=final_gather"
        else:
            cmd += ["--set", 'render.environment_direct="shadow_rays"']
        if "max_subdivisions" in params:
            cmd += ["--set", "render.max_subdivisions=%d" % params["max_subdivisions"]]
            label += " sub=%d" % params["max_subdivisions"]
        # The sun's shadow rays read the shadow cache (render.shadow_cache, the default: 9-35%
        # less CPU at the same relMSE on these scenes) unless a row
        # turns it off. Passed explicitly so that older binaries measure the same thing.
        if params.get("shadow_cache", True):
            cmd += ["--set", "render.shadow_cache=true"]
        else:
            cmd += ["--set", "render.shadow_cache=false"]
            label += " no-shadow-cache"
    else:
        cmd = ours_cmd(tools, scene, res, exr, "path", params["spp"])
        label = "spp=%d" % params["spp"]
    wall, cpu, rss, err, rc = run_repeated(cmd, repeat)
    if rc != 0:
        fail(4, "%s: %s %s failed (%d): %s" % (name, method, label, rc, err.strip()))
    img, attrs = read_exr(tools, exr, os.path.join(work, "run.pfm"))
    render_s = sum(float(attrs.get("vdbp/time_%s_s" % k, 0)) for k in ("photons", "render"))
    row = {"scene": name, "method": method, "label": label, "spp": params["spp"],
           "photons": params.get("photons", ""), "gather_k": params.get("gather_k", ""),
           "photons_stored": int(attrs.get("vdbp/photons_stored", 0)),
           "step": params.get("step", ""), "wall_s": round(wall, 3), "cpu_s": round(cpu, 3),
           "render_s": round(render_s, 3),
           "peak_rss_mib": round(rss, 1), "load_avg": load_average()}
    row.update(errors(img, ref))
    return row


# ---------------------------------------------------------------------------------------------
# Pareto fronts and the summary
# ---------------------------------------------------------------------------------------------

TIME = {"key": "wall_s"}  # the time the fronts, the plot and the summary use (--time)
REFS = {"any_version": False}  # --any-version-references


def pareto(rows):
    """Points (time, relMSE) no other point beats in both, sorted by time."""
    pts = sorted((r[TIME["key"]], r["relmse"]) for r in rows)
    front, best = [], math.inf
    for t, e in pts:
        if e < best:
            front.append((t, e))
            best = e
    return front


def time_at_error(front, e):
    """Log-log interpolation of the time a front needs to reach error e (None outside it)."""
    for (t0, e0), (t1, e1) in zip(front, front[1:]):
        if e1 <= e <= e0:
            if e0 == e1:
                return t0
            a = (math.log(e) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + a * (math.log(t1) - math.log(t0)))
    if front and abs(front[0][1] - e) <= 1e-12 * e:
        return front[0][0]
    return None


def error_at_time(front, t):
    """Log-log interpolation of a front's error at time t (None outside it)."""
    for (t0, e0), (t1, e1) in zip(front, front[1:]):
        if t0 <= t <= t1:
            a = (math.log(t) - math.log(t0)) / (math.log(t1) - math.log(t0)) if t1 > t0 else 0
            return math.exp(math.log(e0) + a * (math.log(e1) - math.log(e0)))
    return None


def path_time_fit(rows, e):
    """Path tracing is unbiased: relMSE ~ c / time once above the reference noise. Fit c on the
    slowest half of the runs and return the time to reach e (an extrapolation)."""
    pts = sorted((r[TIME["key"]], r["relmse"]) for r in rows)
    top = pts[len(pts) // 2:]
    c = math.exp(sum(math.log(t * er) for t, er in top) / len(top))
    return c / e


def reference_noise(scenes, name, path_rows):
    """The reference's own relMSE, from the path runs (relMSE ~ c / spp): every error measured
    against the reference contains it once."""
    c_path = sorted(r["relmse"] * r["spp"] for r in path_rows)[len(path_rows) // 2]
    return c_path / ref_spp_of(scenes, name)


def agreement(runs, ref_noise, photon_best):
    """Whether a peer's image agrees with our reference: an unbiased peer's relMSE keeps falling
    as 1/spp down to the reference noise, so the excess of its highest-spp relMSE over what its
    next run predicts bounds its bias (a floor from units, camera, density scale or its own
    approximations). It is comparable when that floor is under a fifth of the errors compared (the
    photon integrator's lowest) and its mean over the medium is within 2% of ours.
    Returns (agrees, highest run, the run before, predicted relMSE, floor)."""
    hi, lo = runs[-1], runs[-2] if len(runs) > 1 else runs[-1]
    predicted = (lo["relmse"] - ref_noise) * lo["spp"] / hi["spp"] + ref_noise
    floor = max(0.0, hi["relmse"] - predicted)
    agrees = floor < 0.2 * photon_best and abs(hi["mean_ratio"] - 1) < 0.02
    return agrees, hi, lo, predicted, floor


def ref_spp_of(scenes, name):
    return next((s[3] for s in scenes if s[0] == name and s[3]), 1024)


def summarise(scenes, rows):
    lines = []
    for name, _, _, _, _, note in scenes:
        mine = [r for r in rows if r["scene"] == name]
        photon = [r for r in mine if r["method"] == "photon"]
        path = [r for r in mine if r["method"] == "path"]
        if not photon or not path:
            continue
        fp, fq = pareto(photon), pareto(path)
        lines.append("%s (%s)" % (name, note))
        lines.append("  photon front: " + ", ".join("%.2fs:%.2e" % p for p in fp))
        lines.append("  path front:   " + ", ".join("%.2fs:%.2e" % p for p in fq))
        best = min(photon, key=lambda r: r["relmse"])
        lines.append("  photon best relMSE %.3g (%s, %.2f s, peak %.0f MiB); path best %.3g "
                     "(%s, %.2f s)" % (best["relmse"], best["label"], best[TIME["key"]],
                                       best["peak_rss_mib"],
                                       min(r["relmse"] for r in path),
                                       min(path, key=lambda r: r["relmse"])["label"],
                                       min(path, key=lambda r: r["relmse"])[TIME["key"]]))
        # Memory per stored photon: the slope of peak RSS over the stored count (same k, step).
        mem = sorted((r["photons_stored"], r["peak_rss_mib"]) for r in photon
                     if r["gather_k"] == PHOTON_BASE["gather_k"] and r["step"] == PHOTON_BASE["step"])
        if len(mem) >= 2 and mem[-1][0] > mem[0][0]:
            slope = (mem[-1][1] - mem[0][1]) * 1048576.0 / (mem[-1][0] - mem[0][0])
            lines.append("  peak memory %.0f..%.0f MiB for %d..%d stored photons: %.0f bytes per "
                         "stored photon (peak RSS slope)" % (mem[0][1], mem[-1][1], mem[0][0],
                                                              mem[-1][0], slope))
        # Speed-up at equal relMSE, at each photon front point the path front spans (else fitted).
        ups = []
        for t, e in fp:
            tq = time_at_error(fq, e)
            how = "interpolated"
            if tq is None and e < fq[-1][1]:
                tq, how = path_time_fit(path, e), "extrapolated relMSE~1/t"
            if tq is None:
                lines.append("  at relMSE %.3g: the path tracer is already below it at %.2f s "
                             "(photon %.2f s): speed-up < %.2fx" % (e, fq[0][0], t, fq[0][0] / t))
                continue
            lines.append("  at relMSE %.3g: photon %.2f s, path %.2f s (%s): speed-up %.2fx" %
                         (e, t, tq, how, tq / t))
            ups.append((tq / t, e))
        if ups:
            top = max(ups)
            lines.append("  SPEED-UP over path at equal relMSE: best %.2fx (at relMSE %.3g); "
                         "%.2fx at the photon integrator's lowest relMSE %.3g" %
                         (top[0], top[1], ups[-1][0], ups[-1][1]))
        ref_noise = reference_noise(scenes, name, path)
        lines.append("  reference noise: relMSE ~ %.2g (path runs' relMSE x spp / reference "
                     "%d spp)" % (ref_noise, ref_spp_of(scenes, name)))
        for peer in sorted({r["method"] for r in mine} - {"photon", "path"}):
            runs = sorted((r for r in mine if r["method"] == peer), key=lambda r: r["spp"])
            agrees, hi, lo, predicted, floor = agreement(runs, ref_noise, best["relmse"])
            lines.append("  %s agreement at %d spp: relMSE %.3g (noise alone predicts %.3g from "
                         "%d spp; bias floor <= %.2g), mean over the medium %.3f of ours: %s" %
                         (peer, hi["spp"], hi["relmse"], predicted, lo["spp"], floor,
                          hi["mean_ratio"],
                          "agrees" if agrees else "DOES NOT AGREE (not comparable)"))
            fr = pareto(runs)
            ratios = []
            for t, e in fp:
                ep = error_at_time(fr, t)
                if ep is None:
                    lines.append("  %s at %.2f s: outside its runs (%.2f..%.2f s)" %
                                 (peer, t, fr[0][0], fr[-1][0]))
                else:
                    lines.append("  %s at %.2f s: relMSE %.3g vs photon %.3g: photon %.2fx lower"
                                 % (peer, t, ep, e, ep / e))
                    ratios.append((ep / e, t))
            if ratios:
                lines.append("  VS %s at equal time: photon relMSE %.2fx lower at best (%.2f s), "
                             "%.2fx at worst (%.2f s)%s" %
                             (peer.upper(), max(ratios)[0], max(ratios)[1], min(ratios)[0],
                              min(ratios)[1], "" if agrees else " -- NOT COMPARABLE"))
    return lines


def summary(scenes, rows, out):
    """The summary in the chosen time (--time), then its headlines in the other one; written to
    OUT/summary.txt too."""
    key = TIME["key"]
    lines = ["times: %s" % ("wall" if key == "wall_s" else "CPU (user + system)")]
    lines += summarise(scenes, rows)
    other = "cpu_s" if key == "wall_s" else "wall_s"
    if all(isinstance(r.get(other), float) and math.isfinite(r[other]) for r in rows):
        TIME["key"] = other
        lines.append("headlines in %s time:" % ("CPU" if other == "cpu_s" else "wall"))
        lines += [l for l in summarise(scenes, rows)
                  if l.startswith(("  SPEED-UP", "  VS")) or not l.startswith(" ")]
        TIME["key"] = key
    text = "\n".join(lines)
    with open(os.path.join(out, "summary.txt"), "w") as f:
        f.write(text + "\n")
    return text


def plot(scenes, rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = [s[0] for s in scenes if any(r["scene"] == s[0] for r in rows)]
    fig, axes = plt.subplots(1, len(names), figsize=(4.2 * len(names), 3.6), squeeze=False)
    colours = {"photon": "tab:red", "path": "tab:blue", "cycles": "tab:green",
               "mitsuba": "tab:purple"}
    for ax, name in zip(axes[0], names):
        mine = [r for r in rows if r["scene"] == name]
        for method in sorted({r["method"] for r in mine}, key=list(colours).index):
            pts = [r for r in mine if r["method"] == method]
            c = colours.get(method, "black")
            ax.scatter([r[TIME["key"]] for r in pts], [r["relmse"] for r in pts], s=12, color=c,
                       alpha=0.6)
            f = pareto(pts)
            label, style = method, "-"
            ours = [r for r in mine if r["method"] in ("photon", "path")]
            if method not in ("photon", "path") and {"photon", "path"} <= {r["method"] for r in ours}:
                noise = reference_noise(scenes, name, [r for r in ours if r["method"] == "path"])
                best = min(r["relmse"] for r in ours if r["method"] == "photon")
                if not agreement(sorted(pts, key=lambda r: r["spp"]), noise, best)[0]:
                    label, style = method + " (disagrees: not comparable)", "--"
            ax.plot([p[0] for p in f], [p[1] for p in f], style, color=c, label=label)
        ours_path = [r for r in mine if r["method"] == "path"]
        if ours_path:
            ax.axhline(reference_noise(scenes, name, ours_path), color="gray", ls=":", lw=1,
                       label="reference noise")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(name, fontsize=10)
        ax.set_xlabel("wall time (s)" if TIME["key"] == "wall_s" else "CPU time (s)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    axes[0][0].set_ylabel("relMSE vs path reference")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------

def check_outputs(csv_path, png_path, methods):
    """What CTest relies on: the CSV reads back with a finite error for every run of each of
    our methods, and the plot is a PNG. Never a time."""
    with open(csv_path) as f:
        back = list(csv.DictReader(f))
    for m in methods:
        mine = [r for r in back if r["method"] == m]
        if not mine:
            fail(4, "%s: no %s run" % (csv_path, m))
        for r in mine:
            for k in ("relmse", "rmse", "p99", "wall_s", "peak_rss_mib"):
                if not math.isfinite(float(r[k])) or float(r[k]) < 0:
                    fail(4, "%s: %s %s: %s = %s" % (csv_path, m, r["label"], k, r[k]))
    with open(png_path, "rb") as f:
        if f.read(8) != b"\x89PNG\r\n\x1a\n":
            fail(4, "%s: not a PNG" % png_path)


def replot(args):
    with open(args.from_csv) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in ("wall_s", "cpu_s", "relmse", "rmse", "p99", "peak_rss_mib", "mean_ratio"):
            r[k] = float(r[k]) if r.get(k) not in (None, "") else math.nan
        for k in ("photons_stored", "gather_k", "photons", "spp"):
            r[k] = int(r[k]) if r.get(k) not in (None, "") else 0
        r["step"] = float(r["step"]) if r.get("step") not in (None, "") else 0.0
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    known = {s[0]: s for s in scene_list("full", out) + scene_list("ci", out)}
    names = list(dict.fromkeys(r["scene"] for r in rows))
    scenes = [known.get(n, (n, "", None, 0, False, n)) for n in names]
    plot(scenes, rows, os.path.join(out, "bench.png"))
    print(summary(scenes, rows, out))


def write_csv(path, rows, fields):
    """`rows` (dicts) as a CSV with columns `fields`, floats to 6 significant digits; written
    to a temporary file and renamed, so a reader never sees half a file."""
    with open(path + ".tmp", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (("%.6g" % v) if isinstance(v, float) else v) for k, v in r.items()})
    os.replace(path + ".tmp", path)


def select_scenes(scenes, spec):
    """The scenes (tuples whose first item is the name) that --scenes `spec` names, in their
    order; all of them for an empty spec; exit 2 naming any unknown one."""
    if not spec:
        return scenes
    wanted = spec.split(",")
    unknown = set(wanted) - {s[0] for s in scenes}
    if unknown:
        fail(2, "--scenes: unknown %s (have %s)" % (", ".join(sorted(unknown)),
                                                     ", ".join(s[0] for s in scenes)))
    return [s for s in scenes if s[0] in wanted]


def find_tools(args):
    build = os.path.abspath(args.build)
    tools = {"vdb_photon": os.path.join(build, "vdb_photon"),
             "exr_to_pfm": os.path.join(build, "tools", "vdb_photon_exr_to_pfm"),
             "vdb_to_vol": os.path.join(build, "tools", "vdb_photon_vdb_to_vol")}
    for k in ("vdb_photon", "exr_to_pfm"):
        if not os.access(tools[k], os.X_OK):
            fail(3, "%s: not built (cmake --build %s)" % (tools[k], args.build))
    r = subprocess.run([tools["vdb_photon"], "--version"], capture_output=True, text=True)
    tools["version"] = r.stdout + source_version()
    return tools


def source_version():
    """The renderer's sources as git sees them (the tree of src/ at HEAD plus any uncommitted
    change to it), so that a cached reference is not reused after the renderer changed while
    `vdb_photon --version` stayed the same. '' outside a git checkout."""
    try:
        tree = subprocess.run(["git", "-C", ROOT, "rev-parse", "HEAD:src"], capture_output=True,
                              text=True, check=True).stdout.strip()
        diff = subprocess.run(["git", "-C", ROOT, "diff", "HEAD", "--", "src"],
                              capture_output=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return ""
    return "src " + tree + (" + " + hashlib.sha256(diff).hexdigest()[:16] if diff else "")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", choices=["full", "ci"], default="full",
                    help="full: every scene and sweep, peers when installed; ci: the tiny one")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench"),
                    help="bench.csv, bench.png, summary.txt and refs/ (the cached references)")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"),
                    help="the CMake build folder with vdb_photon and tools/")
    ap.add_argument("--scenes", default="", help="comma-separated subset of the scene names")
    ap.add_argument("--resolution", nargs=2, type=int, metavar=("W", "H"),
                    help="render every scene at W x H instead of its benchmark size (96x72): the "
                         "photon pass costs the same at any size, so larger images favour it")
    ap.add_argument("--ref-spp", type=int, default=0,
                    help="the path references' spp instead of each scene's (4096, fireball 16384)")
    ap.add_argument("--peers", default="auto", help="auto | none | cycles,mitsuba")
    ap.add_argument("--methods", default="photon,path", help="which of ours to sweep")
    ap.add_argument("--from-csv", default="",
                    help="no rendering: redo the plot and summary of a bench.csv into --out")
    ap.add_argument("--time", choices=["wall", "cpu"], default="wall",
                    help="the time of the fronts, plot and summary (CPU: user + system of the "
                         "process, steadier on a shared machine)")
    ap.add_argument("--repeat", type=int, default=1,
                    help="run each of ours, and each peer's sweep, N times and keep the shortest "
                         "times (the images are the same: every renderer gets a fixed seed)")
    ap.add_argument("--any-version-references", action="store_true",
                    help="key the cached references by scene and settings only, not by the "
                         "renderer's version: reuse a reference across changes that you know leave "
                         "the path tracer's expected image unchanged (it is unbiased; a new "
                         "reference only redraws its noise)")
    args = ap.parse_args()
    TIME["key"] = args.time + "_s"
    REFS["any_version"] = args.any_version_references

    if args.from_csv:
        replot(args)
        return
    tools = find_tools(args)
    out = os.path.abspath(args.out)
    work = os.path.join(out, "work")
    os.makedirs(work, exist_ok=True)
    os.makedirs(os.path.join(out, "refs"), exist_ok=True)
    _TMP["dir"] = work
    scenes = scene_list(args.config, out)
    scenes = select_scenes(scenes, args.scenes)
    if args.resolution or args.ref_spp:
        if args.resolution and min(args.resolution) < 1:
            fail(2, "--resolution %d %d: both must be at least 1" % tuple(args.resolution))
        if args.ref_spp < 0:
            fail(2, "--ref-spp %d: must be at least 1" % args.ref_spp)
        scenes = [(n, p, tuple(args.resolution) if args.resolution else res, args.ref_spp or spp, ok, note)
                  for n, p, res, spp, ok, note in scenes]
    peers = [] if args.config == "ci" or args.peers == "none" else \
        bench_peers.available(args.peers, out)
    methods = [m for m in args.methods.split(",") if m]
    print("bench_error: %d scene(s), ours: %s, peers: %s; load average %s" %
          (len(scenes), ", ".join(methods), ", ".join(p.name for p in peers) or "none",
           load_average()), flush=True)

    rows = []
    csv_path = os.path.join(out, "bench.csv")
    for name, scene, res, ref_spp, peers_ok, note in scenes:
        if not os.path.exists(scene):
            fail(3, "%s: scene not found" % scene)
        print("%s: %s, %dx%d" % (name, note, res[0], res[1]), flush=True)
        ref = reference(tools, os.path.join(out, "refs"), name, scene, res, ref_spp)
        if "path" in methods:
            for spp in path_sweep(args.config):
                rows.append(measure_ours(tools, work, name, scene, res, ref, "path", {"spp": spp},
                                         args.repeat))
                print("  path   %-32s %7.2f s  relMSE %.3e" %
                      (rows[-1]["label"], rows[-1]["wall_s"], rows[-1]["relmse"]), flush=True)
        if "photon" in methods:
            for params in photon_sweep(args.config):
                rows.append(measure_ours(tools, work, name, scene, res, ref, "photon", params,
                                         args.repeat))
                print("  photon %-32s %7.2f s  relMSE %.3e  %5.0f MiB" %
                      (rows[-1]["label"], rows[-1]["wall_s"], rows[-1]["relmse"],
                       rows[-1]["peak_rss_mib"]), flush=True)
        for peer in peers if peers_ok else []:
            sweeps = [peer.sweep(tools, work, name, scene, res, ref, peer_sweep(args.config, peer.name),
                                 run_child, read_exr, errors) for _ in range(max(1, args.repeat))]
            for r in shortest_of(sweeps):
                r["load_avg"] = load_average()
                rows.append(r)
                print("  %-6s %-32s %7.2f s  relMSE %.3e  mean/ref %.3f" %
                      (peer.name, r["label"], r["wall_s"], r["relmse"], r["mean_ratio"]),
                      flush=True)
        # The CSV is rewritten after every scene, so a cut-off run keeps what it measured.
        write_csv(csv_path, rows, CSV_FIELDS)

    bad = [r for r in rows if not all(math.isfinite(r[k]) for k in ("relmse", "rmse", "p99"))]
    if bad:
        fail(4, "non-finite error in %d run(s), e.g. %s %s" % (len(bad), bad[0]["scene"],
                                                               bad[0]["label"]))
    plot(scenes, rows, os.path.join(out, "bench.png"))
    print("\n" + summary(scenes, rows, out))
    check_outputs(csv_path, os.path.join(out, "bench.png"), methods)
    print("\nwrote %s, %s, %s" % (csv_path, os.path.join(out, "bench.png"),
                                  os.path.join(out, "summary.txt")))
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
