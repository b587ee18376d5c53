#!/usr/bin/env python3
"""Checks of the peers' scene translation rules (tools/bench_peers.py) that need no peer installed:
which scenes the peers may build, and the spot light's cosines against the loader's defaults.
Run by CTest as bench_peers_rules; exit 0 when every check holds, 1 otherwise (each failure printed).
Whether Cycles and Mitsuba render a translated scene like our reference is the benchmark's own
check (tools/bench_error.py's peer agreement), not this test's."""
import json
import math
import os
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
sys.path.insert(0, HERE)
import bench_error  # noqa: E402
import bench_peers  # noqa: E402

failures = []


def check(ok, what):
    if not ok:
        failures.append(what)
        print("FAIL: " + what)


def samples(name):
    return os.path.join(ROOT, "vdb_samples", name)


def with_scene(scene):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(scene, f)
    try:
        return bench_peers.translatable(f.name)
    finally:
        os.unlink(f.name)


# Which scenes: the benchmark's peer scenes translate; the rest name why not.
check(bench_peers.translatable(samples("cloud.json")) == "", "cloud.json translates")
lamps = bench_error.lamps_scene_json()
check(with_scene(lamps) == "", "the benchmark's cloud_lamps (point + spot) translates")
check("emission" in bench_peers.translatable(samples("fireball.json")), "fireball: emission")
for name in ("ground_shadow.json", "godrays.json", "caustic_spot.json"):
    check("surfaces" in bench_peers.translatable(samples(name)), name + ": surfaces")
quad = dict(lamps, lights=[{"type": "quad"}])
check("quad" in with_scene(quad), "a quad light is not translated")
dark_sky = dict(lamps, lights=[{"type": "environment", "visible": False}])
check("invisible" in with_scene(dark_sky), "an invisible environment is not translated")
two = dict(lamps, volumes=lamps["volumes"] * 2)
check("2 volumes" in with_scene(two), "two volumes are not translated")

# Spot cosines as src/scene/scene_loader.cpp reads them: cone 30, falloff 5 shrunk to fit.
ce, cs = bench_peers.spot_cosines({})
check(abs(ce - math.cos(math.radians(30))) < 1e-12 and abs(cs - math.cos(math.radians(25))) < 1e-12,
      "spot defaults: cone 30, falloff 5")
ce, cs = bench_peers.spot_cosines({"cone_angle": 3})
check(abs(ce - math.cos(math.radians(3))) < 1e-12 and cs == 1.0, "a 3-degree cone: falloff 3")
ce, cs = bench_peers.spot_cosines({"cone_angle": 25, "falloff_angle": 0})
check(ce == cs, "a hard-edged spot: both cosines equal")
check(bench_peers.rgb3(2) == [2.0, 2.0, 2.0] and bench_peers.rgb3([1, 2, 3]) == [1.0, 2.0, 3.0],
      "rgb3")
u = bench_peers.unit([-1.0, -1.4, -1.2])
check(abs(sum(c * c for c in u) - 1.0) < 1e-12, "unit")

if failures:
    print("test_bench_peers: %d check(s) failed" % len(failures))
    sys.exit(1)
print("test_bench_peers: all checks hold")
