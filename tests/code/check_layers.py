#!/usr/bin/env python3
"""vdb_photon's source folders are layers: a file may include its own folder's headers and those
of the folders below it, never one above. The order (lowest first):

    core, film, color, io, media, lights, surfaces, photons, scene, integrators, render,
    compare, cli

core is the base (errors, maths, logging, files); film holds the image and camera; color
converts images; io reads and writes files (VDB, EXR, PNG); media, lights and surfaces are the
scene's parts, each with its own description (*_desc.h); photons is pass 1; scene loads a
description into those parts; integrators are pass 2; render runs a frame's lifecycle; compare
and cli are the tools on top.

Usage: check_layers.py SOURCE_DIR   (exit 0: no upward include; 1: each one listed)
"""
import os
import re
import sys

LAYERS = ["core", "film", "color", "io", "media", "lights", "surfaces", "photons", "scene",
          "integrators", "render", "compare", "cli"]
RANK = {name: i for i, name in enumerate(LAYERS)}
INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/[^"]+"')


def upward_includes(src):
    found = []
    for folder in sorted(os.listdir(src)):
        path = os.path.join(src, folder)
        if not os.path.isdir(path):
            continue
        if folder not in RANK:
            found.append("%s/: a folder that is not a layer (add it to %s)" % (folder, __file__))
            continue
        for name in sorted(os.listdir(path)):
            if not name.endswith((".h", ".cpp", ".h.in")):
                continue
            with open(os.path.join(path, name), encoding="utf-8") as f:
                for number, line in enumerate(f, 1):
                    m = INCLUDE.match(line)
                    if not m or m.group(1) not in RANK:
                        continue
                    if RANK[m.group(1)] > RANK[folder]:
                        found.append("src/%s/%s:%d includes %s/, a layer above %s/" %
                                     (folder, name, number, m.group(1), folder))
    return found


def main():
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    src = os.path.join(sys.argv[1], "src")
    if not os.path.isdir(src):
        print("check_layers: %s: no src/ folder" % sys.argv[1], file=sys.stderr)
        return 2
    found = upward_includes(src)
    for f in found:
        print("check_layers: " + f, file=sys.stderr)
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
