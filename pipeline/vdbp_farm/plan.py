"""What a farm job runs: stages of tasks, each task a list of steps (one command per frame).

A plan is scheduler-neutral; slurm.py turns it into sbatch scripts, opencue.py into a job spec.

    render  one task per chunk of frames (per chunk and tile with tiles > 1)
    merge   with tiles > 1: one task per chunk, `vdb_photon merge` of each frame's tiles,
            after the whole render stage succeeded; the tiles are removed once merged
"""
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
    """Which farm options the vdb_photon binary has: a subset of {frames, skip-existing, tile, merge}."""
    feats = set()
    try:
        top = subprocess.run([binary, "--help"], capture_output=True, text=True, timeout=30).stdout
        render = subprocess.run([binary, "render", "--help"], capture_output=True, text=True,
                                timeout=30).stdout
    except (OSError, subprocess.TimeoutExpired):
        return feats
    for opt in ("frames", "skip-existing", "tile"):
        if "--" + opt in render:
            feats.add(opt)
    if re.search(r"^\s+merge\b", top, re.MULTILINE):
        feats.add("merge")
    return feats


def tile_path(tile_dir, output, frame, tile, tiles):
    """Where tile `tile` (0-based) of a frame goes; frame None keeps the output's frame pattern."""
    name = output if frame is None else substitute_frame(output, frame)
    stem, ext = os.path.splitext(os.path.basename(name))
    return os.path.join(tile_dir, "%s.tile%dof%d%s" % (stem, tile + 1, tiles, ext or ".exr"))


def build_plan(name, scene, binary, output, frames, chunk, tiles=1, extra_args=(),
               skip_existing=False, features=(), tile_dir=""):
    """The stages that render `frames` of `scene` into `output` (a frame pattern)."""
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
        tasks = []
        for i, group in enumerate(groups):
            for t in range(tiles):
                steps, outs = [], []
                for f in group:
                    tile = tile_path(tile_dir, output, f, t, tiles)
                    argv = base + ["-o", tile, "--frame", str(f), "--tile", "%d/%d" % (t + 1, tiles)]
                    steps.append(Step(f, argv + threads + extra, skip_if=[outputs[f], tile]))
                    outs.append(tile)
                tasks.append(Task(len(tasks), group, steps, outs, tile=t))
        stages.append(Stage("render", tasks))
        merges = []
        for i, group in enumerate(groups):
            steps = []
            for f in group:
                parts = [tile_path(tile_dir, output, f, t, tiles) for t in range(tiles)]
                steps.append(Step(f, [binary, "merge"] + parts + ["-o", outputs[f]],
                                  skip_if=[outputs[f]], remove_after=parts))
            merges.append(Task(i, group, steps, [outputs[f] for f in group]))
        stages.append(Stage("merge", merges, after="render"))
    return Plan(name, scene, binary, list(frames), chunk, tiles, outputs, stages, skip_existing,
                native)
