#!/usr/bin/python3
"""vdb_photon light x medium matrix: the photon integrator at its defaults against the path tracer.

Every row of the matrix is one medium under one light. Per row it renders

  reference   the path tracer at --ref-spp (default 4096) as two halves with seeds 7 and 8,
              cached in OUT/refs by content (bench_error.py's reference(): the scene's and the
              VDB's bytes, the binary's version with src/'s git tree, the settings); the halves
              give the reference's own relMSE noise, relMSE(half a, half b) / 4, which is
              subtracted from every relMSE below (each error against the reference contains it
              once)
  photon      `vdb_photon render SCENE` with nothing set but the resolution and the seed (the
              photon integrator at its defaults: 500k photons, 16 spp, every "auto"), and the
              same at --spp 4
  path        the path tracer at --path-spp (default 16, 64, 256 spp)

and measures for each run the CPU time (user + system of the child, os.wait4; the time unit
here, steadier than wall time on a shared machine), the wall time, the peak RSS and, against
the reference,

    relMSE      mean over pixels and channels of (x - ref)^2 / (ref^2 + 0.01), minus the
                reference's own noise (relmse_net; the raw figure is in relmse)
    mean ratio  mean of x over the medium's pixels / mean of the reference there; the medium's
                pixels are those whose camera ray's transmittance through the medium is below
                0.95 (optical depth above 0.05), from a quick absorbing-only render of the same
                camera and volume (--integrator single); one photon map's ratio carries the
                map's own noise (about 0.6% seed to seed on the smoke), so --seeds N also
                renders the defaults with N - 1 more seeds (untimed) and reports the mean ratio
                over the N maps with its standard error

then the photon integrator's speed-up over the path tracer at equal relMSE:

    speed-up = (CPU time the path tracer needs for the photon run's relMSE) / (its CPU time)

The path tracer is unbiased, so relMSE_net = k / spp and its CPU time is t0 + a * spp (t0 the
start-up: load, majorant grid); that is relMSE = c / (CPU time - t0) with c = k * a. k is the
geometric mean of relMSE_net * spp over the path runs, t0 and a a least-squares line (t0 >= 0)
through their CPU times; the path tracer then needs t0 + a * k / relMSE. A photon relMSE_net
below a tenth of the reference's noise cannot be measured: the speed-up is then given as a lower
bound ("> X", at a tenth of the noise).

Media (coefficients per unit density; sigma_s = albedo * sigma_t, sigma_a = the rest; the
optical depth through the middle is the density integrated along the camera's axis through the
density's centre of mass, times sigma_t):

  smoke   ../shared/vdb/blender_fire_b/fluid_data_0040.vdb, grid density (Blender Mantaflow
          smoke, vorticity 0.3, Z up, world box (0.925,0.875,0.025)..(3.025,3.075,3.925),
          voxel 0.05). Dense: sigma_t 20 (optical depth 1 per voxel at density 1), through the
          middle along the view (y) 0.56 density units -> optical depth 11 (48 vertically,
          along the plume); thin: sigma_t 1.8 -> optical depth 1.0 through the middle.
  cloud   vdb_samples/cloud.vdb (Y up, box (-1.010,-0.490,-0.740)..(0.990,0.781,0.677), voxel
          0.0208). Dense: sigma_t 9.1 (as vdb_samples/cloud.json), along the view (z) 1.10
          -> optical depth 10 (15 along x); thin: sigma_t 0.9 -> 1.0.
  fire    ../shared/vdb/blender_fire_a/fluid_data_0050.vdb: grid density as the smoke, its
          `flame` grid as colour emission ([1, 0.45, 0.12] x 8 x flame; the source term is
          sigma_a * density * that), albedo 0.9 always (emission needs absorption; box
          (0.575,0.525,0.075)..(3.425,3.425,3.925)). Dense: sigma_t 20, along y 0.53 -> optical
          depth 11; thin: sigma_t 1.9 -> 1.0. It glows in every row: under `emission` it is lit
          by nothing else, under `sun` by the sun too.

  A medium's row name is its cache, then `_thin`, `_a<albedo>`, `_g<g>` for what differs from
  its base (dense; albedo 0.99, 0.9 for fire; g 0.6): smoke, smoke_a0.5, smoke_thin_g-0.6, ...
  The factors: albedo 0.5 / 0.9 / 0.99 / 1, phase_g -0.6 / 0 / 0.6 / 0.9, thin / dense.

Lights, placed from the medium's world box in the camera's frame (right r, up u, forward f, the
box's centre c and half sizes hr, hu, hf), the sun and each local light bringing a fluence of 10
to the framed middle before attenuation (a dense medium then reads ~0.5 in the image, the sky ~1):

  sun          directional from above, right and the camera's side (towards it: 0.5r + 0.7u - 0.5f)
  point        outside the box near its lower left front corner (c - 1.25hr r - 0.9hu u - 1.25hf f)
  spot         from above the camera (c + 0.8hu u - 2.5hf f), aimed at the framed middle, the
               cone's radius there 0.6 of the frame's half size: a lit disc on the medium's
               face, its smooth edge (40% of the cone angle) crossing the medium
  quad         an area light beside the box on the right (1.5hr from the centre, 0.3hf behind it),
               2hu x 2hf, facing it, visible: false
  sky          uniform environment, radiance 1, visible
  sky_hidden   uniform environment, radiance 1, visible: false
  emission     fire only: the flame lights its own smoke, no light
  point_sky    point + a dim invisible sky (radiance 0.1)
  sun_sky      sun + a visible blue sky ([0.5, 0.75, 1.25]: vdb_samples/cloud.json's sky
               [0.2, 0.3, 0.5] scaled as its sun 4 is to ours 10)

The camera looks along an axis of the box (the smoke's and fire's +y, the cloud's -z) and is
framed tightly on the medium's middle, so that most pixels see it: the plumes' width, the
cloud's height fill the square (their top and bottom, its ends, are outside the image).

The default matrix is a star around the base medium, smoke dense, albedo 0.99, g 0.6: the base;
albedo 0.5, 0.9, 1 (g 0.6); g -0.6, 0, 0.9 (albedo 0.99); thin; cloud (dense, albedo 0.99, g 0.6);
and fire (dense, albedo 0.9, g 0.6), each under every light (emission only with fire, fire only
under emission and sun): 74 rows. --full is the whole cross product (528 rows). Rows whose cache
is missing (a fresh clone has no ../shared) are skipped with one line saying so.

    tools/bench_matrix.py --build /work/bench-build --out /tmp/matrix-out   # the default star
    tools/bench_matrix.py --media smoke,cloud --lights sun,sky --resolution 16 16 --ref-spp 256
    tools/bench_matrix.py --media 'smoke_a*' --repeat 3
    tools/bench_matrix.py --seeds 4 --any-version-references   # the figures in docs/performance.md
    tools/bench_matrix.py --full --any-version-references

Writes OUT/matrix.csv (one row per run: the photon integrator's and the path tracer's, with the
row's reference noise), OUT/matrix.md (one table: medium, light, speed-up at the defaults and at
4 spp, mean ratio, relMSE, photon CPU time), OUT/scenes/ (every row's scene JSON, to render by
hand), OUT/summary.txt, and prints the summary: the rows whose mean ratio at the defaults is
outside 1 +- 1%, and those below 5x with albedo >= 0.9. The default star at 64x64 takes hours
of CPU time (each reference is 4096 path samples a pixel; the photon run at its defaults ~20 CPU s).

Needs Python 3 with numpy (Debian's /usr/bin/python3), the vdb_photon binary and
vdb_photon_exr_to_pfm (--build, default ROOT/build). Exit codes: 0 ok, 2 usage, 3 bad input
(missing binary), 4 a render failed.
"""
import argparse
import fnmatch
import json
import math
import os
import shutil
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import bench_error as be  # noqa: E402  (run_child, read_exr, errors, reference, find_tools, ...)

