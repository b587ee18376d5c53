#!/usr/bin/env python3
"""vdb_photon --integrator single against OpenVDB's vdb_render.

For each scene (the cloud sample, and the Blender smoke of ../shared/vdb when present, built as
tools/bench_error.py builds its smoke_a50) it renders two variants:

  full     the scene as it is (HG phase, sun + sky): `--integrator single` against our path
           tracer limited to one scattering event (`--integrator path --max-depth 1`), the
           reference, to show that both estimate the same image;
  matched  what vdb_render can render: the same grid, camera, resolution and the first
           directional light, isotropic phase (g = 0), no sky (black background). vdb_render's
           light colour is then E/(4 pi), its absorb/scatter the scene's sigma_a/sigma_s times the
           density scale times the voxel size (vdb_render's coefficients are per voxel), and its
           -gain 0 (its default 0.2 brightens shadows to imitate multiple scattering). Ours and
           vdb_render are timed here, interleaved, several times; both images are compared with
           the matched path reference.

Ours also runs the matched scene at 1 spp with coarser marching (steps of 2 and 4 voxels, no
halving: the documented render.step and render.max_subdivisions), the way vdb_render's own steps
trade error for time; the target's comparison at equal error takes the cheapest of our runs whose
relMSE is at most vdb_render's (--no-coarse leaves them out).

Every run is one process (wall time, CPU time = user + system from os.wait4); the machine is
shared, so each timed configuration runs --repeat times, interleaved with the others, and the
summary gives the minimum and the median. The time ratio is ours / vdb_render's. Errors:

    relMSE = mean over pixels and channels of (x - ref)^2 / (ref^2 + 0.01)   (as bench_error.py)

The reference is rendered as two halves with different seeds and cached in OUT/refs under a key
of the scene's and VDB's bytes, the binary's version and src/'s git tree; the two halves give
its own noise (relMSE between them / 4), which every error against it contains once.

    tools/bench_single.py                   # full: out/bench_single/bench_single.csv, summary.txt
    tools/bench_single.py --config ci       # the tiny one CTest runs (bench_single_smoke)
    tools/bench_single.py --scenes cloud --repeat 9

Needs Python 3 with numpy, the built vdb_photon and vdb_photon_exr_to_pfm, and vdb_render
(Debian libopenvdb-tools; tools/bench_setup.sh installs it). Exit codes: 0 ok, 2 usage, 3 bad
input (missing binary or scene), 4 a render failed, 77 vdb_render is not installed (CTest: skip).
"""
import argparse
import csv
import hashlib
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import bench_error as be  # noqa: E402  (run_child, read_exr, errors, smoke scene, versions)

EXIT_NO_VDB_RENDER = 77
CSV_FIELDS = ["scene", "variant", "method", "label", "spp", "step", "shadow_step", "round",
              "wall_s", "cpu_s", "render_s", "peak_rss_mib", "relmse", "rmse", "p99",
              "mean_ratio", "load_avg"]

# vdb_render's own defaults (openvdb/tools/RayTracer.h, VolumeRender): primary step 1 voxel,
# shadow step 3 voxels, density and transmittance cutoff 0.005. "fine" shows where its image
# goes as its steps shrink (its bias is discretisation: a shadow step of 3 voxels misses
# extinction, and both rays stop at |T|^2 < cutoff).
VDB_RENDER_CONFIGS = {
    "default": {"step": 1.0, "shadow_step": 3.0, "cutoff": 0.005},
    "fine": {"step": 0.5, "shadow_step": 0.5, "cutoff": 1e-5},
}


def fail(code, msg):
    print("bench_single: " + msg, file=sys.stderr)
    sys.exit(code)


# ---------------------------------------------------------------------------------------------
# Scenes
# ---------------------------------------------------------------------------------------------

def scene_list(config, out_dir):
    """[(name, scene path, resolution, note)]."""
    cloud = os.path.join(ROOT, "vdb_samples", "cloud.json")
    if config == "ci":
        return [("cloud_tiny", cloud, (48, 36), "cloud sample at 48x36")]
    scenes = [("cloud", cloud, (320, 240), "sample cloud, albedo 0.989, g 0.3, sun + sky")]
    vdb = os.path.join(be.SHARED_VDB, "blender_fire_a", "fluid_data_0050.vdb")
    if os.path.exists(vdb):
        path = os.path.join(out_dir, "scenes", "smoke_a50.json")
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "w") as f:
            json.dump(be.smoke_scene_json(vdb), f, indent=1)
        scenes.append(("smoke_a50", path, (320, 240),
                       "Blender Mantaflow smoke frame 50, albedo 0.95, g 0.3, sun + sky"))
    return scenes


