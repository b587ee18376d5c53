#!/usr/bin/env python3
"""vdb_photon scaling benchmark: threads, pixels, photons, peak memory.

Targets: "2 threads at least 1.8x faster than 1; time within 10% of linear in pixel
count and in photon count", "peak memory is reported by the summary". Three experiments, each run
one vdb_photon process (`render -v`), whose summary gives the pass times (load, pass 1 = photon
tracing, kd-tree = Morton sort + FLANN build, pass 2 = camera rays) and os.wait4 the child's wall
time, CPU time (user + system) and peak resident set:

  threads  the same render at --threads 1 and 2, repeated and interleaved (1, 2, 2, 1, ...), for
           the photon, path and single integrators on the cloud and fireball samples and, when
           ../shared/vdb is there, the Blender smoke (built as bench_error.py builds smoke_a50).
           Speed-up of the minimum and of the median wall time, per pass, the CPU time, the pass-2
           threads' busy share, an Amdahl bound from the 1-thread pass times, and whether the two
           images are bit for bit equal.
  pixels   the cloud at 80x60 .. 640x480 (fixed spp): the fit total = a + b * pixels, pass 2
           per pixel.
  photons  the cloud at 100k .. 2M photons (80x60, 1 spp): pass 1 (tracing + kd-tree) per
           emitted photon, the kd-tree alone per stored photon, pass 2 against the photon count
           at fixed k, peak memory and bytes per stored photon (slope of peak RSS over stored).

"Within 10% of linear" is judged on (printed with the figures):
  pixels:  d_px = max over sizes |c_i / c_L - 1|, c_i = pass-2 wall time / pixels of size i and
           L the largest size (pass 2 has no fixed cost); and the largest |residual| / time of the
           total (process wall) time from its least-squares line a + b * pixels (a = the fixed
           load, pass 1, kd-tree, start-up).
  photons: d_ph = max over counts |q_i / q_L - 1|, q_i = (pass 1 + kd-tree wall time) / emitted
           photons, L the largest count.
Thread scaling is judged on the minimum process wall time at 1 thread over that at 2 (>= 1.8).

The machine is shared: a thread-scaling figure is called trustworthy only when the load average
before the benchmark was <= --max-load (0.5) and, during every run compared, other processes
used <= --max-other cores (0.2, from /proc/stat minus the child's own CPU time). The load average
before and after each run is printed and kept in the CSV; it includes this benchmark's own
previous run (a 1-minute average), which is why the /proc/stat figure is the per-run test.

    tools/bench_scaling.py                     # everything, ~3-4 min on 2 idle cores (~10 at load 8)
    tools/bench_scaling.py --wait-quiet 600    # first wait (up to 10 min) for load <= 0.5
    tools/bench_scaling.py --parts threads --scenes cloud --repeat 5
    tools/bench_scaling.py --config frame --parts threads   # thread runs at 320x240 (~5 min)
    tools/bench_scaling.py --config ci         # the tiny one CTest runs (a few seconds)
    tools/bench_scaling.py --from-csv out/bench_scaling/scaling.csv   # summary and plot again

Writes OUT/scaling.csv, OUT/summary.txt and OUT/scaling.png (when matplotlib is there). Figures
only: nothing here asserts a time. Needs Debian's python3 with python3-numpy (matplotlib for the
plot), vdb_photon and vdb_photon_exr_to_pfm (built with the project).
Exit codes: 0 ok, 2 usage, 3 bad input (missing binary or scene), 4 a render failed or the CSV
is malformed.
"""
import argparse
import csv
import math
import os
import re
import shutil
import statistics
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import bench_error as be  # noqa: E402  (run_child, load_average, find_tools, read_exr, scene_list)

CSV_FIELDS = ["part", "scene", "integrator", "threads", "rep", "width", "height", "pixels", "spp",
              "photons", "photons_stored", "wall_s", "cpu_s", "peak_rss_mib", "load_s", "pass1_s",
              "kdtree_s", "pass2_s", "total_s", "other_s", "startup_s", "load_cpu_s",
              "pass1_cpu_s", "kdtree_cpu_s", "pass2_cpu_s", "frame_cpu_s", "busy_pct", "tiles",
              "load_avg_before", "load_avg_after", "others_cores", "identical"]
NUMERIC = ["threads", "rep", "width", "height", "pixels", "spp", "photons", "photons_stored",
           "wall_s", "cpu_s", "peak_rss_mib", "load_s", "pass1_s", "kdtree_s", "pass2_s",
           "total_s", "other_s", "startup_s", "load_cpu_s", "pass1_cpu_s", "kdtree_cpu_s",
           "pass2_cpu_s", "frame_cpu_s", "busy_pct", "tiles", "load_avg_before",
           "load_avg_after", "others_cores"]


def fail(code, msg):
    print("bench_scaling: " + msg, file=sys.stderr)
    sys.exit(code)


# ---------------------------------------------------------------------------------------------
# Configurations
# ---------------------------------------------------------------------------------------------