be.PROG["name"] = "bench_matrix"
fail = be.fail

CSV_FIELDS = ["medium", "light", "cache", "thickness", "sigma_t", "albedo", "g", "method", "label",
              "spp", "photons_emitted", "photons_stored", "wall_s", "cpu_s", "peak_rss_mib",
              "relmse", "relmse_net", "rmse", "p99", "mean_ratio", "maps", "mean_ratio_maps",
              "mean_ratio_maps_se", "spp_relmse",
              "path_cpu_at_relmse", "speedup", "speedup_bound", "ref_spp", "ref_noise",
              "ref_halves_ratio", "medium_frac", "load_avg"]

SEED = 1                 # every timed run
REF_SEEDS = (7, 8)       # the reference's halves (never the runs' seed)
FLUENCE = 10.0           # what each local light and the sun bring the framed middle
SUN_SKY = [round(c * FLUENCE / 4.0, 4) for c in (0.2, 0.3, 0.5)]  # cloud.json's sky to its sun
MEDIUM_T = 0.95          # a pixel is the medium's when its transmittance is below this


# ---------------------------------------------------------------------------------------------
# Media
# ---------------------------------------------------------------------------------------------

CACHES = {
    # box: the density grid's world box (vdb_photon info); frame: the centre and half size of
    # the square the camera frames; column: density integrated along the view through the
    # density's centre of mass (from the dense grid), which sets the thin sigma_t.
    "smoke": {"file": os.path.join(be.SHARED_VDB, "blender_fire_b", "fluid_data_0040.vdb"),
              "up": (0, 0, 1), "forward": (0, 1, 0),
              "box": ((0.925, 0.875, 0.025), (3.025, 3.075, 3.925)),
              "frame": ((1.975, 1.975, 1.95), 0.95), "column": 0.56,
              "sigma_t": {"dense": 20.0, "thin": 1.8}, "albedo": 0.99, "emission": None},
    "cloud": {"file": os.path.join(ROOT, "vdb_samples", "cloud.vdb"),
              "up": (0, 1, 0), "forward": (0, 0, -1),
              "box": ((-1.0104, -0.4896, -0.7396), (0.9896, 0.7813, 0.6771)),
              "frame": ((-0.01, 0.15, 0.0), 0.6), "column": 1.10,
              "sigma_t": {"dense": 9.1, "thin": 0.9}, "albedo": 0.99, "emission": None},
    "fire": {"file": os.path.join(be.SHARED_VDB, "blender_fire_a", "fluid_data_0050.vdb"),
             "up": (0, 0, 1), "forward": (0, 1, 0),
             "box": ((0.575, 0.525, 0.075), (3.425, 3.425, 3.925)),
             "frame": ((1.975, 1.975, 1.0), 0.65), "column": 0.53,
             "sigma_t": {"dense": 20.0, "thin": 1.9}, "albedo": 0.9,
             "emission": {"grid": "flame", "mode": "color", "color": [1.0, 0.45, 0.12],
                          "scale": 8.0}},
}
ALBEDOS = (0.5, 0.9, 0.99, 1.0)
GS = (-0.6, 0.0, 0.6, 0.9)
BASE_G = 0.6
LIGHTS = ("sun", "point", "spot", "quad", "sky", "sky_hidden", "emission", "point_sky", "sun_sky")


