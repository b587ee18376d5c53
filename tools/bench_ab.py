#!/usr/bin/python3
"""Interleaved A/B renders against one cached reference image: CPU time and error.

A quick companion of bench_error.py (whose error measures and EXR reader it uses) for comparing
a few settings, or two builds, in one run on a shared machine: every configuration runs
--repeat times, round by round, each as one process; it prints the minimum and median CPU time
(user + system, os.wait4) and peak RSS, relMSE, relMSE x CPU time (lower is better: for an unbiased
estimator it is constant along a method's curve) and the mean over the medium relative to the
reference's.

    tools/bench_ab.py --ref out/ref.pfm --res 320 240 --repeat 2 vdb_samples/cloud.json \\
        'cache:--photons 500000 --spp 4' \\
        'no cache:--photons 500000 --spp 4 --set render.radiance_cache=false' \\
        'path:--integrator path --spp 64'

A configuration's arguments are passed to `vdb_photon render` (after -o, -q, --resolution);
one starting with BIN=PATH runs another binary. The reference is a PFM (vdb_photon_exr_to_pfm)
or an EXR of the same resolution.
"""
import argparse
import os
import statistics
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import bench_error as be  # noqa: E402


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scene")
    ap.add_argument("configs", nargs="+", help="label:arguments")
    ap.add_argument("--ref", required=True, help="reference image (.pfm or .exr)")
    ap.add_argument("--res", nargs=2, type=int, required=True, metavar=("W", "H"))
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--build", default=os.path.join(here, "..", "build"), help="build directory [../build]")
    a = ap.parse_args()
    tools = {"vdb_photon": os.path.join(a.build, "vdb_photon"),
             "exr_to_pfm": os.path.join(a.build, "tools", "vdb_photon_exr_to_pfm")}
    for k, p in tools.items():
        if not os.access(p, os.X_OK):
            sys.exit("bench_ab: %s not found at %s (build the project, or give --build)" % (k, p))
    tmp = tempfile.mkdtemp(prefix="bench_ab.")
    ref = (be.read_pfm(a.ref) if a.ref.endswith(".pfm")
           else be.read_exr(tools, a.ref, os.path.join(tmp, "ref.pfm"))[0])
    specs = []
    for c in a.configs:
        if ":" not in c:
            sys.exit("bench_ab: %r: expected label:arguments" % c)
        label, args = c.split(":", 1)
        binary = tools["vdb_photon"]
        if args.startswith("BIN="):
            binary, _, args = args[4:].partition(" ")
        specs.append((label, binary, args.split()))
    cpu = {label: [] for label, _, _ in specs}
    rss = {label: 0 for label, _, _ in specs}
    err = {}
    for _ in range(max(1, a.repeat)):
        for label, binary, args in specs:
            exr = os.path.join(tmp, "run.exr")
            cmd = [binary, "render", a.scene, "-o", exr, "-q", "--resolution", str(a.res[0]),
                   str(a.res[1])] + args
            p = subprocess.Popen(cmd)
            _, status, ru = os.wait4(p.pid, 0)
            if status != 0:
                sys.exit("bench_ab: %s failed (status %d): %s" % (label, status, " ".join(cmd)))
            cpu[label].append(ru.ru_utime + ru.ru_stime)
            rss[label] = max(rss[label], ru.ru_maxrss / 1024.0)
            if label not in err:  # the same seed renders the same image every round
                img, _ = be.read_exr(tools, exr, os.path.join(tmp, "run.pfm"))
                if img.shape != ref.shape:
                    sys.exit("bench_ab: %s: image %dx%d, reference %s %dx%d"
                             % (label, img.shape[1], img.shape[0], a.ref, ref.shape[1], ref.shape[0]))
                err[label] = be.errors(img, ref)
    print("load average %.2f" % os.getloadavg()[0])
    for label, _, _ in specs:
        c, e = cpu[label], err[label]
        print("%-32s cpu min %7.2f med %7.2f  relMSE %.3e  relMSE*cpu %.2e  mean %.4f  peak %5.0f MiB"
              % (label, min(c), statistics.median(c), e["relmse"], e["relmse"] * min(c), e["mean_ratio"],
                 rss[label]))


if __name__ == "__main__":
    main()