CONFIGS = {
    # resolution and samples of the thread runs, per integrator (each 1-thread render 0.7-3.5 s
    # on an idle machine, so the fixed ~0.15 s of process start-up, VDB load, kd-tree build and
    # EXR write, which do not scale, weigh 5-15%); pixel sizes; photon counts
    "full": {"thread_res": (160, 120), "thread_spp": {"photon": 2, "path": 64, "single": 8},
             "thread_photons": 200000, "repeat": 3,
             "pixel_sizes": [(80, 60), (160, 120), (320, 240), (640, 480)],
             "pixel_spp": {"photon": 1, "path": 4}, "pixel_photons": 200000,
             "photon_counts": [100000, 200000, 500000, 1000000, 2000000],
             "photon_res": (80, 60), "photon_spp": 1},
    # "frame": the thread runs at 320x240 (4x the pixels: 1-thread renders of 3-13 s, nearer a
    # production frame, where the fixed start-up, VDB load, kd-tree build and EXR write weigh
    # 2-4% rather than 10-15%); the pixel and photon parts as in "full"
    "frame": {"thread_res": (320, 240), "thread_spp": {"photon": 2, "path": 64, "single": 8},
              "thread_photons": 500000, "repeat": 2,
              "pixel_sizes": [(80, 60), (160, 120), (320, 240), (640, 480)],
              "pixel_spp": {"photon": 1, "path": 4}, "pixel_photons": 200000,
              "photon_counts": [100000, 200000, 500000, 1000000, 2000000],
              "photon_res": (80, 60), "photon_spp": 1},
    "ci": {"thread_res": (32, 24), "thread_spp": {"photon": 1, "path": 2, "single": 1},
           "thread_photons": 10000, "repeat": 1,
           "pixel_sizes": [(16, 12), (32, 24)], "pixel_spp": {"photon": 1},
           "pixel_photons": 10000, "photon_counts": [10000, 20000], "photon_res": (16, 12),
           "photon_spp": 1},
}


def scenes_for(config, out):
    """[(name, scene path)]: the cloud and fireball samples, and the Blender smoke when
    ../shared/vdb has it (not bench_error.py's cloud_lamps: a lighting variant of the cloud)."""
    listed = be.scene_list("full", out)  # writes out/scenes/smoke_a50.json when the cache exists
    scenes = [(s[0], s[1]) for s in listed if s[0] != "cloud_lamps"]
    return scenes[:1] if config == "ci" else scenes


# ---------------------------------------------------------------------------------------------
# One run
# ---------------------------------------------------------------------------------------------

_NUM = r"([0-9.eE+-]+|inf|nan)"
# The summary's durations: a number and its unit, s or ms (three significant figures).
_DUR = r"([0-9.eE+-]+|inf|nan) (ms|s)\b"
PATTERNS = {
    "load_s": re.compile(r"^  load\s+" + _DUR, re.M),
    "pass1": re.compile(r"^  pass 1\s+" + _DUR + r": (\d+) photons emitted, (\d+) stored; "
                        r"kd-tree " + _DUR, re.M),
    "pass2_s": re.compile(r"^  pass 2\s+" + _DUR + r": (\d+) camera samples", re.M),
    "total_s": re.compile(r"^  total\s+" + _DUR, re.M),
    "busy": re.compile(r"pass 2 threads: (\d+), (\d+) tiles, busy " + _NUM + r" %"),
    "cpu": re.compile(r"cpu time \(all threads\): load " + _NUM + r" s, pass 1 " + _NUM +
                      r" s, kd-tree " + _NUM + r" s, pass 2 " + _NUM + r" s, frame " + _NUM + r" s"),
}


def _seconds(number, unit):
    return float(number) / (1000.0 if unit == "ms" else 1.0)


def parse_summary(text):
    """The pass times of `vdb_photon render -v`'s summary (s). A pass that did not run is 0."""
    r = {"load_s": 0.0, "pass1_s": 0.0, "kdtree_s": 0.0, "pass2_s": 0.0, "total_s": math.nan,
         "photons_stored": 0, "busy_pct": math.nan, "tiles": 0, "load_cpu_s": math.nan,
         "pass1_cpu_s": math.nan, "kdtree_cpu_s": math.nan, "pass2_cpu_s": math.nan,
         "frame_cpu_s": math.nan}
    m = PATTERNS["cpu"].search(text)
    if m:
        for i, k in enumerate(("load_cpu_s", "pass1_cpu_s", "kdtree_cpu_s", "pass2_cpu_s",
                               "frame_cpu_s")):
            r[k] = float(m.group(i + 1))
    m = PATTERNS["load_s"].search(text)
    if m:
        r["load_s"] = _seconds(m.group(1), m.group(2))
    m = PATTERNS["pass1"].search(text)
    if m:
        r["pass1_s"], r["photons_stored"], r["kdtree_s"] = (
            _seconds(m.group(1), m.group(2)), int(m.group(4)), _seconds(m.group(5), m.group(6)))
    m = PATTERNS["pass2_s"].search(text)
    if m:
        r["pass2_s"] = _seconds(m.group(1), m.group(2))
    m = PATTERNS["total_s"].search(text)
    if m:
        r["total_s"] = _seconds(m.group(1), m.group(2))
    m = PATTERNS["busy"].search(text)
    if m:
        r["threads_used"], r["tiles"], r["busy_pct"] = (int(m.group(1)), int(m.group(2)),
                                                         float(m.group(3)))
    return r


def cpu_jiffies():
    """(busy, total) clock ticks of the whole machine since boot, from /proc/stat (busy includes
    steal time, i.e. the hypervisor giving our vCPUs to someone else)."""
    try:
        with open("/proc/stat") as f:
            v = [int(x) for x in f.readline().split()[1:9]]
    except (OSError, ValueError):
        return None
    return sum(v) - v[3] - v[4], sum(v)


TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


