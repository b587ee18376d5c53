"""vdbp-farm: submit vdb_photon renders to Slurm (job arrays) and wait for them.

    vdbp-farm submit SCENE --frames 1-60 --chunk 10 -o out/shot.####.exr [--tiles N] [--wait]
                     [--dry-run] [--opencue job.xml] [-- RENDER OPTIONS...]
    vdbp-farm wait SUMMARY.json [--timeout S]

Exit codes: 0 success, 2 usage error, 3 bad input (scene, binary, missing frame files),
4 the scheduler failed (sbatch missing or refused, a task failed), 5 the job folder or summary
could not be written, 124 `wait` timed out. docs/farm-slurm.md.
"""
import argparse
import datetime
import json
import os
import re
import shlex
import shutil
import sys

from . import opencue, slurm
from .frames import FrameRangeError, format_frame_range, has_frame_pattern, parse_frame_range, \
    substitute_frame
from .plan import binary_features, build_plan, uses_photon_map

EXIT_USAGE, EXIT_INPUT, EXIT_SCHEDULER, EXIT_OUTPUT, EXIT_TIMEOUT = 2, 3, 4, 5, 124


class Failure(Exception):
    def __init__(self, code, message):
        super().__init__(message)
        self.code = code


def log(*parts):
    print("vdbp-farm:", *parts, file=sys.stderr)


# ---------------------------------------------------------------------------------------------
# Arguments
# ---------------------------------------------------------------------------------------------