def voxel_size(tools, vdb, grid):
    """The grid's voxel size from `vdb_photon info` (columns separated by two spaces)."""
    r = subprocess.run([tools["vdb_photon"], "info", vdb], capture_output=True, text=True)
    if r.returncode != 0:
        raise ValueError("%s: vdb_photon info failed: %s" % (vdb, r.stderr.strip()))
    for line in r.stdout.splitlines():
        cols = re.split(r"\s{2,}", line.strip())
        if len(cols) > 4 and cols[0] == grid:
            return float(cols[3])
    raise ValueError("%s: no grid '%s'" % (vdb, grid))


def rgb(v):
    return [float(v)] * 3 if isinstance(v, (int, float)) else [float(x) for x in v]


def translate(tools, scene_path, work, name, res):
    """The matched scene (ours) and vdb_render's arguments for it, or (None, reason)."""
    with open(scene_path) as f:
        scene = json.load(f)
    base = os.path.dirname(os.path.abspath(scene_path))
    vols = scene.get("volumes", [])
    if len(vols) != 1:
        return None, "vdb_render renders one volume (the scene has %d)" % len(vols)
    vol = dict(vols[0])
    if "emission" in vol or "transform" in vol or scene.get("surfaces"):
        return None, "emission, a volume transform and surfaces are not translated"
    suns = [l for l in scene.get("lights", []) if l.get("type") == "directional"]
    if not suns:
        return None, "vdb_render has one directional light; the scene has none"
    if "#" in vol["file"]:
        return None, "frame patterns are not translated"
    vdb = os.path.join(base, vol["file"])
    grid = vol.get("density_grid", "density")
    vs = voxel_size(tools, vdb, grid)
    cam = scene.get("camera", {})
    pos = cam.get("position", [0, 0, 5])
    look = cam.get("look_at", [0, 0, 0])
    up = cam.get("up", [0, 1, 0])
    vfov = float(cam.get("fov", 40))
    sun = suns[0]
    direction = np.array(sun.get("direction", [0, -1, 0]), dtype=float)
    direction /= np.linalg.norm(direction)
    E = rgb(sun.get("irradiance", 1.0))

    # Ours: the same grid, camera and sun; g = 0, no other light (so a black background).
    matched = dict(scene)
    vol["file"] = vdb
    vol["phase_g"] = 0.0
    matched["volumes"] = [vol]
    matched["lights"] = [sun]
    matched["camera"] = dict(cam, resolution=list(res))
    path = os.path.join(work, "..", "scenes", name + "_matched.json")
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as f:
        json.dump(matched, f, indent=1)

    # vdb_render: its aperture is the horizontal frame width (tan(hfov/2) = aperture / 2 focal);
    # ours is a vertical field of view.
    focal = 50.0
    aperture = 2 * focal * math.tan(math.radians(vfov) / 2) * res[0] / res[1]
    scale = float(vol.get("density_scale", 1.0)) * vs
    sa = [scale * c for c in rgb(vol.get("sigma_a", 0.1))]
    ss = [scale * c for c in rgb(vol.get("sigma_s", 1.0))]
    light = list(-direction) + [e / (4 * math.pi) for e in E]  # towards the light; E * p_iso
    fmt = lambda v: ",".join("%.9g" % x for x in v)
    args = [vdb, None, "-name", grid, "-res", "%dx%d" % res, "-camera", "persp",
            "-translate", fmt(pos), "-lookat", fmt(look), "-up", fmt(up),
            "-focal", "%.9g" % focal, "-aperture", "%.9g" % aperture,
            "-absorb", fmt(sa), "-scatter", fmt(ss), "-light", fmt(light), "-gain", "0",
            "-cpus", "0", "-v"]
    return {"scene": os.path.abspath(path), "vdb_args": args, "voxel": vs,
            "note": "voxel %.6g, absorb %s, scatter %s per voxel, light %s" %
                    (vs, fmt(sa), fmt(ss), fmt(light))}, ""