class Runner:
    def __init__(self, tools, work, verbose=True):
        self.tools, self.work, self.verbose = tools, work, verbose
        be._TMP["dir"] = work

    def render(self, scene, integrator, threads, res, spp, photons=None, keep_image=False):
        exr = os.path.join(self.work, "run.exr")
        cmd = [self.tools["vdb_photon"], "render", scene, "-o", exr, "--integrator", integrator,
               "--spp", str(spp), "--seed", "1", "--threads", str(threads), "-v",
               "--resolution", str(res[0]), str(res[1])]
        if photons is not None and integrator == "photon":
            cmd += ["--photons", str(photons)]
        la0 = be.load_average()
        j0 = cpu_jiffies()
        wall, rss, out, err, rc, cpu = be.run_child(cmd)
        j1 = cpu_jiffies()
        la1 = be.load_average()
        if rc != 0:
            fail(4, "%s %s --threads %d failed (%d): %s" % (os.path.basename(scene), integrator,
                                                            threads, rc, err.strip()[-500:]))
        row = parse_summary(out + "\n" + err)
        others = math.nan
        if j0 and j1 and wall > 0:
            others = max(0.0, ((j1[0] - j0[0]) / TICK - cpu) / wall)
        parts = row["load_s"] + row["pass1_s"] + row["kdtree_s"] + row["pass2_s"]
        # --threads 0 is all cores: keep the count vdb_photon's pass 2 reported.
        row.update({"integrator": integrator, "threads": row.pop("threads_used", threads) if
                    threads == 0 else threads, "width": res[0],
                    "height": res[1], "pixels": res[0] * res[1], "spp": spp,
                    "photons": photons if integrator == "photon" else 0,
                    "wall_s": wall, "cpu_s": cpu, "peak_rss_mib": rss,
                    "other_s": max(0.0, row["total_s"] - parts),
                    "startup_s": max(0.0, wall - row["total_s"]),
                    "load_avg_before": la0, "load_avg_after": la1, "others_cores": others,
                    "identical": ""})
        if keep_image:
            row["_image"] = be.read_exr(self.tools, exr, os.path.join(self.work, "run.pfm"))[0]
        if self.verbose:
            print("    %-7s %-6s %4dx%-4d spp %-3d %8s threads %d: wall %6.2f s cpu %6.2f s "
                  "[load %.3f p1 %.3f kd %.3f p2 %.3f other %.3f] %5.0f MiB busy %s%%  "
                  "loadavg %s -> %s, others %.2f cores" %
                  (os.path.splitext(os.path.basename(scene))[0][:7], integrator, res[0], res[1],
                   spp, ("%dk ph" % (photons // 1000)) if row["photons"] else "", threads, wall,
                   cpu, row["load_s"], row["pass1_s"], row["kdtree_s"], row["pass2_s"],
                   row["other_s"], rss, "%.0f" % row["busy_pct"] if math.isfinite(row["busy_pct"])
                   else "-", la0, la1, others), flush=True)
        return row


# ---------------------------------------------------------------------------------------------
# The three experiments
# ---------------------------------------------------------------------------------------------

def run_threads(runner, cfg, scenes, repeat, integrators):
    rows = []
    for name, scene in scenes:
        for integ in integrators:
            first = {}
            for rep in range(repeat):
                # Interleaved, and the order alternates (1, 2, 2, 1, ...): a slow drift of the
                # machine's load then biases neither thread count.
                for t in ((1, 2) if rep % 2 == 0 else (2, 1)):
                    r = runner.render(scene, integ, t, cfg["thread_res"], cfg["thread_spp"][integ],
                                      cfg["thread_photons"], keep_image=(rep == 0))
                    r.update({"part": "threads", "scene": name, "rep": rep})
                    if rep == 0:
                        first[t] = r.pop("_image")
                    rows.append(r)
            same = "yes" if np.array_equal(first[1], first[2]) else "NO"
            for r in rows[-2 * repeat:]:
                r["identical"] = same
    return rows


def run_pixels(runner, cfg, scene, repeat, threads):
    rows = []
    for integ, spp in cfg["pixel_spp"].items():
        for rep in range(repeat):
            sizes = cfg["pixel_sizes"] if rep % 2 == 0 else cfg["pixel_sizes"][::-1]
            for res in sizes:
                r = runner.render(scene, integ, threads, res, spp, cfg["pixel_photons"])
                r.update({"part": "pixels", "scene": "cloud", "rep": rep})
                rows.append(r)
    return rows


def run_photons(runner, cfg, scene, repeat, threads):
    rows = []
    for rep in range(repeat):
        counts = cfg["photon_counts"] if rep % 2 == 0 else cfg["photon_counts"][::-1]
        for n in counts:
            r = runner.render(scene, "photon", threads, cfg["photon_res"], cfg["photon_spp"], n)
            r.update({"part": "photons", "scene": "cloud", "rep": rep})
            rows.append(r)
    return rows


# ---------------------------------------------------------------------------------------------
# Summary
# ---------------------------------------------------------------------------------------------

def fit_line(x, y):
    """Least squares y = a + b x; returns (a, b, max |residual| / y)."""
    x, y = np.asarray(x, float), np.asarray(y, float)
    if len(x) < 2 or np.ptp(x) == 0:
        return math.nan, math.nan, math.nan
    b, a = np.polyfit(x, y, 1)
    res = np.max(np.abs(y - (a + b * x)) / np.maximum(y, 1e-12))
    return float(a), float(b), float(res)


def best(rows, key):
    """Minimum over the repetitions of one configuration (the least disturbed figure)."""
    return min(r[key] for r in rows)


def med(rows, key):
    return statistics.median(r[key] for r in rows)


def group(rows, *keys):
    out = {}
    for r in rows:
        out.setdefault(tuple(r[k] for k in keys), []).append(r)
    return out


def finite_or(v, d=0.0):
    return v if isinstance(v, (int, float)) and math.isfinite(v) else d


def rest_cpu(r):
    """CPU time outside the four passes: start-up, OCIO, scene description, EXR write, exit."""
    return max(0.0, r["cpu_s"] - sum(finite_or(r[k]) for k in
                                     ("load_cpu_s", "pass1_cpu_s", "kdtree_cpu_s", "pass2_cpu_s")))


def projection(one, two):
    """The 2-thread speed-up an otherwise idle machine would give, from CPU times (which the
    load barely changes): one thread takes its CPU time; two take the serial parts' CPU time
    (load, kd-tree, the rest) plus the parallel passes' 2-thread CPU time shared over two threads,
    pass 2 at its measured busy share. The kd-tree (a Morton sort and a forest of FLANN trees
    built in parallel, unevenly) counts at its fastest 2-thread wall time."""
    c1 = {k: med(one, k) for k in ("load_cpu_s", "pass1_cpu_s", "kdtree_cpu_s", "pass2_cpu_s")}
    if not all(math.isfinite(v) for v in c1.values()):
        return math.nan
    rest1 = statistics.median(rest_cpu(r) for r in one)
    t1 = sum(c1.values()) + rest1
    busy = finite_or(med(two, "busy_pct"), 100.0) / 100.0
    kd2 = min((r["kdtree_s"] for r in two if math.isfinite(r["kdtree_s"])), default=c1["kdtree_cpu_s"])
    t2 = (c1["load_cpu_s"] + min(kd2, c1["kdtree_cpu_s"]) + rest1 + med(two, "pass1_cpu_s") / 2 +
          med(two, "pass2_cpu_s") / (2 * max(busy, 0.5)))
    return t1 / t2 if t2 > 0 else math.nan


def summarise_threads(rows, trusted_start, max_other):
    lines = []
    if not rows:
        return lines
    lines.append("THREADS: the same render at --threads 1 and 2 (process wall: min and median over "
                 "%d interleaved runs each)" % (max(r["rep"] for r in rows) + 1))
    lines.append("  %-9s %-6s %6s %6s %6s %6s | speed-up  %5s %5s | per pass (wall, min/min) %5s "
                 "%5s %5s %5s | cpu/wall@2 %4s %4s | cpu2/cpu1 | proj  | busy2 | MiB 1/2   | same "
                 "| others | verdict" % ("scene", "integr", "t1 min", "t2 min", "t1 med", "t2 med",
                                        "min", "med", "load", "pass1", "kdtr", "pass2", "p1",
                                        "p2"))
    all_ok, all_trusted = True, True
    for (scene, integ), rs in group(rows, "scene", "integrator").items():
        one = [r for r in rs if r["threads"] == 1]
        two = [r for r in rs if r["threads"] == 2]
        if not one or not two:
            continue
        s_min = best(one, "wall_s") / best(two, "wall_s")
        s_med = med(one, "wall_s") / med(two, "wall_s")

        def ratio(key):
            a, b = best(one, key), best(two, key)
            return ("%5.2f" % (a / b)) if b > 1e-4 and a > 1e-4 else "    -"

        def par(cpu, wall):
            c, w = med(two, cpu), med(two, wall)
            return ("%4.2f" % (c / w)) if w > 1e-3 and math.isfinite(c) else "   -"
        others = max(r["others_cores"] for r in rs)
        trusted = trusted_start and others <= max_other
        ok = s_min >= 1.8
        all_ok &= ok
        all_trusted &= trusted
        verdict = ("%s 1.8x" % (">=" if ok else "< ")) + ("" if trusted else " UNTRUSTED (load)")
        lines.append("  %-9s %-6s %6.2f %6.2f %6.2f %6.2f | %8.2fx %5.2f | %30s %s %s %s | "
                     "%10s %s | %9.2f | %4.2fx | %4.0f%% | %4.0f/%-4.0f | %-4s | %6.2f | %s" %
                     (scene, integ, best(one, "wall_s"), best(two, "wall_s"), med(one, "wall_s"),
                      med(two, "wall_s"), s_min, s_med, ratio("load_s"), ratio("pass1_s"),
                      ratio("kdtree_s"), ratio("pass2_s"), par("pass1_cpu_s", "pass1_s"),
                      par("pass2_cpu_s", "pass2_s"), med(two, "cpu_s") / med(one, "cpu_s"),
                      projection(one, two), finite_or(med(two, "busy_pct"), math.nan),
                      max(r["peak_rss_mib"] for r in one), max(r["peak_rss_mib"] for r in two),
                      rs[0]["identical"], others, verdict))
    lines.append("  (speed-up = t1 / t2 of the process wall; per pass from the -v pass times; "
                 "cpu/wall@2 = a pass's CPU over its wall time at 2 threads (2.00 = both cores "
                 "busy); cpu2/cpu1 = the process CPU time's growth with the second thread; proj = "
                 "the speed-up projected for an idle machine from the CPU times, with load, "
                 "write and start-up serial, the kd-tree at its 2-thread wall time and pass 2 at "
                 "its busy share; busy2 = pass 2 "
                 "threads' busy share at 2 threads; same = the two images bit for bit equal; "
                 "others = most cores other processes used during a run)")
    if all_trusted:
        lines.append("  TARGET 2 threads >= 1.8x faster than 1 (min process wall): %s" %
                     ("met on every render above" if all_ok else "NOT met"))
    else:
        lines.append("  TARGET 2 threads >= 1.8x faster than 1: NOT JUDGED: the machine was "
                     "loaded (load average at the start %s, or other processes used more than "
                     "%.2f cores during a run); read 'proj' and rerun on a quiet machine" %
                     ("within --max-load" if trusted_start else "above --max-load", max_other))
    return lines


def linearity(xs, ys):
    """Per-unit cost c_i = y_i / x_i against the largest x's, and the fit y = a + b x."""
    per = [y / x for x, y in zip(xs, ys)]
    dev = [c / per[-1] - 1 for c in per]
    a, b, res = fit_line(xs, ys)
    return per, dev, a, b, res


def summarise_pixels(rows, loaded):
    lines = []
    if not rows:
        return lines
    lines.append("PIXELS: time against pixel count (min over repetitions; %d threads)" %
                 rows[0]["threads"])
    verdicts = []
    for (integ,), rs in group(rows, "integrator").items():
        by = sorted(group(rs, "pixels").items())
        px = [p for (p,), _ in by]
        p2 = [best(g, "pass2_s") for _, g in by]
        tot = [best(g, "wall_s") for _, g in by]
        p2c = [best(g, "pass2_cpu_s") for _, g in by]
        totc = [best(g, "cpu_s") for _, g in by]
        per, dev, a, b, res2 = linearity(px, p2)
        _, _, at, bt, rest = linearity(px, tot)
        perc, devc, _, _, res2c = linearity(px, p2c)
        _, _, atc, btc, restc = linearity(px, totc)
        lines.append("  %s, %d spp:" % (integ, by[0][1][0]["spp"]))
        for ((p,), g), t2, t, c, d, cc, dc, tc in zip(by, p2, tot, per, dev, perc, devc, totc):
            lines.append("    %4dx%-4d %7d px: pass 2 %7.3f s = %6.2f us/px (%+5.1f%%), cpu %6.2f "
                         "us/px (%+5.1f%%); process %7.3f s (fit %+5.1f%%), cpu %7.3f s (fit "
                         "%+5.1f%%); peak %4.0f MiB" %
                         (g[0]["width"], g[0]["height"], p, t2, 1e6 * c, 100 * d, 1e6 * cc,
                          100 * dc, t, 100 * (t - (at + bt * p)) / t, tc,
                          100 * (tc - (atc + btc * p)) / tc, max(r["peak_rss_mib"] for r in g)))
        lines.append("    (%% against the largest image's per-pixel cost; fit = residual from "
                     "a + b*pixels: wall %.3f s + %.2f us/px, cpu %.3f s + %.2f us/px)" %
                     (at, 1e6 * bt, atc, 1e6 * btc))
        verdicts.append((integ, max(map(abs, dev)), res2, rest, max(map(abs, devc)), res2c, restc))
    # The target ("time within 10% of linear in pixel count") is judged on straight lines
    # a + b*pixels: pass 2 and the process each within 10% of their own line. Pass 2's intercept
    # is the photon integrator's radiance-cache fill, a per-frame cost that follows the lattice
    # points the rays touch (6402 at 80x60, 8459 at 640x480 on the cloud), not the pixels; the
    # per-pixel figure (against the largest image's) is printed too, and carries it.
    for integ, d, r2, r, dc, r2c, rc in verdicts:
        lines.append("  LINEAR IN PIXELS (%s): wall: pass 2 within %.1f%% and the process within %.1f%% "
                     "of a + b*pixels: %s (pass 2 per pixel within %.1f%% of the largest image's); "
                     "cpu: %.1f%%, %.1f%%: %s (per pixel %.1f%%)%s" %
                     (integ, 100 * r2, 100 * r, "within 10%" if max(r2, r) <= 0.10 else
                      "NOT within 10%", 100 * d, 100 * r2c, 100 * rc,
                      "within 10%" if max(r2c, rc) <= 0.10 else "NOT within 10%", 100 * dc,
                      " (LOADED machine: wall figures not judged, and cpu figures move ~15% between runs: not a verdict)" if loaded else ""))
    return lines


def summarise_photons(rows, loaded):
    lines = []
    if not rows:
        return lines
    by = sorted(group(rows, "photons").items())
    n = [k for (k,), _ in by]
    stored = [g[0]["photons_stored"] for _, g in by]
    tr = [best(g, "pass1_s") for _, g in by]
    kd = [best(g, "kdtree_s") for _, g in by]
    p1 = [min(r["pass1_s"] + r["kdtree_s"] for r in g) for _, g in by]
    trc = [best(g, "pass1_cpu_s") for _, g in by]
    kdc = [best(g, "kdtree_cpu_s") for _, g in by]
    p1c = [min(r["pass1_cpu_s"] + r["kdtree_cpu_s"] for r in g) for _, g in by]
    p2 = [best(g, "pass2_s") for _, g in by]
    p2c = [best(g, "pass2_cpu_s") for _, g in by]
    rss = [max(r["peak_rss_mib"] for r in g) for _, g in by]
    lines.append("PHOTONS: pass 1 (tracing + kd-tree) against photon count (min over repetitions; "
                 "%d threads, %dx%d, %d spp)" % (rows[0]["threads"], rows[0]["width"],
                                                 rows[0]["height"], rows[0]["spp"]))
    q, dq, a, b, res = linearity(n, p1)
    qc, dqc, ac, bc, resc = linearity(n, p1c)
    for i, k in enumerate(n):
        lines.append("    %8d emitted %8d stored: trace %6.3f s (cpu %6.3f), kd-tree %6.3f s (cpu "
                     "%6.3f, %4.0f ns/stored); pass 1 %5.0f ns/photon (%+5.1f%%), cpu %5.0f "
                     "(%+5.1f%%); pass 2 %6.3f s (x%.2f), cpu x%.2f; peak %4.0f MiB" %
                     (k, stored[i], tr[i], trc[i], kd[i], kdc[i], 1e9 * kdc[i] / max(stored[i], 1),
                      1e9 * q[i], 100 * dq[i], 1e9 * qc[i], 100 * dqc[i], p2[i], p2[i] / p2[0],
                      p2c[i] / p2c[0], rss[i]))
    lines.append("    (%% against the largest count's per-photon cost; fit pass 1 = %.3f s + %.0f "
                 "ns/photon, max |residual| %.1f%%; cpu %.3f s + %.0f ns/photon, %.1f%%)" %
                 (a, 1e9 * b, 100 * res, ac, 1e9 * bc, 100 * resc))
    lines.append("    tracing per emitted photon (cpu): %s ns; kd-tree per stored photon (cpu): "
                 "%s ns (N log N alone would grow it x%.2f over this range)" %
                 (" ".join("%.0f" % (1e9 * c / k) for c, k in zip(trc, n)),
                  " ".join("%.0f" % (1e9 * c / max(s, 1)) for c, s in zip(kdc, stored)),
                  math.log(max(stored[-1], 2)) / math.log(max(stored[0], 2))))
    dm, dmc = max(map(abs, dq)), max(map(abs, dqc))
    lines.append("  LINEAR IN PHOTONS: pass 1 + kd-tree per emitted photon within %.1f%% (wall) "
                 "and %.1f%% (cpu) of the largest count's: wall %s, cpu %s%s" %
                 (100 * dm, 100 * dmc, "within 10%" if dm <= 0.10 else "NOT within 10%",
                  "within 10%" if dmc <= 0.10 else "NOT within 10%",
                  " (LOADED machine: wall figures not judged, and cpu figures move ~15% between runs: not a verdict)" if loaded else ""))
    lines.append("  PASS 2 AGAINST PHOTONS (fixed k; not part of the linearity target): pass 2 takes "
                 "x%.2f the wall (x%.2f the cpu) time with %dx the photons (%d -> %d): a k-NN "
                 "query costs more in a bigger map" % (p2[-1] / p2[0], p2c[-1] / p2c[0],
                                                      n[-1] // n[0], n[0], n[-1]))
    if len(stored) >= 2 and stored[-1] > stored[0]:
        _, slope, _ = fit_line(stored, rss)
        lines.append("  PEAK MEMORY %.0f..%.0f MiB; %.0f bytes per stored photon (least-squares "
                     "slope of peak RSS over stored photons: photon, kd-tree, sort scratch)" %
                     (rss[0], rss[-1], slope * 1048576.0))
    return lines


def summary(rows, out, trusted_start, start_load, max_load, max_other, command):
    lines = ["bench_scaling: %s" % command,
             "machine: %d CPUs, %s; load average before the start %s (--max-load %.2f)" %
             (os.cpu_count() or 0, cpu_model(), start_load, max_load)]
    lines += summarise_threads([r for r in rows if r["part"] == "threads"], trusted_start,
                               max_other)
    loaded = not trusted_start or any(r["others_cores"] > max_other for r in rows)
    lines += summarise_pixels([r for r in rows if r["part"] == "pixels"], loaded)
    lines += summarise_photons([r for r in rows if r["part"] == "photons"], loaded)
    if rows:
        m = max(rows, key=lambda r: r["peak_rss_mib"])
        lines.append("PEAK MEMORY over all runs: %.0f MiB (%s %s %dx%d %s)" %
                     (m["peak_rss_mib"], m["scene"], m["integrator"], m["width"], m["height"],
                      ("%d photons" % m["photons"]) if m["photons"] else ""))
    text = "\n".join(lines)
    with open(os.path.join(out, "summary.txt"), "w") as f:
        f.write(text + "\n")
    return text


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown CPU"


# ---------------------------------------------------------------------------------------------
# CSV, plot, checks
# ---------------------------------------------------------------------------------------------

def write_csv(path, rows):
    be.write_csv(path, rows, CSV_FIELDS)


def read_csv(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    for r in rows:
        for k in NUMERIC:
            v = r.get(k, "")
            r[k] = float(v) if v not in ("", None) else math.nan
        for k in ("threads", "rep", "width", "height", "pixels", "spp", "photons",
                  "photons_stored", "tiles"):
            r[k] = int(r[k]) if math.isfinite(r[k]) else 0
    return rows


def check_csv(path, parts):
    """What CTest relies on: the CSV reads back with every expected column, a row per part asked
    for, every time, memory and count finite and non-negative, and thread runs in pairs with
    bit-identical images. Never a time's value."""
    try:
        with open(path) as f:
            reader = csv.DictReader(f)
            if reader.fieldnames != CSV_FIELDS:
                fail(4, "%s: columns %s, expected %s" % (path, reader.fieldnames, CSV_FIELDS))
            raw = list(reader)
    except OSError as e:
        fail(4, "%s: %s" % (path, e))
    for part in parts:
        if not any(r["part"] == part for r in raw):
            fail(4, "%s: no %s row" % (path, part))
    for i, r in enumerate(raw):
        for k in ("wall_s", "cpu_s", "peak_rss_mib", "load_s", "pass2_s", "total_s", "other_s",
                  "startup_s", "pixels", "threads"):
            try:
                v = float(r[k])
            except ValueError:
                fail(4, "%s: row %d: %s = %r is not a number" % (path, i + 2, k, r[k]))
            if not math.isfinite(v) or v < 0:
                fail(4, "%s: row %d: %s = %s" % (path, i + 2, k, r[k]))
        if float(r["peak_rss_mib"]) <= 0 or float(r["pixels"]) <= 0:
            fail(4, "%s: row %d: no peak memory or no pixels" % (path, i + 2))
        if r["integrator"] == "photon" and (int(r["photons_stored"]) <= 0 or
                                            not math.isfinite(float(r["pass1_s"]))):
            fail(4, "%s: row %d: a photon render without a photon pass" % (path, i + 2))
        if r["part"] == "threads" and r["identical"] != "yes":
            fail(4, "%s: row %d: %s %s: the 1- and 2-thread images differ" %
                 (path, i + 2, r["scene"], r["integrator"]))


def plot(rows, path):
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("bench_scaling: no matplotlib (Debian: python3-matplotlib): no plot")
        return False
    fig, axes = plt.subplots(1, 4, figsize=(17, 4))
    th = [r for r in rows if r["part"] == "threads"]
    ax = axes[0]
    labels, total, p2, proj = [], [], [], []
    for (scene, integ), rs in group(th, "scene", "integrator").items():
        one = [r for r in rs if r["threads"] == 1]
        two = [r for r in rs if r["threads"] == 2]
        if one and two:
            labels.append("%s\n%s" % (scene, integ))
            total.append(best(one, "wall_s") / best(two, "wall_s"))
            p2.append(best(one, "pass2_s") / max(best(two, "pass2_s"), 1e-9))
            proj.append(finite_or(projection(one, two)))
    x = np.arange(len(labels))
    ax.bar(x - 0.27, total, 0.27, label="process wall")
    ax.bar(x, p2, 0.27, label="pass 2 wall")
    ax.bar(x + 0.27, proj, 0.27, label="projected from CPU times")
    ax.axhline(1.8, color="red", ls="--", lw=1, label="target 1.8x")
    ax.axhline(2.0, color="gray", ls=":", lw=1)
    ax.set_xticks(x)
    ax.set_xticklabels(labels, fontsize=6)
    ax.set_ylabel("speed-up, 2 threads over 1")
    ax.set_title("threads (load average %s..%s)" % (
        min((r["load_avg_before"] for r in th), default=""),
        max((r["load_avg_before"] for r in th), default="")), fontsize=9)
    ax.legend(fontsize=6)

    def per_unit(ax, xs, series, xlabel, title):
        for label, ys, style in series:
            c = [y / x_ for x_, y in zip(xs, ys)]
            ax.plot(xs, [v / c[-1] for v in c], style, label=label)
        ax.axhspan(0.9, 1.1, color="green", alpha=0.1, label="within 10%")
        ax.set_xscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("cost per unit / the largest's")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=6)
    ax = axes[1]
    series, xs = [], []
    for (integ,), rs in group([r for r in rows if r["part"] == "pixels"], "integrator").items():
        by = sorted(group(rs, "pixels").items())
        xs = [p for (p,), _ in by]
        series += [("%s pass 2 wall" % integ, [best(g, "pass2_s") for _, g in by], "o-"),
                   ("%s pass 2 cpu" % integ, [best(g, "pass2_cpu_s") for _, g in by], "s--")]
    if xs:
        per_unit(ax, xs, series, "pixels", "pass 2 time per pixel")
    ph = sorted(group([r for r in rows if r["part"] == "photons"], "photons").items())
    if ph:
        n = [k for (k,), _ in ph]
        per_unit(axes[2], n, [
            ("pass 1 + kd-tree wall", [min(r["pass1_s"] + r["kdtree_s"] for r in g) for _, g in ph], "o-"),
            ("pass 1 + kd-tree cpu", [min(r["pass1_cpu_s"] + r["kdtree_cpu_s"] for r in g) for _, g in ph], "s--"),
            ("tracing cpu", [best(g, "pass1_cpu_s") for _, g in ph], "^:"),
            ("pass 2 cpu (fixed pixels)", [best(g, "pass2_cpu_s") * k / n[-1] for (k,), g in ph], "x:")],
            "photons emitted", "pass 1 time per photon (pass 2: time / the largest's)")
        ax = axes[3]
        stored = np.array([g[0]["photons_stored"] for _, g in ph], float)
        rss = np.array([max(r["peak_rss_mib"] for r in g) for _, g in ph])
        a, b, _ = fit_line(stored, rss)
        ax.plot(stored, rss, "o", label="peak RSS")
        ax.plot(stored, a + b * stored, "-", lw=1,
                label="%.0f B per stored photon" % (b * 1048576.0))
        ax.set_xlabel("photons stored")
        ax.set_ylabel("peak RSS (MiB)")
        ax.set_title("peak memory", fontsize=9)
        ax.legend(fontsize=6)
    else:
        axes[2].set_visible(False)
        axes[3].set_visible(False)
    if not th:
        axes[0].set_visible(False)
    if not xs:
        axes[1].set_visible(False)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
    return True


# ---------------------------------------------------------------------------------------------

def wait_quiet(max_load, seconds):
    t0 = time.time()
    while time.time() - t0 < seconds:
        la = be.load_average()
        if la == "" or la <= max_load:
            return
        print("bench_scaling: load average %.2f > %.2f, waiting (%.0f s left)" %
              (la, max_load, seconds - (time.time() - t0)), flush=True)
        time.sleep(15)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--config", choices=sorted(CONFIGS), default="full",
                    help="full: ~2-4 min on 2 idle cores; frame: the thread runs at 320x240 "
                         "(~5 min); ci: the tiny one CTest runs")
    ap.add_argument("--out", default=os.path.join(ROOT, "out", "bench_scaling"))
    ap.add_argument("--build", default=os.path.join(ROOT, "build"),
                    help="the CMake build folder with vdb_photon and tools/")
    ap.add_argument("--parts", default="threads,pixels,photons")
    ap.add_argument("--scenes", default="", help="thread runs: a subset of cloud,fireball,smoke_a50")
    ap.add_argument("--integrators", default="photon,path,single", help="thread runs")
    ap.add_argument("--repeat", type=int, default=0, help="runs per configuration [config's]")
    ap.add_argument("--linear-threads", type=int, default=0,
                    help="--threads of the pixel and photon runs (0 = all cores, the default a "
                         "user gets)")
    ap.add_argument("--max-load", type=float, default=0.5,
                    help="thread scaling is trusted only below this load average at the start")
    ap.add_argument("--max-other", type=float, default=0.2,
                    help="... and when other processes used at most this many cores in each run")
    ap.add_argument("--wait-quiet", type=float, default=0,
                    help="first wait up to this many seconds for the load average to fall")
    ap.add_argument("--no-plot", action="store_true")
    ap.add_argument("--from-csv", default="", help="no rendering: summary and plot of a CSV")
    args = ap.parse_args()
    cfg = CONFIGS[args.config]
    parts = [p for p in args.parts.split(",") if p]
    if set(parts) - {"threads", "pixels", "photons"}:
        fail(2, "--parts: threads, pixels and/or photons, not %s" % args.parts)
    out = os.path.abspath(args.out)
    os.makedirs(out, exist_ok=True)
    command = " ".join([os.path.relpath(sys.argv[0], ROOT)] + sys.argv[1:])

    if args.from_csv:
        rows = read_csv(args.from_csv)
        start = min((r["load_avg_before"] for r in rows), default=math.nan)
        print(summary(rows, out, start <= args.max_load, start, args.max_load, args.max_other,
                      command))
        if not args.no_plot:
            plot(rows, os.path.join(out, "scaling.png"))
        return

    tools = be.find_tools(args)
    work = os.path.join(out, "work")
    os.makedirs(work, exist_ok=True)
    runner = Runner(tools, work)
    scenes = scenes_for(args.config, out)
    scenes = be.select_scenes(scenes, args.scenes)
    for _, s in scenes:
        if not os.path.exists(s):
            fail(3, "%s: scene not found" % s)
    integrators = [i for i in args.integrators.split(",") if i]
    if set(integrators) - {"photon", "path", "single"}:
        fail(2, "--integrators: photon, path and/or single")
    repeat = args.repeat or cfg["repeat"]
    if args.wait_quiet > 0:
        wait_quiet(args.max_load, args.wait_quiet)
    start_load = be.load_average()
    trusted_start = start_load != "" and start_load <= args.max_load
    print("bench_scaling: %s; %d CPUs; load average %s at the start%s" %
          (command, os.cpu_count() or 0, start_load,
           "" if trusted_start else
           " (> %.2f: thread-scaling figures will NOT be called trustworthy)" % args.max_load),
          flush=True)

    cloud = dict(scenes_for("full", out))["cloud"]
    rows = []
    csv_path = os.path.join(out, "scaling.csv")
    t0 = time.time()
    if "threads" in parts:
        print("threads: %dx%d, %d runs each at --threads 1 and 2, interleaved" %
              (cfg["thread_res"][0], cfg["thread_res"][1], repeat), flush=True)
        rows += run_threads(runner, cfg, scenes, repeat, integrators)
        write_csv(csv_path, rows)
    if "pixels" in parts:
        print("pixels: the cloud at %s" % ", ".join("%dx%d" % s for s in cfg["pixel_sizes"]),
              flush=True)
        rows += run_pixels(runner, cfg, cloud, max(1, min(repeat, 2)), args.linear_threads)
        write_csv(csv_path, rows)
    if "photons" in parts:
        print("photons: the cloud with %s photons" % ", ".join(
            "%dk" % (n // 1000) for n in cfg["photon_counts"]), flush=True)
        rows += run_photons(runner, cfg, cloud, max(1, min(repeat, 2)), args.linear_threads)
        write_csv(csv_path, rows)
    # The thread count the pixel and photon runs used, as vdb_photon reported it.
    print("\n" + summary(rows, out, trusted_start, start_load, args.max_load, args.max_other,
                         command))
    print("(%.0f s; load average %s at the end)" % (time.time() - t0, be.load_average()))
    check_csv(csv_path, parts)
    written = [csv_path, os.path.join(out, "summary.txt")]
    if not args.no_plot and plot(rows, os.path.join(out, "scaling.png")):
        with open(os.path.join(out, "scaling.png"), "rb") as f:
            if f.read(8) != b"\x89PNG\r\n\x1a\n":
                fail(4, "scaling.png: not a PNG")
        written.append(os.path.join(out, "scaling.png"))
    print("wrote " + ", ".join(written))
    shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