def medium(cache, thickness="dense", albedo=None, g=BASE_G):
    """A medium row: {name, cache, thickness, albedo, g}; albedo None is the cache's base."""
    base = CACHES[cache]["albedo"]
    albedo = base if albedo is None else albedo
    name = cache + ("_thin" if thickness == "thin" else "")
    name += "_a%g" % albedo if albedo != base else ""
    name += "_g%g" % g if g != BASE_G else ""
    return {"name": name, "cache": cache, "thickness": thickness, "albedo": albedo, "g": g}


def star_media():
    out = [medium("smoke")]
    out += [medium("smoke", albedo=a) for a in ALBEDOS if a != CACHES["smoke"]["albedo"]]
    out += [medium("smoke", g=g) for g in GS if g != BASE_G]
    out += [medium("smoke", "thin"), medium("cloud"), medium("fire")]
    return out


def full_media():
    out = []
    for cache in ("smoke", "cloud", "fire"):
        # The fire keeps its albedo (its emission needs absorption; 1 would not glow).
        albedos = (CACHES[cache]["albedo"],) if cache == "fire" else ALBEDOS
        for thickness in ("dense", "thin"):
            for a in albedos:
                for g in GS:
                    out.append(medium(cache, thickness, a, g))
    return out


def light_applies(cache, light):
    """emission only with fire, and fire only under emission and sun."""
    if cache == "fire":
        return light in ("emission", "sun")
    return light != "emission"


# ---------------------------------------------------------------------------------------------
# Scenes: camera and lights from the box
# ---------------------------------------------------------------------------------------------

def unit(v):
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


class Frame:
    """The camera's frame on a cache: right r, up u, forward f (camera to medium), the box's
    centre c and half sizes along them, the framed centre fc and half size s."""

    def __init__(self, spec):
        lo, hi = (np.asarray(p, dtype=float) for p in spec["box"])
        self.u, self.f = unit(spec["up"]), unit(spec["forward"])
        self.r = np.cross(self.f, self.u)
        self.c = 0.5 * (lo + hi)
        half = 0.5 * (hi - lo)
        self.hr, self.hu, self.hf = (float(np.abs(a) @ half) for a in (self.r, self.u, self.f))
        self.fc, self.s = np.asarray(spec["frame"][0], dtype=float), float(spec["frame"][1])

    def at(self, a, b, e):
        """c + a hr r + b hu u + e hf f."""
        return self.c + a * self.hr * self.r + b * self.hu * self.u + e * self.hf * self.f


def vec(v):
    return [round(float(x), 4) for x in v]