# ---------------------------------------------------------------------------------------------
# Runs
# ---------------------------------------------------------------------------------------------

OURS_SET = []  # --set KEY=VALUE for every single-scattering run of ours (not the references)


def ours_single_cmd(tools, scene, res, exr, spp, step=None, subdivisions=None):
    cmd = be.ours_cmd(tools, scene, res, exr, "single", spp, seed=1)
    for kv in OURS_SET:
        cmd += ["--set", kv]
    if step is not None:
        cmd += ["--set", "render.step=%g" % step]
    if subdivisions is not None:
        cmd += ["--set", "render.max_subdivisions=%d" % subdivisions]
    return cmd


def vdb_render_cmd(tools, args, exr, cfg):
    c = VDB_RENDER_CONFIGS[cfg]
    cmd = [tools["vdb_render"]] + [exr if a is None else a for a in args]
    return cmd + ["-step", "%g" % c["step"], "-shadowstep", "%g" % c["shadow_step"],
                  "-cutoff", "%g" % c["cutoff"]]


def vdb_render_seconds(text):
    """The ray-tracing time vdb_render -v prints ("ray-tracing ...", "...completed in X sec")."""
    m = re.search(r"ray-tracing[^\n]*\n[^\n]*completed in ([0-9.eE+-]+) sec", text)
    return float(m.group(1)) if m else math.nan


def run_once(tools, work, run):
    """One timed run: {wall_s, cpu_s, render_s, peak_rss_mib} and the image."""
    exr = os.path.join(work, "run.exr")
    if os.path.exists(exr):
        os.remove(exr)
    cmd = run["cmd"](exr)
    env = dict(os.environ, **run["env"]) if run.get("env") else None
    wall, rss, out, err, rc, cpu = be.run_child(cmd, env=env)
    if rc != 0 or not os.path.exists(exr):
        fail(4, "%s %s %s failed (%d): %s" % (run["scene"], run["variant"], run["label"], rc,
                                             (err or out).strip()[-500:]))
    img, attrs = be.read_exr(tools, exr, os.path.join(work, "run.pfm"))
    if run["method"] == "vdb_render":
        render_s = vdb_render_seconds(out + err)
    else:
        render_s = sum(float(attrs.get("vdbp/time_%s_s" % k, 0)) for k in ("photons", "render"))
    return {"wall_s": wall, "cpu_s": cpu, "render_s": render_s, "peak_rss_mib": rss}, img


def reference_key(tools, scene, res, spp):
    h = hashlib.sha256()
    be.file_digest(scene, h)
    for vdb in be.scene_vdbs(scene)[1]:
        if "#" not in vdb:
            be.file_digest(vdb, h)
    h.update(tools["version"].encode())
    h.update(json.dumps({"res": res, "spp": spp, "seeds": [7, 8], "integrator": "path",
                         "max_depth": 1}).encode())
    return h.hexdigest()[:20]


