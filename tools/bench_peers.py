"""Peers of the time-against-error benchmark: Blender Cycles and Mitsuba 3 (tools/bench_error.py).

Each peer builds the same scene from our scene JSON (tools/bench_cycles.py, tools/bench_mitsuba.py) and
renders it at several spp in one process, timing each render call inside that process (Blender's
start-up, scene build and VDB read, and Mitsuba's import and first JIT compile are not counted:
one warm-up render at 1 spp comes first). A render that takes over 30 CPU seconds ends the sweep. Peak memory is that process's peak over all its renders.
Peers run under `nice -n 10`. Installed by tools/bench_setup.sh; never needed by the tests.

What is translated: the camera (position, look_at, up, vertical fov, resolution), one volume
without emission or transform (density grid and scale, scalar sigma_a, sigma_s, HG g), directional,
point, spot and environment lights. Anything else makes the peer skip the scene with the reason
printed. The light helpers below are shared by both peers' scripts (Blender's Python and Mitsuba's
venv import this module: it needs nothing beyond the standard library).
"""
import json
import math
import os
import shutil
import subprocess

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
PEER_VENV = os.path.join(ROOT, "out", "bench", "venv")
LIBLLVM = "/usr/lib/x86_64-linux-gnu/libLLVM-19.so"


def translatable(scene_path):
    """'' when the peers can build this scene, else why not."""
    with open(scene_path) as f:
        s = json.load(f)
    if s.get("surfaces"):
        return "surfaces are not translated"
    vols = s.get("volumes", [])
    if len(vols) != 1:
        return "%d volumes (the peers' scripts build one)" % len(vols)
    v = vols[0]
    for key in ("emission", "transform"):
        if key in v:
            return "volumes[0].%s is not translated" % key
    for key in ("sigma_a", "sigma_s"):
        if isinstance(v.get(key, 1.0), list):
            return "volumes[0].%s is RGB (the peers' scripts take a scalar)" % key
    for i, l in enumerate(s.get("lights", [])):
        if l["type"] not in ("directional", "point", "spot", "environment"):
            return "lights[%d] is a %s light (not translated)" % (i, l["type"])
        if l["type"] == "environment" and not l.get("visible", True):
            return "lights[%d] is an invisible environment (not translated)" % i
    return ""


def rgb3(v):
    """A scene colour (number or [r, g, b]) as a list of three floats."""
    return [float(c) for c in v] if isinstance(v, list) else [float(v)] * 3


def unit(v):
    n = math.sqrt(sum(c * c for c in v))
    return [c / n for c in v]


def spot_cosines(l):
    """(cos of the cone's edge, cos where its smooth edge starts) of a spot light, with the
    loader's defaults (cone 30 degrees, falloff 5 shrunk to fit), as src/lights/spot_light.cpp."""
    cone = float(l.get("cone_angle", 30.0))
    fall = float(l.get("falloff_angle", min(5.0, cone)))
    return math.cos(math.radians(cone)), math.cos(math.radians(max(0.0, cone - fall)))


class Peer:
    name = ""

    def command(self, job_path):
        raise NotImplementedError

    def env(self):
        return None

    def sweep(self, tools, work, name, scene, res, ref, spps, run_child, read_exr, errors):
        why = translatable(scene)
        if why:
            print("  %s: skipped: %s" % (self.name, why), flush=True)
            return []
        job = {"scene": os.path.abspath(scene), "res": list(res), "spps": spps,
               "out": os.path.join(work, self.name + "_%d.exr"), "work": work,
               "vdb_to_vol": tools["vdb_to_vol"], "threads": os.cpu_count() or 2,
               # A render past this much CPU ends the sweep (the next has 4x the spp).
               "budget_cpu_s": 30.0}
        job_path = os.path.join(work, self.name + "_job.json")
        with open(job_path, "w") as f:
            json.dump(job, f)
        wall, rss, out, err, rc, _ = run_child(self.command(job_path), env=self.env(), nice=10)
        times = cpus = None
        for line in out.splitlines():
            if line.startswith("BENCH_TIMES "):
                times = json.loads(line[len("BENCH_TIMES "):])
            if line.startswith("BENCH_CPU "):
                cpus = json.loads(line[len("BENCH_CPU "):])
        if rc != 0 or times is None:
            tail = "\n".join((err + out).strip().splitlines()[-8:])
            print("  %s: failed (exit %d):\n%s" % (self.name, rc, tail), flush=True)
            return []
        rows = []
        for spp in [s for s in spps if str(s) in times]:
            img, _ = read_exr(tools, job["out"] % spp, os.path.join(work, "peer.pfm"))
            row = {"scene": name, "method": self.name, "label": "spp=%d" % spp, "spp": spp,
                   "photons": "", "gather_k": "", "step": "",
                   "wall_s": round(times[str(spp)], 3), "render_s": round(times[str(spp)], 3),
                   "cpu_s": round(cpus[str(spp)], 3) if cpus else "",
                   "peak_rss_mib": round(rss, 1)}
            row.update(errors(img, ref))
            rows.append(row)
        return rows


class Cycles(Peer):
    name = "cycles"

    def command(self, job_path):
        return ["blender", "-b", "--factory-startup", "-noaudio", "-P",
                os.path.join(HERE, "bench_cycles.py"), "--", job_path]


class Mitsuba(Peer):
    name = "mitsuba"

    def command(self, job_path):
        return [os.path.join(PEER_VENV, "bin", "python"), os.path.join(HERE, "bench_mitsuba.py"),
                job_path]

    def env(self):
        e = dict(os.environ)
        e["DRJIT_LIBLLVM_PATH"] = LIBLLVM
        return e


def available(spec, out):
    """The peers asked for ('auto': whichever is installed) that are installed."""
    wanted = ["cycles", "mitsuba"] if spec == "auto" else [p for p in spec.split(",") if p]
    peers = []
    for p in wanted:
        if p == "cycles":
            ok = shutil.which("blender") is not None
        elif p == "mitsuba":
            py = os.path.join(PEER_VENV, "bin", "python")
            ok = os.path.exists(py) and os.path.exists(LIBLLVM) and subprocess.run(
                [py, "-c", "import mitsuba"], capture_output=True).returncode == 0
        else:
            raise SystemExit("bench_error: --peers: unknown peer '%s' (cycles, mitsuba)" % p)
        if ok:
            peers.append(Cycles() if p == "cycles" else Mitsuba())
        else:
            print("bench_error: peer %s is not installed (tools/bench_setup.sh)" % p)
    return peers