def camera(fr):
    dist = 3.0 * max(fr.hr, fr.hu, fr.hf) + fr.hf
    return {"position": vec(fr.fc - dist * fr.f), "look_at": vec(fr.fc), "up": vec(fr.u),
            "fov": round(2.0 * math.degrees(math.atan(fr.s / dist)), 3)}


def quad_solid_angle(corner, eu, ev, p, n=32):
    """Solid angle of the one-sided quad (corner, edges eu, ev, facing eu x ev) seen from p."""
    normal = unit(np.cross(eu, ev))
    area = float(np.linalg.norm(np.cross(eu, ev)))
    t = (np.arange(n) + 0.5) / n
    pts = corner + t[:, None, None] * eu + t[None, :, None] * ev
    d = p - pts
    r2 = np.sum(d * d, axis=2)
    cos = np.maximum(0.0, (d @ normal) / np.sqrt(r2))
    return float(np.sum(cos / r2) * area / (n * n))


def sun_light(fr):
    return {"type": "directional", "direction": vec(-unit(0.5 * fr.r + 0.7 * fr.u - 0.5 * fr.f)),
            "irradiance": FLUENCE}


def point_light(fr):
    p = fr.at(-1.25, -0.9, -1.25)
    return {"type": "point", "position": vec(p),
            "intensity": round(FLUENCE * float(np.sum((p - fr.fc) ** 2)), 4)}


def spot_light(fr):
    p = fr.at(0.0, 0.8, -2.5)
    d = float(np.linalg.norm(fr.fc - p))
    cone = math.degrees(math.atan(0.6 * fr.s / d))
    return {"type": "spot", "position": vec(p), "direction": vec(unit(fr.fc - p)),
            "intensity": round(FLUENCE * d * d, 4), "cone_angle": round(cone, 3),
            "falloff_angle": round(0.4 * cone, 3)}


def quad_light(fr):
    centre = fr.c + 1.5 * fr.hr * fr.r + 0.3 * fr.hf * fr.f
    eu, ev = 2.0 * fr.hu * fr.u, 2.0 * fr.hf * fr.f  # eu x ev along -r: it faces the box
    corner = centre - 0.5 * eu - 0.5 * ev
    omega = quad_solid_angle(corner, eu, ev, fr.fc)
    return {"type": "quad", "corner": vec(corner), "edge_u": vec(eu), "edge_v": vec(ev),
            "radiance": round(FLUENCE / omega, 4), "visible": False}


def sky(radiance, visible):
    return {"type": "environment", "radiance": radiance, "visible": visible}


def lights_for(fr, light):
    return {"sun": lambda: [sun_light(fr)],
            "point": lambda: [point_light(fr)],
            "spot": lambda: [spot_light(fr)],
            "quad": lambda: [quad_light(fr)],
            "sky": lambda: [sky(1.0, True)],
            "sky_hidden": lambda: [sky(1.0, False)],
            "emission": lambda: [],
            "point_sky": lambda: [point_light(fr), sky(0.1, False)],
            "sun_sky": lambda: [sun_light(fr), sky(SUN_SKY, True)]}[light]()


def volume_for(med, absorbing_only=False):
    spec = CACHES[med["cache"]]
    st = spec["sigma_t"][med["thickness"]]
    vol = {"file": spec["file"], "density_grid": "density", "density_scale": 1.0}
    if absorbing_only:
        vol.update({"sigma_a": st, "sigma_s": 0.0, "phase_g": 0.0})
        return vol
    vol.update({"sigma_a": round(st * (1.0 - med["albedo"]), 6),
                "sigma_s": round(st * med["albedo"], 6), "phase_g": med["g"]})
    if spec["emission"]:
        vol["emission"] = dict(spec["emission"])
    return vol


def scene_for(med, light):
    """The row's scene: no render section (the photon integrator runs at its defaults)."""
    fr = Frame(CACHES[med["cache"]])
    return {"comment": "bench_matrix: %s under %s" % (med["name"], light),
            "camera": camera(fr), "volumes": [volume_for(med)], "lights": lights_for(fr, light)}


def mask_scene(med):
    """The same camera and volume, absorbing only, before a white sky: the image is the camera
    rays' transmittance through the medium."""
    fr = Frame(CACHES[med["cache"]])
    return {"comment": "bench_matrix: transmittance of %s" % med["name"],
            "camera": camera(fr), "volumes": [volume_for(med, absorbing_only=True)],
            "lights": [sky(1.0, True)]}