def reference(tools, cache, work, name, scene, res, spp):
    """`--integrator path --max-depth 1` at spp (two halves, seeds 7 and 8), cached by content.
    Returns (image, its own relMSE noise)."""
    key = reference_key(tools, scene, res, spp)
    pfm = os.path.join(cache, "%s-%s.pfm" % (name, key))
    meta = pfm[:-4] + ".json"
    if os.path.exists(pfm) and os.path.exists(meta):
        with open(meta) as f:
            noise = json.load(f)["noise_relmse"]
        print("  reference %s: cached %s (noise %.2g)" % (name, os.path.relpath(pfm), noise),
              flush=True)
        return be.read_pfm(pfm), noise
    print("  reference %s: path --max-depth 1, %d spp at %dx%d (2 x %d; rendered once, then "
          "cached)..." %
          (name, spp, res[0], res[1], spp // 2), flush=True)
    halves, wall = [], 0.0
    for seed in (7, 8):
        exr = os.path.join(work, "ref.exr")
        cmd = be.ours_cmd(tools, scene, res, exr, "path", max(1, spp // 2), seed=seed)
        w, _, _, err, rc, _ = be.run_child(cmd + ["--max-depth", "1"], nice=5)
        if rc != 0:
            fail(4, "%s: reference render failed (%d): %s" % (name, rc, err.strip()))
        halves.append(be.read_exr(tools, exr, os.path.join(work, "ref.pfm"))[0])
        wall += w
    a, b = halves
    ref = 0.5 * (a + b)
    # Each half has relMSE noise v against the truth, so relMSE(a, b) ~ 2v and their mean v/2.
    noise = float(np.mean((a - b) ** 2 / (ref * ref + 0.01))) / 4
    write_pfm(pfm + ".tmp", ref)
    os.replace(pfm + ".tmp", pfm)
    with open(meta, "w") as f:
        json.dump({"noise_relmse": noise, "spp": spp, "res": res, "scene": scene}, f)
    print("  reference %s: %.1f s, noise relMSE %.2g" % (name, wall, noise), flush=True)
    return ref, noise


def write_pfm(path, img):
    h, w, _ = img.shape
    with open(path, "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (w, h))
        img[::-1].astype("<f4").tofile(f)


# ---------------------------------------------------------------------------------------------
# Summary
# ---------------------------------------------------------------------------------------------

def stats(rows, key):
    v = [r[key] for r in rows if isinstance(r[key], float) and math.isfinite(r[key])]
    return (min(v), statistics.median(v)) if v else (math.nan, math.nan)


def agreement(runs, noise):
    """relMSE against the reference falls as c/spp + noise for an unbiased estimate of the same
    image: the excess of the highest-spp run over what the one before predicts bounds a bias
    (a floor). Agrees when that floor is under the larger of the reference noise and a tenth of
    the run's relMSE, and the mean over the medium is within 1%."""
    runs = sorted(runs, key=lambda r: r["spp"])
    hi, lo = runs[-1], runs[-2] if len(runs) > 1 else runs[-1]
    predicted = max(lo["relmse"] - noise, 0.0) * lo["spp"] / hi["spp"] + noise
    floor = max(0.0, hi["relmse"] - predicted)
    ok = floor <= max(noise, 0.1 * hi["relmse"]) and abs(hi["mean_ratio"] - 1) < 0.01
    return ok, hi, lo, predicted, floor


def summarise(scenes, rows, meta, target=1.5):
    lines = []
    verdicts = []
    for name, _, res, note in scenes:
        mine = [r for r in rows if r["scene"] == name]
        if not mine:
            continue
        m = meta[name]
        lines.append("%s (%s), %dx%d, load average %s..%s" %
                     (name, note, res[0], res[1], min(r["load_avg"] for r in mine),
                      max(r["load_avg"] for r in mine)))
        lines.append("  reference: path --max-depth 1, %d spp; its noise relMSE %.2g (full), "
                     "%.2g (matched)" % (m["ref_spp"], m["noise"]["full"],
                                         m["noise"].get("matched", math.nan)))
        if m.get("translation"):
            lines.append("  vdb_render: " + m["translation"])
        groups = {}
        for r in mine:
            groups.setdefault((r["variant"], r["method"], r["label"]), []).append(r)
        for (variant, method, label), rs in sorted(groups.items()):
            wmin, wmed = stats(rs, "wall_s")
            cmin, cmed = stats(rs, "cpu_s")
            rmin, rmed = stats(rs, "render_s")
            r0 = rs[0]
            lines.append("  %-7s %-10s %-28s x%d  wall %6.3f / %6.3f s  CPU %6.3f / %6.3f s  "
                         "render %6.3f s  relMSE %.3g  mean/ref %.4f" %
                         (variant, method, label, len(rs), wmin, wmed, cmin, cmed, rmed,
                          r0["relmse"], r0["mean_ratio"]))
        full_single = [g[0] for k, g in groups.items() if k[0] == "full" and k[1] == "single"]
        if len(full_single) >= 2:
            ok, hi, lo, pred, floor = agreement(full_single, m["noise"]["full"])
            lines.append("  single vs path --max-depth 1 (full scene): relMSE %.3g at %d spp, "
                         "noise alone predicts %.3g from %d spp (bias floor <= %.2g), mean over "
                         "the medium %.4f of the reference: %s" %
                         (hi["relmse"], hi["spp"], pred, lo["spp"], floor, hi["mean_ratio"],
                          "AGREES" if ok else "DOES NOT AGREE"))
        vdb = groups.get(("matched", "vdb_render", "default"))
        if not vdb:
            continue
        vw, vwm = stats(vdb, "wall_s")
        vc, vcm = stats(vdb, "cpu_s")
        for (variant, method, label), rs in sorted(groups.items()):
            if method != "single" or variant not in ("matched", "full") or \
                    len(rs) < min(len(vdb), 2):
                continue
            ow, owm = stats(rs, "wall_s")
            oc, ocm = stats(rs, "cpu_s")
            ratios = (ow / vw, owm / vwm, oc / vc, ocm / vcm)
            lines.append("  TIME RATIO %s single %s / vdb_render default: wall min %.2fx, median "
                         "%.2fx; CPU min %.2fx, median %.2fx (relMSE %.3g vs vdb_render's %.3g)%s"
                         % (variant, label, ratios[0], ratios[1], ratios[2], ratios[3],
                            rs[0]["relmse"], vdb[0]["relmse"],
                            "" if variant == "matched" else " (ours with sun + sky)"))
        # The target: the cheapest single run of the matched scene (default or coarser steps)
        # whose relMSE is at most vdb_render's (equal or lower error), by median CPU time.
        better = [g for k, g in groups.items() if k[0] == "matched" and k[1] == "single"
                  and "sandbox" not in k[2] and g[0]["relmse"] <= vdb[0]["relmse"]]
        if better:
            g = min(better, key=lambda g: stats(g, "cpu_s")[1])
            rw, rc = stats(g, "wall_s")[1] / vwm, stats(g, "cpu_s")[1] / vcm
            met = max(rw, rc) <= target
            lines.append("  AT EQUAL ERROR: single %s (relMSE %.3g <= vdb_render's %.3g) takes "
                         "%.2fx vdb_render's median wall time, %.2fx its median CPU time: "
                         "<= %.1fx %s" % (g[0]["label"], g[0]["relmse"], vdb[0]["relmse"], rw, rc,
                                          target, "MET" if met else "NOT MET"))
            verdicts.append((name, g[0]["label"], met, (rw, rc)))
        else:
            lines.append("  AT EQUAL ERROR: no single run reached vdb_render's relMSE %.3g"
                         % vdb[0]["relmse"])
            verdicts.append((name, "none", False, (math.nan, math.nan)))
        # Against vdb_render's fine settings (its error shrinks, its time grows): ours at the
        # same relMSE, interpolated from the two lowest default spp (relMSE ~ noise + c/spp,
        # CPU time ~ a + b*spp).
        fine = groups.get(("matched", "vdb_render", "fine"))
        runs = sorted((g for k, g in groups.items() if k[0] == "matched" and k[1] == "single"
                       and "sandbox" not in k[2] and "step" not in k[2]),
                      key=lambda g: g[0]["spp"])
        noise = m["noise"].get("matched", 0.0)
        if fine and len(runs) >= 2 and fine[0]["relmse"] > noise:
            (r1, r2) = runs[0], runs[1]
            s1, s2 = r1[0]["spp"], r2[0]["spp"]
            c = max(r1[0]["relmse"] - noise, 0.0) * s1
            spp_needed = c / (fine[0]["relmse"] - noise)
            t1, t2 = stats(r1, "cpu_s")[1], stats(r2, "cpu_s")[1]
            b = (t2 - t1) / (s2 - s1)
            t_needed = t1 + b * (spp_needed - s1)
            lines.append("  vs vdb_render fine (relMSE %.3g, mean/ref %.3f, %.2f CPU s): single "
                         "reaches that relMSE at ~%.2g spp, ~%.2f CPU s (interpolated): %.2fx" %
                         (fine[0]["relmse"], fine[0]["mean_ratio"], stats(fine, "cpu_s")[1],
                          spp_needed, t_needed, t_needed / stats(fine, "cpu_s")[1]))
    return lines, verdicts


def write_csv(path, rows):
    be.write_csv(path, rows, CSV_FIELDS)


def check_outputs(csv_path):
    """What CTest relies on: every run read back with finite errors and times. Never a time."""
    with open(csv_path) as f:
        back = list(csv.DictReader(f))
    for method in ("single", "vdb_render"):
        if not any(r["method"] == method for r in back):
            fail(4, "%s: no %s run" % (csv_path, method))
    for r in back:
        for k in ("relmse", "rmse", "p99", "wall_s", "cpu_s", "mean_ratio"):
            if not math.isfinite(float(r[k])) or float(r[k]) < 0:
                fail(4, "%s: %s %s: %s = %s" % (csv_path, r["method"], r["label"], k, r[k]))


# ---------------------------------------------------------------------------------------------

def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", choices=["full", "ci"], default="full")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench_single"))
    ap.add_argument("--build", default=os.path.join(ROOT, "build"))
    ap.add_argument("--scenes", default="", help="comma-separated subset of the scene names")
    ap.add_argument("--repeat", type=int, default=0,
                    help="timed runs of each configuration, interleaved [full 5, ci 1]")
    ap.add_argument("--spp", default="", help="spp of the timed single runs [full 1,4; ci 1]")
    ap.add_argument("--ref-spp", type=int, default=0, help="reference spp [full 1024, ci 64]")
    ap.add_argument("--vdb-render", default="", help="vdb_render binary [PATH]")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scene setting for every single-scattering run of ours, e.g. "
                         "render.shadow_cache=true (repeatable; the references keep theirs)")
    ap.add_argument("--no-coarse", action="store_true",
                    help="skip the 1-spp runs at steps of 2 and 4 voxels without halving")
    args = ap.parse_args()
    OURS_SET[:] = args.set
    ci = args.config == "ci"
    repeat = args.repeat or (1 if ci else 5)
    spps = [int(s) for s in args.spp.split(",")] if args.spp else ([1] if ci else [1, 4])
    ref_spp = args.ref_spp or (64 if ci else 1024)
    agree_spp = [] if ci else [16, 64]  # untimed, for the agreement check only
    coarse = [] if ci or args.no_coarse else [(2.0, 0), (4.0, 0)]  # (step voxels, subdivisions)

    vdb_render = args.vdb_render or shutil.which("vdb_render")
    if not vdb_render or not os.access(vdb_render, os.X_OK):
        print("bench_single: vdb_render not found (Debian libopenvdb-tools; tools/bench_setup.sh "
              "installs it): skipped", flush=True)
        sys.exit(EXIT_NO_VDB_RENDER)
    tools = be.find_tools(args)
    tools["vdb_render"] = vdb_render
    vr = subprocess.run([vdb_render, "-version"], capture_output=True, text=True)
    m = re.search(r"library version: (\S+)", vr.stdout + vr.stderr)
    vdb_version = "vdb_render (OpenVDB %s)" % (m.group(1) if m else "?")
    out = os.path.abspath(args.out)
    work = os.path.join(out, "work")
    cache = os.path.join(out, "refs")
    os.makedirs(work, exist_ok=True)
    os.makedirs(cache, exist_ok=True)
    be._TMP["dir"] = work
    scenes = scene_list(args.config, out)
    if args.scenes:
        wanted = args.scenes.split(",")
        unknown = set(wanted) - {s[0] for s in scenes}
        if unknown:
            fail(2, "--scenes: unknown %s (have %s)" % (", ".join(sorted(unknown)),
                                                         ", ".join(s[0] for s in scenes)))
        scenes = [s for s in scenes if s[0] in wanted]
    print("bench_single: %d scene(s), %s, %d timed round(s), single at %s spp; "
          "load average %s" % (len(scenes), vdb_version, repeat, ",".join(map(str, spps)),
                               be.load_average()), flush=True)

    rows, meta = [], {}
    csv_path = os.path.join(out, "bench_single.csv")
    for name, scene, res, note in scenes:
        if not os.path.exists(scene):
            fail(3, "%s: scene not found" % scene)
        print("%s: %s, %dx%d" % (name, note, res[0], res[1]), flush=True)
        tr, why = translate(tools, scene, work, name, res)
        refs = {"full": reference(tools, cache, work, name, scene, res, ref_spp)}
        if tr:
            refs["matched"] = reference(tools, cache, work, name + "_matched", tr["scene"], res,
                                        ref_spp)
        else:
            print("  vdb_render: not translated (%s)" % why, flush=True)
        meta[name] = {"ref_spp": ref_spp, "noise": {k: v[1] for k, v in refs.items()},
                      "translation": tr["note"] if tr else "not translated: " + why}

        def run(variant, method, label, cmd, spp="", step="", shadow="", env=None):
            return {"scene": name, "variant": variant, "method": method, "label": label,
                    "cmd": cmd, "spp": spp, "step": step, "shadow_step": shadow, "env": env}

        timed = []
        for spp in spps:
            if tr:
                timed.append(run("matched", "single", "spp=%d" % spp,
                                 lambda exr, s=spp: ours_single_cmd(tools, tr["scene"], res, exr, s),
                                 spp, 1.0))
            timed.append(run("full", "single", "spp=%d" % spp,
                             lambda exr, s=spp: ours_single_cmd(tools, scene, res, exr, s), spp, 1.0))
        # Coarser marching at 1 spp (documented scene keys, no new code path): larger steps
        # and no halving trade some of our accuracy for time, the way vdb_render's steps do.
        for step, sub in (coarse if tr else []):
            timed.append(run("matched", "single", "spp=1 step=%g sub=%d" % (step, sub),
                             lambda exr, st=step, sb=sub: ours_single_cmd(tools, tr["scene"], res,
                                                                          exr, 1, st, sb),
                             1, step))
        if tr and not ci:
            # For information: without the VDB read sandbox (a child process that reads the
            # file first, io/read_sandbox.h), the start-up cost vdb_render does not have.
            timed.append(run("matched", "single", "spp=%d no-sandbox" % spps[0],
                             lambda exr: ours_single_cmd(tools, tr["scene"], res, exr, spps[0]),
                             spps[0], 1.0, env={"VDBP_NO_SANDBOX": "1"}))
        if tr:
            c = VDB_RENDER_CONFIGS["default"]
            timed.append(run("matched", "vdb_render", "default",
                             lambda exr: vdb_render_cmd(tools, tr["vdb_args"], exr, "default"),
                             1, c["step"], c["shadow_step"]))
        once = [run("full", "single", "spp=%d" % spp,
                    lambda exr, s=spp: ours_single_cmd(tools, scene, res, exr, s), spp, 1.0)
                for spp in agree_spp if spp not in spps]
        if tr and not ci:
            c = VDB_RENDER_CONFIGS["fine"]
            once.append(run("matched", "vdb_render", "fine",
                            lambda exr: vdb_render_cmd(tools, tr["vdb_args"], exr, "fine"),
                            1, c["step"], c["shadow_step"]))
        # Interleaved rounds: every configuration once per round, so that a busy spell on the
        # shared machine hits all of them alike.
        errs = {}
        for rnd in range(repeat):
            for r in timed + (once if rnd == 0 else []):
                t, img = run_once(tools, work, r)
                key = (r["variant"], r["method"], r["label"])
                if key not in errs:  # the same seed, so the same image every round
                    errs[key] = be.errors(img, refs[r["variant"]][0])
                row = {k: v for k, v in r.items() if k not in ("cmd", "env")}
                row.update(t)
                row.update(errs[key])
                row["round"] = rnd
                row["load_avg"] = be.load_average()
                rows.append(row)
                print("  %-7s %-10s %-10s round %d: %6.3f s wall %6.3f s CPU  relMSE %.3e  "
                      "mean/ref %.4f" % (r["variant"], r["method"], r["label"], rnd, t["wall_s"],
                                         t["cpu_s"], row["relmse"], row["mean_ratio"]), flush=True)
        write_csv(csv_path, rows)

    lines, verdicts = summarise(scenes, rows, meta)
    head = ["bench_single: vdb_photon --integrator single against %s; times are whole processes "
            "(wall / CPU = user + system), min / median of the rounds" % vdb_version]
    if verdicts:
        head.append("TARGET (single <= 1.5x vdb_render's time at equal or lower relMSE, matched "
                    "scene, median wall and CPU): %s" %
                    "; ".join("%s: %s (%.2fx wall, %.2fx CPU) %s" %
                              (v[0], v[1], v[3][0], v[3][1], "met" if v[2] else "NOT met")
                              for v in verdicts))
    text = "\n".join(head + lines)
    with open(os.path.join(out, "summary.txt"), "w") as f:
        f.write(text + "\n")
    print("\n" + text)
    check_outputs(csv_path)
    print("\nwrote %s, %s" % (csv_path, os.path.join(out, "summary.txt")))
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
