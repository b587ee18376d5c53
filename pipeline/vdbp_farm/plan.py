"""What a farm job runs: stages of tasks, each task a list of steps (one command per frame).

A plan is scheduler-neutral; slurm.py turns it into sbatch scripts, opencue.py into a job spec.

    photons with tiles > 1 (and a vdb_photon that has it): one task per chunk, a photon map
            per frame (`vdb_photon photons`) for the frame's tiles to share
    render  one task per chunk of frames (per chunk and tile with tiles > 1), after photons
    merge   with tiles > 1: one task per chunk, `vdb_photon merge` of each frame's tiles,
            after the whole render stage succeeded; tiles and photon map are removed once merged
"""
import json
import os
import re
import subprocess
from dataclasses import dataclass, field

from .frames import chunks, format_frame_range, substitute_frame

# Stands for the task's thread count in a command; each scheduler spells it its own way.
THREADS = object()


@dataclass
class Step:
    frame: object           # the frame number, or the task's frame range in one process
    argv: list              # the command (THREADS may stand in it)
    skip_if: list = field(default_factory=list)   # with skip-existing: skip when one exists
    remove_after: list = field(default_factory=list)  # deleted once the command succeeded


@dataclass
class Task:
    index: int
    frames: list
    steps: list
    outputs: list
    tile: int = 0


@dataclass
class Stage:
    name: str
    tasks: list
    after: str = ""         # the stage that must have succeeded first


@dataclass
class Plan:
    name: str
    scene: str
    binary: str
    frames: list
    chunk: int
    tiles: int
    outputs: dict           # frame -> final image
    stages: list
    skip_existing: bool
    native_frames: bool     # one process per chunk (`render --frames`) rather than one per frame


def binary_features(binary):
    """Which farm options the vdb_photon binary has: a subset of {frames, skip-existing, tile,
    merge, photons, photon-map}."""
    feats = set()
    try:
        top = subprocess.run([binary, "--help"], capture_output=True, text=True, timeout=30).stdout
        render = subprocess.run([binary, "render", "--help"], capture_output=True, text=True,
                                timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        return feats
    for opt in ("frames", "skip-existing", "tile", "photon-map"):
        if "--" + opt in render:
            feats.add(opt)
    for sub in ("merge", "photons"):
        if re.search(r"^\s+%s\b" % sub, top, re.MULTILINE):
            feats.add(sub)
    return feats


def frame_file(folder, output, frame, suffix):
    """`output`'s name for `frame` (None keeps the frame pattern) in `folder`, its .exr replaced
    by `suffix`."""
    name = output if frame is None else substitute_frame(output, frame)
    return os.path.join(folder, os.path.splitext(os.path.basename(name))[0] + suffix)


def tile_path(tile_dir, output, frame, tile, tiles):
    """Where tile `tile` (0-based) of a frame goes; frame None keeps the output's frame pattern."""
    return frame_file(tile_dir, output, frame, ".tile%dof%d.exr" % (tile + 1, tiles))


# The render options that `vdb_photon photons` takes too (with a value, or flags): the photon
# stage gets these of the options after --, the rest only affect the camera pass.
_PHOTON_VALUE_OPTIONS = {"--photons", "--seed", "--set", "--up", "--max-memory", "--ocio",
                         "--rendering-space", "--missing-frames"}
_PHOTON_FLAGS = {"--levelset-as-fog", "-v", "--verbose", "-q", "--quiet"}


def photon_options(args):
    kept, i = [], 0
    while i < len(args):
        name = args[i].split("=")[0]
        takes_value = name in _PHOTON_VALUE_OPTIONS and "=" not in args[i]
        if name in _PHOTON_VALUE_OPTIONS or name in _PHOTON_FLAGS:
            kept += args[i:i + 1 + takes_value]
        i += 1 + takes_value if name in _PHOTON_VALUE_OPTIONS else 1
    return kept


def uses_photon_map(scene, extra_args):
    """Whether the render traces photons: the photon integrator (the default) by the options after
    -- or else by the scene's render.integrator."""
    args = list(extra_args)
    for i, a in enumerate(args):
        if a == "--integrator" and i + 1 < len(args):
            return args[i + 1] == "photon"
        if a.startswith("--integrator="):
            return a.split("=", 1)[1] == "photon"
    try:
        with open(scene) as f:
            data = json.load(f)
        return data.get("render", {}).get("integrator", "photon") == "photon"
    except (OSError, ValueError, AttributeError):
        return True


def build_plan(name, scene, binary, output, frames, chunk, tiles=1, extra_args=(),
               skip_existing=False, features=(), tile_dir="", photon_dir=""):
    """The stages that render `frames` of `scene` into `output` (a frame pattern). With tiles and
    a photon_dir, a photons stage first writes each frame's photon map there, for its tiles."""
    groups = chunks(frames, chunk)
    outputs = {f: substitute_frame(output, f) for f in frames}
    base = [binary, "render", scene]
    extra = list(extra_args)
    threads = [] if any(a == "--threads" or a.startswith("--threads=") for a in extra) else \
        ["--threads", THREADS]
    stages = []
    native = tiles == 1 and "frames" in features and ("skip-existing" in features or not skip_existing)
    if tiles == 1:
        tasks = []
        for i, group in enumerate(groups):
            outs = [outputs[f] for f in group]
            if native:
                spec = format_frame_range(group)
                argv = base + ["-o", output, "--frames", spec] + threads + extra
                if skip_existing:
                    argv.append("--skip-existing")
                steps = [Step(spec, argv)]
            else:
                steps = [Step(f, base + ["-o", outputs[f], "--frame", str(f)] + threads + extra,
                              skip_if=[outputs[f]]) for f in group]
            tasks.append(Task(i, group, steps, outs))
        stages.append(Stage("render", tasks))
    else:
        maps = {}
        if photon_dir:
            maps = {f: frame_file(photon_dir, output, f, ".photons") for f in frames}
            photon_base = [binary, "photons", scene]
            photon_extra = photon_options(extra)
            tasks = []
            for i, group in enumerate(groups):
                steps = [Step(f, photon_base + ["-o", maps[f], "--frame", str(f)] + threads +
                              photon_extra, skip_if=[outputs[f], maps[f]]) for f in group]
                tasks.append(Task(i, group, steps, [maps[f] for f in group]))
            stages.append(Stage("photons", tasks))
        tasks = []
        for i, group in enumerate(groups):
            for t in range(tiles):
                steps, outs = [], []
                for f in group:
                    tile = tile_path(tile_dir, output, f, t, tiles)
                    argv = base + ["-o", tile, "--frame", str(f), "--tile", "%d/%d" % (t + 1, tiles)]
                    if f in maps:
                        argv += ["--photon-map", maps[f]]
                    steps.append(Step(f, argv + threads + extra, skip_if=[outputs[f], tile]))
                    outs.append(tile)
                tasks.append(Task(len(tasks), group, steps, outs, tile=t))
        stages.append(Stage("render", tasks, after="photons" if maps else ""))
        merges = []
        for i, group in enumerate(groups):
            steps = []
            for f in group:
                parts = [tile_path(tile_dir, output, f, t, tiles) for t in range(tiles)]
                steps.append(Step(f, [binary, "merge"] + parts + ["-o", outputs[f]],
                                  skip_if=[outputs[f]],
                                  remove_after=parts + ([maps[f]] if f in maps else [])))
            merges.append(Task(i, group, steps, [outputs[f] for f in group]))
        stages.append(Stage("merge", merges, after="render"))
    return Plan(name, scene, binary, list(frames), chunk, tiles, outputs, stages, skip_existing,
                native)