def write_json(path, obj):
    """Written only when the bytes change, so that the references' content keys stay put."""
    text = json.dumps(obj, indent=1, sort_keys=True) + "\n"
    if os.path.exists(path):
        with open(path) as f:
            if f.read() == text:
                return path
    with open(path + ".tmp", "w") as f:
        f.write(text)
    os.replace(path + ".tmp", path)
    return path


# ---------------------------------------------------------------------------------------------
# Measuring a row
# ---------------------------------------------------------------------------------------------

def medium_mask(tools, work, name, scene, res):
    exr = os.path.join(work, "mask.exr")
    cmd = be.ours_cmd(tools, scene, res, exr, "single", 4, seed=SEED)
    _, _, _, err, rc, _ = be.run_child(cmd)
    if rc != 0:
        fail(4, "%s: transmittance render failed (%d): %s" % (name, rc, err.strip()))
    t, _ = be.read_exr(tools, exr, os.path.join(work, "mask.pfm"))
    return t.mean(axis=2) < MEDIUM_T


def reference(tools, refs, name, scene, res, spp, mask):
    """The two halves (cached), their mean, its relMSE noise and the halves' mean ratio over the
    medium."""
    a, b = (be.reference(tools, refs, "%s-h%d" % (name, i), scene, res, spp // 2, seed=s)
            for i, s in enumerate(REF_SEEDS))
    ref = 0.5 * (a + b)
    # Each half's relMSE against the truth is 2v if the mean's is v; relMSE(a, b) ~ 4v.
    noise = be.relmse(a, b, scale=ref) / 4.0
    halves = float(a[mask].mean() / max(b[mask].mean(), 1e-30))
    return ref, noise, halves


def measure(tools, work, row_base, scene, res, ref, mask, method, label, cmd, repeat):
    wall, cpu, rss, err, rc = be.run_repeated(cmd, repeat)
    if rc != 0:
        fail(4, "%s under %s: %s %s failed (%d): %s" % (row_base["medium"], row_base["light"],
                                                        method, label, rc, err.strip()))
    img, attrs = be.read_exr(tools, cmd[cmd.index("-o") + 1], os.path.join(work, "run.pfm"))
    spp = int(float(attrs.get("vdbp/spp", 0))) or ""
    row = dict(row_base, method=method, label=label, spp=spp,
               photons_emitted=attrs.get("vdbp/photons_emitted", ""),
               photons_stored=attrs.get("vdbp/photons_stored", ""),
               wall_s=round(wall, 3), cpu_s=round(cpu, 3), peak_rss_mib=round(rss, 1),
               load_avg=be.load_average())
    row.update(be.errors(img, ref, mask))
    row["relmse_net"] = row["relmse"] - row_base["ref_noise"]
    return row


def path_fit(path_rows):
    """(k, t0, a): relMSE_net = k / spp (geometric mean over the runs above the reference noise)
    and CPU time = t0 + a spp (least squares, t0 >= 0)."""
    ks = [r["relmse_net"] * r["spp"] for r in path_rows if r["relmse_net"] > 0]
    if not ks:
        return None
    k = math.exp(sum(math.log(x) for x in ks) / len(ks))
    n = np.array([float(r["spp"]) for r in path_rows])
    t = np.array([r["cpu_s"] for r in path_rows])
    if len(set(n)) >= 2:
        a, t0 = np.polyfit(n, t, 1)
    else:
        a, t0 = t[0] / n[0], 0.0
    if t0 < 0:
        t0, a = 0.0, float(np.sum(t * n) / np.sum(n * n))
    return k, float(t0), float(a)


def speedup(fit, photon_row, noise):
    """(path CPU s at the photon run's relMSE, speed-up, True when only a lower bound)."""
    if fit is None:
        return math.nan, math.nan, False
    k, t0, a = fit
    e, bound = photon_row["relmse_net"], False
    if e < 0.1 * noise:
        e, bound = 0.1 * noise, True
    t_path = t0 + a * k / e
    return t_path, t_path / photon_row["cpu_s"], bound


def run_row(tools, dirs, med, light, res, args):
    """Every run of one row; returns its CSV rows (photon first)."""
    name = "%s__%s" % (med["name"], light)
    scene = write_json(os.path.join(dirs["scenes"], name + ".json"), scene_for(med, light))
    mscene = write_json(os.path.join(dirs["scenes"], name + ".mask.json"), mask_scene(med))
    mask = medium_mask(tools, dirs["work"], name, mscene, res)
    ref, noise, halves = reference(tools, dirs["refs"], name, scene, res, args.ref_spp, mask)
    spec = CACHES[med["cache"]]
    base = {"medium": med["name"], "light": light, "cache": med["cache"],
            "thickness": med["thickness"], "sigma_t": spec["sigma_t"][med["thickness"]],
            "albedo": med["albedo"], "g": med["g"], "ref_spp": args.ref_spp,
            "ref_noise": noise, "ref_halves_ratio": halves,
            "medium_frac": round(float(mask.mean()), 4)}
    exr = os.path.join(dirs["work"], "run.exr")
    rows = []
    sets = [a for kv in args.photon_set for a in ("--set", kv)]
    defaults = be.ours_cmd(tools, scene, res, exr, None, None, seed=SEED) + sets
    if args.previews:
        defaults += ["--preview", os.path.join(dirs["previews"], name + ".png")]
    rows.append(measure(tools, dirs["work"], base, scene, res, ref, mask, "photon", "defaults",
                        defaults, args.repeat))
    # One photon map's mean ratio carries that map's own noise (its seed-to-seed spread); with
    # --seeds N the defaults also run with seeds SEED + 1 ... SEED + N - 1 (untimed: only their
    # mean ratios count) and the row reports the mean over the N maps and its standard error.
    ratios = [rows[0]["mean_ratio"]]
    for s in range(1, args.seeds):
        cmd = be.ours_cmd(tools, scene, res, exr, None, None, seed=SEED + s) + sets
        ratios.append(measure(tools, dirs["work"], base, scene, res, ref, mask, "photon",
                              "defaults", cmd, 1)["mean_ratio"])
    rows[0]["maps"] = len(ratios)
    rows[0]["mean_ratio_maps"] = float(np.mean(ratios))
    rows[0]["mean_ratio_maps_se"] = (float(np.std(ratios, ddof=1) / math.sqrt(len(ratios)))
                                     if len(ratios) > 1 else "")
    rows.append(measure(tools, dirs["work"], base, scene, res, ref, mask, "photon", "spp=4",
                        be.ours_cmd(tools, scene, res, exr, None, 4, seed=SEED) + sets,
                        args.repeat))
    path = [measure(tools, dirs["work"], base, scene, res, ref, mask, "path", "spp=%d" % spp,
                    be.ours_cmd(tools, scene, res, exr, "path", spp, seed=SEED), args.repeat)
            for spp in args.path_spp]
    for r in path:
        r["spp_relmse"] = r["relmse_net"] * r["spp"]
    fit = path_fit(path)
    for r in rows:
        t_path, up, bound = speedup(fit, r, noise)
        r["path_cpu_at_relmse"] = t_path
        r["speedup"] = up
        r["speedup_bound"] = bound
    return rows + path


# ---------------------------------------------------------------------------------------------
# The table and the summary
# ---------------------------------------------------------------------------------------------

def fmt_up(r):
    if r is None or not math.isfinite(r.get("speedup", math.nan)):
        return "n/a"
    return ("> " if r.get("speedup_bound") else "") + "%.2fx" % r["speedup"]


def fmt_relmse(r):
    """The net relMSE, or a bound when it is within a tenth of the reference's noise."""
    if r["relmse_net"] < 0.1 * r["ref_noise"]:
        return "< %.2g" % (0.1 * r["ref_noise"])
    return "%.3g" % r["relmse_net"]


def fmt_ratio(r):
    """The mean ratio over the row's photon maps, with its standard error when there are two or
    more."""
    if r.get("maps", 1) > 1:
        return "%.4f ± %.4f" % (r["mean_ratio_maps"], r["mean_ratio_maps_se"])
    return "%.4f" % r["mean_ratio"]


def photon_pairs(rows):
    """[(defaults row, 4-spp row)] in the order measured."""
    out = []
    for r in rows:
        if r["method"] == "photon" and r["label"] == "defaults":
            four = next((q for q in rows if q["method"] == "photon" and q["label"] == "spp=4"
                         and q["medium"] == r["medium"] and q["light"] == r["light"]), None)
            out.append((r, four))
    return out


def write_md(path, rows, res, args, version):
    lines = ["# Light x medium matrix: the photon integrator against the path tracer", "",
             "%dx%d, path reference %d spp (two halves; its noise subtracted from every relMSE), "
             "path runs at %s spp, CPU time (user + system) the time unit, --repeat %d; %s." %
             (res[0], res[1], args.ref_spp, ", ".join(str(s) for s in args.path_spp), args.repeat,
              version.splitlines()[0] if version else "vdb_photon"), "",
             "Speed-up: the path tracer's CPU time for the photon run's relMSE over the photon "
             "run's; mean ratio: photon / reference over the medium's pixels; relMSE and mean "
             "ratio at the defaults (over %d photon map%s, ± its standard error)." %
             (args.seeds, "s" if args.seeds > 1 else "") +
             ("" if not args.photon_set else " Photon runs with --set " +
              ", --set ".join(args.photon_set) + "."), "",
             "| medium | light | speed-up (defaults) | speed-up (4 spp) | mean ratio | relMSE | "
             "photon CPU s |",
             "|---|---|---:|---:|---:|---:|---:|"]
    for d, four in photon_pairs(rows):
        lines.append("| %s | %s | %s | %s | %s | %s | %.2f |" %
                     (d["medium"], d["light"], fmt_up(d), fmt_up(four), fmt_ratio(d),
                      fmt_relmse(d), d["cpu_s"]))
    with open(path + ".tmp", "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(path + ".tmp", path)


def summary(rows):
    pairs = photon_pairs(rows)
    lines = []
    off = [(d, f) for d, f in pairs if abs(d.get("mean_ratio_maps", d["mean_ratio"]) - 1.0) > 0.01]
    lines.append("mean ratio outside 1 +- 1%% at the defaults: %d of %d row(s)" %
                 (len(off), len(pairs)))
    for d, f in off:
        lines.append("  %-18s %-10s %s (4 spp %s; reference halves %.4f)" %
                     (d["medium"], d["light"], fmt_ratio(d),
                      "%.4f" % f["mean_ratio"] if f else "n/a", d["ref_halves_ratio"]))
    slow = [(d, f) for d, f in pairs if d["albedo"] >= 0.9 and
            not (d.get("speedup", math.nan) >= 5.0)]
    lines.append("below 5x over path at equal relMSE (defaults) with albedo >= 0.9: %d of %d "
                 "row(s)" % (len(slow), sum(1 for d, _ in pairs if d["albedo"] >= 0.9)))
    for d, f in slow:
        lines.append("  %-18s %-10s %s (4 spp %s), relMSE %s, %.1f CPU s" %
                     (d["medium"], d["light"], fmt_up(d), fmt_up(f), fmt_relmse(d), d["cpu_s"]))
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------

def select(items, spec, what, wider):
    """The items (dicts with "name", or names) whose name matches one of the comma-separated
    names or fnmatch patterns in spec; all for an empty spec. Exit 2 naming a name or pattern
    that matches nothing (and whether --full has it)."""
    if not spec:
        return items
    name = (lambda it: it["name"]) if items and isinstance(items[0], dict) else (lambda it: it)
    wanted = [w for w in spec.split(",") if w]
    for w in wanted:
        if not any(fnmatch.fnmatchcase(name(it), w) for it in items):
            hint = " (in --full)" if any(fnmatch.fnmatchcase(x, w) for x in wider) else ""
            fail(2, "%s: %s matches no row%s (have %s)" % (what, w, hint,
                                                           ", ".join(name(it) for it in items)))
    return [it for it in items if any(fnmatch.fnmatchcase(name(it), w) for w in wanted)]


def parse_args():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench_matrix"),
                    help="matrix.csv, matrix.md, summary.txt, scenes/ and refs/ (the cached "
                         "references)")
    ap.add_argument("--build", default=os.path.join(ROOT, "build"),
                    help="the CMake build folder with vdb_photon and tools/")
    ap.add_argument("--full", action="store_true",
                    help="the whole cross product of media and lights instead of the star")
    ap.add_argument("--media", default="", help="comma-separated medium row names or patterns "
                    "(smoke,cloud,'smoke_a*')")
    ap.add_argument("--lights", default="", help="comma-separated light names (%s)" %
                    ", ".join(LIGHTS))
    ap.add_argument("--resolution", nargs=2, type=int, default=[64, 64], metavar=("W", "H"))
    ap.add_argument("--ref-spp", type=int, default=4096,
                    help="the path reference's spp (two halves of half of it)")
    ap.add_argument("--path-spp", default="16,64,256",
                    help="the path tracer's timed runs (relMSE = c / CPU time is fitted on them)")
    ap.add_argument("--seeds", type=int, default=1,
                    help="photon maps (seeds) behind each row's mean ratio at the defaults; the "
                         "times and relMSE are the first's")
    ap.add_argument("--repeat", type=int, default=1,
                    help="run each timed render N times and keep the shortest times")
    ap.add_argument("--any-version-references", action="store_true",
                    help="key the cached references by scene and settings only, not by the "
                         "renderer's version (as bench_error.py's)")
    ap.add_argument("--photon-set", action="append", default=[], metavar="KEY=VALUE",
                    help="a scene setting for the photon runs only (vdb_photon --set), e.g. "
                         "render.final_gather=true, to measure a rule against its alternative; "
                         "repeatable")
    ap.add_argument("--previews", action="store_true",
                    help="also write each photon run's preview PNG to OUT/previews/")
    args = ap.parse_args()
    if min(args.resolution) < 1:
        fail(2, "--resolution %d %d: both must be at least 1" % tuple(args.resolution))
    if args.ref_spp < 2:
        fail(2, "--ref-spp %d: must be at least 2 (two halves)" % args.ref_spp)
    if args.repeat < 1:
        fail(2, "--repeat %d: must be at least 1" % args.repeat)
    if args.seeds < 1:
        fail(2, "--seeds %d: must be at least 1" % args.seeds)
    try:
        args.path_spp = sorted({int(s) for s in args.path_spp.split(",") if s})
    except ValueError:
        fail(2, "--path-spp %s: expected comma-separated integers" % args.path_spp)
    if not args.path_spp or args.path_spp[0] < 1:
        fail(2, "--path-spp: at least one value, each at least 1")
    return args


def main():
    args = parse_args()
    be.REFS["any_version"] = args.any_version_references
    every = full_media()
    media = select(every if args.full else star_media(), args.media, "--media",
                   [m["name"] for m in every])
    lights = select(list(LIGHTS), args.lights, "--lights", LIGHTS)
    tools = be.find_tools(args)
    out = os.path.abspath(args.out)
    dirs = {k: os.path.join(out, k) for k in ("work", "refs", "scenes", "previews")}
    for k, d in dirs.items():
        if k != "previews" or args.previews:
            os.makedirs(d, exist_ok=True)
    be._TMP["dir"] = dirs["work"]
    res = tuple(args.resolution)

    plan = []
    for cache in CACHES:
        mine = [(m, l) for m in media if m["cache"] == cache for l in lights
                if light_applies(cache, l)]
        if mine and not os.path.exists(CACHES[cache]["file"]):
            print("bench_matrix: skipping %d row(s) of %s: %s not found" %
                  (len(mine), cache, os.path.relpath(CACHES[cache]["file"])), flush=True)
            continue
        plan += mine
    plan.sort(key=lambda ml: (media.index(ml[0]), LIGHTS.index(ml[1])))
    print("bench_matrix: %d row(s) at %dx%d, reference %d spp, path %s spp; load average %s" %
          (len(plan), res[0], res[1], args.ref_spp, ",".join(map(str, args.path_spp)),
           be.load_average()), flush=True)

    t_start = time.time()
    rows = []
    csv_path, md_path = os.path.join(out, "matrix.csv"), os.path.join(out, "matrix.md")
    for i, (med, light) in enumerate(plan):
        t_row = time.time()
        print("[%d/%d] %s under %s" % (i + 1, len(plan), med["name"], light), flush=True)
        got = run_row(tools, dirs, med, light, res, args)
        rows += got
        for r in got:
            print("  %-6s %-8s %7.2f CPU s %7.2f s  relMSE %.3e  mean ratio %.4f%s" %
                  (r["method"], r["label"], r["cpu_s"], r["wall_s"], r["relmse_net"],
                   r["mean_ratio"], "  speed-up %s" % fmt_up(r) if r["method"] == "photon"
                   else ""), flush=True)
        if got[0].get("maps", 1) > 1:
            print("  photon defaults over %d maps: mean ratio %s" % (got[0]["maps"], fmt_ratio(got[0])),
                  flush=True)
        print("  (row %.0f s; reference noise %.2g, halves %.4f, medium %.0f%% of pixels)" %
              (time.time() - t_row, got[0]["ref_noise"], got[0]["ref_halves_ratio"],
               100 * got[0]["medium_frac"]), flush=True)
        # Rewritten after every row, so a cut-off run keeps what it measured.
        be.write_csv(csv_path, rows, CSV_FIELDS)
        write_md(md_path, rows, res, args, tools.get("version", ""))

    bad = [r for r in rows
           if not all(math.isfinite(r[k]) for k in ("relmse", "rmse", "mean_ratio"))]
    if bad:
        fail(4, "non-finite error in %d run(s), e.g. %s under %s %s %s" %
             (len(bad), bad[0]["medium"], bad[0]["light"], bad[0]["method"], bad[0]["label"]))
    text = summary(rows)
    with open(os.path.join(out, "summary.txt"), "w") as f:
        f.write(text + "\n")
    print("\n" + text)
    print("\n%d row(s) in %.0f s; wrote %s, %s, %s" %
          (len(plan), time.time() - t_start, csv_path, md_path, os.path.join(out, "summary.txt")))
    shutil.rmtree(dirs["work"], ignore_errors=True)


if __name__ == "__main__":
    main()