def _parser():
    p = argparse.ArgumentParser(prog="vdbp-farm", description=__doc__.split("\n")[0],
                                epilog=__doc__.split("\n\n")[-1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("submit", help="submit a frame range as a Slurm job array",
                       description="Submit SCENE's frames as a Slurm job array (one task per "
                       "chunk); options after -- go to every `vdb_photon render`.")
    s.add_argument("scene", help="scene file (.json; its .vdb files may use ####)")
    s.add_argument("--frames", required=True, help="OpenCue frame range: 1-60, 1-100x2, 1,5,10-20")
    s.add_argument("-o", "--output", required=True,
                   help="output EXR with a frame pattern: ####, %%04d or $F4")
    s.add_argument("--chunk", type=int, default=1, help="frames a task renders in turn [1]")
    s.add_argument("--tiles", type=int, default=1,
                   help="tiles a frame (render --tile I/N), merged by a dependent job [1]")
    s.add_argument("--no-shared-photons", action="store_true",
                   help="with --tiles: every tile traces its own photons instead of one photon-map "
                   "job a frame (vdb_photon photons) shared by its tiles")
    s.add_argument("--name", help="job name [the scene's file name]")
    s.add_argument("--job-dir", help="scripts, logs, tiles and summary [./farm/NAME-TIME]")
    s.add_argument("--summary", help="job summary JSON [JOB_DIR/summary.json]")
    s.add_argument("--binary", help="vdb_photon on the nodes [beside vdbp-farm, the build "
                   "tree's build/vdb_photon, else PATH]")
    s.add_argument("--partition", default="", help="Slurm partition [the cluster's default]")
    s.add_argument("--cpus-per-task", type=int, default=0,
                   help="cores a task (render --threads follows) [the cluster's default]")
    s.add_argument("--mem", default="", help="memory a task, e.g. 8G [the cluster's default]")
    s.add_argument("--time", default="", help="time limit a task, e.g. 2:00:00")
    s.add_argument("--account", default="", help="Slurm account")
    s.add_argument("--max-running", type=int, default=0, help="most tasks at once (array %%N)")
    s.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG",
                   help="another sbatch option for every job, e.g. --sbatch-arg=--qos=low")
    s.add_argument("--skip-existing", action="store_true", help="leave finished frames alone")
    s.add_argument("--no-check", action="store_true",
                   help="submit even when frames' .vdb files are missing here")
    s.add_argument("--dry-run", action="store_true",
                   help="print the sbatch scripts and the summary; submit and write nothing")
    s.add_argument("--opencue", metavar="FILE",
                   help="also write an OpenCue job spec (XML) of the same job")
    s.add_argument("--cue-show", default="vdb_photon", help="with --opencue: the show [vdb_photon]")
    s.add_argument("--cue-shot", default="default", help="with --opencue: the shot [default]")
    s.add_argument("--cue-user", default=os.environ.get("USER", "render"),
                   help="with --opencue: the user [$USER]")
    s.add_argument("--wait", action="store_true", help="wait for the job and check its outputs")
    s.add_argument("--timeout", type=float, default=0, help="with --wait: give up after S seconds")
    w = sub.add_parser("wait", help="wait for a submitted job and check its outputs")
    w.add_argument("summary", help="the job summary JSON that submit wrote")
    w.add_argument("--timeout", type=float, default=0, help="give up after S seconds [never]")
    w.add_argument("--poll", type=float, default=2.0, help="seconds between looks [2]")
    return p


def _split_render_args(argv):
    if "--" in argv:
        i = argv.index("--")
        return argv[:i], argv[i + 1:]
    return argv, []


# ---------------------------------------------------------------------------------------------
# submit
# ---------------------------------------------------------------------------------------------

def _find_binary(given):
    if given:
        path = given if os.sep in given else (shutil.which(given) or given)
    else:
        here = os.path.dirname(os.path.realpath(sys.argv[0]))
        candidates = [os.path.join(here, "vdb_photon"),                      # installed: bin/
                      os.path.join(here, os.pardir, "build", "vdb_photon")]  # source tree
        path = next((c for c in candidates if os.path.isfile(c)), None) or shutil.which("vdb_photon")
        if not path:
            raise Failure(EXIT_INPUT, "no vdb_photon binary: none beside vdbp-farm, in build/, "
                          "or on PATH; give --binary")
    path = os.path.abspath(path)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        raise Failure(EXIT_INPUT, "--binary %s: not an executable file" % path)
    return path


def _check_frames(scene, frames):
    """Frames whose volume files are missing, as {frame: [files]} (scene .json or a bare .vdb)."""
    if scene.endswith(".vdb"):
        files = [scene]
    else:
        try:
            with open(scene) as f:
                data = json.load(f)
        except (OSError, ValueError) as e:
            raise Failure(EXIT_INPUT, "%s: not a readable scene file: %s" % (scene, e))
        vols = data.get("volumes", []) if isinstance(data, dict) else []
        files = [os.path.join(os.path.dirname(scene), v["file"]) for v in vols
                 if isinstance(v, dict) and isinstance(v.get("file"), str)]
    missing = {}
    for fr in frames:
        gone = [substitute_frame(p, fr) for p in files if not os.path.exists(substitute_frame(p, fr))]
        if gone:
            missing[fr] = gone
    return missing


def _options(a):
    return slurm.SlurmOptions(partition=a.partition, cpus_per_task=a.cpus_per_task, mem=a.mem,
                              time_limit=a.time, max_running=a.max_running, account=a.account,
                              extra=a.sbatch_arg)


# Render options each task's command sets from the job (--threads follows the Slurm allocation
# unless given after --).
_OWN_RENDER_OPTIONS = {"-o", "--output", "--frame", "--frames", "--tile", "--crop", "--skip-existing"}


def _validate(a, render_args):
    try:
        frames = parse_frame_range(a.frames)
    except FrameRangeError as e:
        raise Failure(EXIT_USAGE, "--frames: %s" % e)
    if a.chunk < 1:
        raise Failure(EXIT_USAGE, "--chunk %d: must be at least 1" % a.chunk)
    if a.tiles < 1:
        raise Failure(EXIT_USAGE, "--tiles %d: must be at least 1" % a.tiles)
    if not a.output.endswith(".exr"):
        raise Failure(EXIT_USAGE, "-o %s: the output must be an .exr file" % a.output)
    if len(frames) > 1 and not has_frame_pattern(a.output):
        raise Failure(EXIT_USAGE, "-o %s: %d frames need a frame pattern (####, %%04d or $F4) in "
                      "the output name" % (a.output, len(frames)))
    if a.timeout and not a.wait:
        raise Failure(EXIT_USAGE, "--timeout needs --wait")
    for arg in render_args:
        if arg.split("=")[0] in _OWN_RENDER_OPTIONS:
            raise Failure(EXIT_USAGE, "-- %s: vdbp-farm sets %s itself"
                          % (arg, ", ".join(sorted(_OWN_RENDER_OPTIONS))))
    if not os.path.isfile(a.scene):
        raise Failure(EXIT_INPUT, "%s: no such scene file" % a.scene)
    return frames


def submit(a, render_args):
    frames = _validate(a, render_args)
    scene = os.path.abspath(a.scene)
    output = os.path.abspath(a.output)
    if not a.no_check:
        missing = _check_frames(scene, frames)
        if missing:
            first = sorted(missing)[:5]
            raise Failure(EXIT_INPUT, "%d of %d frames have missing volume files (%s%s), e.g. "
                          "frame %d: %s; render what exists with a smaller --frames, or submit "
                          "anyway with --no-check" % (
                              len(missing), len(frames), format_frame_range(sorted(missing)),
                              "" if len(missing) <= 5 else " ...", first[0], missing[first[0]][0]))
    binary = _find_binary(a.binary)
    features = binary_features(binary)
    if a.tiles > 1 and not {"tile", "merge"} <= features:
        raise Failure(EXIT_INPUT, "--tiles %d: %s has no `render --tile` or `merge` (a newer "
                      "vdb_photon has them)" % (a.tiles, binary))
    name = a.name or re.sub(r"[^A-Za-z0-9_.-]", "_", os.path.splitext(os.path.basename(scene))[0])
    stamp = datetime.datetime.now().strftime("%Y%m%d-%H%M%S")
    job_dir = os.path.abspath(a.job_dir or os.path.join("farm", "%s-%s" % (name, stamp)))
    share = (a.tiles > 1 and not a.no_shared_photons and {"photons", "photon-map"} <= features
             and uses_photon_map(scene, render_args))
    photon_dir = os.path.join(job_dir, "photons") if share else ""
    plan = build_plan(name, scene, binary, output, frames, a.chunk, a.tiles, render_args,
                      a.skip_existing, features, os.path.join(job_dir, "tiles"), photon_dir)
    opts = _options(a)

    scripts = []
    for stage in plan.stages:
        note = ("submitted with --dependency=afterok:<%s job> --kill-on-invalid-dep=yes"
                % stage.after) if stage.after else ""
        path = os.path.join(job_dir, "%s.sbatch" % stage.name)
        scripts.append((stage, path, slurm.stage_script(plan, stage, job_dir, opts, note)))

    if a.opencue:
        _write(a.opencue, opencue.job_spec(name, scene, binary, output, frames, a.chunk, a.tiles,
                                           render_args, os.path.join(job_dir, "tiles"),
                                           show=a.cue_show, shot=a.cue_shot, user=a.cue_user,
                                           cores=max(a.cpus_per_task, 1),
                                           native_frames="frames" in features,
                                           photon_dir=photon_dir))
        log("wrote the OpenCue job spec", a.opencue)

    summary = _summary(plan, job_dir, scripts, a.dry_run)
    if a.dry_run:
        for _, path, text in scripts:
            print("==> %s <==\n%s" % (path, text))
        print(json.dumps(summary, indent=2))
        return 0

    try:
        for sub in ["logs"] + (["tiles"] if a.tiles > 1 else []) + (["photons"] if share else []):
            os.makedirs(os.path.join(job_dir, sub), exist_ok=True)
        for d in sorted({os.path.dirname(p) for p in plan.outputs.values()}):
            os.makedirs(d, exist_ok=True)
    except OSError as e:
        raise Failure(EXIT_OUTPUT, "cannot create the job folders: %s" % e)
    for _, path, text in scripts:
        _write(path, text, mode=0o755)

    ids = {}
    try:
        for job, (stage, path, _) in zip(summary["jobs"], scripts):
            dep = "afterok:%s" % ids[stage.after] if stage.after else ""
            ids[stage.name] = slurm.sbatch(path, dep)
            job["job_id"], job["dependency"] = ids[stage.name], dep
            log("submitted the %s job %s (%d tasks%s)" % (
                stage.name, ids[stage.name], len(stage.tasks), ", after " + dep if dep else ""))
    except slurm.SlurmError as e:
        if ids:
            slurm.scancel(list(ids.values()))
            log("cancelled the jobs already submitted:", " ".join(ids.values()))
        raise Failure(EXIT_SCHEDULER, str(e))
    summary_path = os.path.abspath(a.summary or os.path.join(job_dir, "summary.json"))
    _write(summary_path, json.dumps(summary, indent=2) + "\n")
    print(summary_path)
    log("job summary", summary_path)
    if a.wait:
        return wait_for(summary, a.timeout or 0, 2.0)
    return 0


def _summary(plan, job_dir, scripts, dry_run):
    jobs = []
    for stage, path, _ in scripts:
        jobs.append({
            "stage": stage.name, "job_id": None, "dependency": "",
            "array": "0-%d" % (len(stage.tasks) - 1), "script": path,
            "logs": os.path.join(job_dir, "logs", "%s_<job>_<task>.log" % stage.name),
            "tasks": [{"index": t.index, "frames": t.frames,
                       **({"tile": "%d/%d" % (t.tile + 1, plan.tiles)}
                          if plan.tiles > 1 and stage.name == "render" else {}),
                       "commands": [slurm.command_text(s.argv) for s in t.steps],
                       "outputs": t.outputs} for t in stage.tasks]})
    return {"name": plan.name, "scheduler": "slurm", "dry_run": dry_run,
            "submitted": datetime.datetime.now().astimezone().isoformat(timespec="seconds"),
            "scene": plan.scene, "binary": plan.binary,
            "frames": format_frame_range(plan.frames), "chunk": plan.chunk, "tiles": plan.tiles,
            "one_process_per_chunk": plan.native_frames, "skip_existing": plan.skip_existing,
            "shared_photon_maps": any(st.name == "photons" for st in plan.stages),
            "job_dir": job_dir, "jobs": jobs,
            "outputs": {str(f): p for f, p in plan.outputs.items()}}


def _write(path, text, mode=0o644):
    """Writes a file whole or not at all."""
    tmp = "%s.tmp%d" % (path, os.getpid())
    try:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with open(tmp, "w") as f:
            f.write(text)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except OSError as e:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise Failure(EXIT_OUTPUT, "cannot write %s: %s" % (path, e))


# ---------------------------------------------------------------------------------------------
# wait
# ---------------------------------------------------------------------------------------------

def wait_for(summary, timeout, poll):
    stages = [(j["stage"], j["job_id"], len(j["tasks"])) for j in summary["jobs"]]
    if any(not job_id for _, job_id, _ in stages):
        raise Failure(EXIT_INPUT, "the summary has no job ids (a --dry-run?)")
    try:
        result = slurm.wait(stages, timeout or float("inf"), poll, report=lambda s: log(s))
    except TimeoutError as e:
        raise Failure(EXIT_TIMEOUT, "still running after %g s: %s" % (timeout, e))
    except slurm.SlurmError as e:
        raise Failure(EXIT_SCHEDULER, str(e))
    failed = {}
    for job in summary["jobs"]:
        for t in job["tasks"]:
            info = result[job["stage"]].get(t["index"], {})
            state = info.get("state", "missing")
            if state in ("COMPLETED", "UNKNOWN"):
                continue
            failed[state] = failed.get(state, 0) + 1
            what = "%s task %d (frames %s) %s" % (job["stage"], t["index"],
                                                  format_frame_range(t["frames"]), state)
            if os.path.isfile(info.get("log", "")):
                log("%s, exit %s: %s%s" % (what, info.get("exit", "?"), info["log"],
                                           _tail(info["log"])))
            else:  # it never ran (a failed dependency, or cancelled while pending)
                log("%s before it ran (%s)" % (what, info.get("reason") or "no reason given"))
    missing = [(int(f), p) for f, p in summary["outputs"].items() if not os.path.isfile(p)]
    if missing:
        log("%d of %d outputs are missing (frames %s), e.g. %s" % (
            len(missing), len(summary["outputs"]),
            format_frame_range(sorted(f for f, _ in missing)), missing[0][1]))
    if failed or missing:
        raise Failure(EXIT_SCHEDULER, "job %s failed: %s; %d of %d outputs missing" % (
            summary["name"],
            ", ".join("%d tasks %s" % (n, st.lower()) for st, n in sorted(failed.items()))
            or "every task completed", len(missing), len(summary["outputs"])))
    log("job %s done: %d frames written" % (summary["name"], len(summary["outputs"])))
    return 0


def _tail(path, lines=3):
    try:
        with open(path, errors="replace") as f:
            last = f.read().splitlines()[-lines:]
    except OSError:
        return ""
    return "".join("\n    " + line for line in last)


def wait_command(a):
    try:
        with open(a.summary) as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        raise Failure(EXIT_INPUT, "%s: not a readable job summary: %s" % (a.summary, e))
    return wait_for(summary, a.timeout, a.poll)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    own, render_args = _split_render_args(argv)
    try:
        a = _parser().parse_args(own)
    except SystemExit as e:
        return EXIT_USAGE if e.code else 0
    try:
        if a.command == "submit":
            return submit(a, render_args)
        if render_args:
            raise Failure(EXIT_USAGE, "wait takes no render options (%s)" % shlex.join(render_args))
        return wait_command(a)
    except Failure as e:
        print("vdbp-farm: error: %s" % e, file=sys.stderr)
        return e.code
    except KeyboardInterrupt:
        return 130
