"""Slurm: a plan's stages as sbatch job arrays, their submission, and waiting for them.

Each stage is one job array (`sbatch --array=0-(N-1)`), task i running the steps of the plan's
task i; a stage with `after` is submitted with `--dependency=afterok:<job>` and
`--kill-on-invalid-dep=yes`, so it is cancelled rather than left pending when a task before it
fails. Finished jobs are read back with `scontrol show job` (no accounting database needed).
"""
import os
import re
import shlex
import shutil
import subprocess
import time
from dataclasses import dataclass, field

from .frames import format_frame_range
from .plan import THREADS


class SlurmError(RuntimeError):
    """sbatch or scontrol is missing or refused."""


@dataclass
class SlurmOptions:
    partition: str = ""
    cpus_per_task: int = 0
    mem: str = ""
    time_limit: str = ""
    max_running: int = 0
    account: str = ""
    extra: list = field(default_factory=list)   # further sbatch options, e.g. --qos=low


def _word(arg):
    return '"$THREADS"' if arg is THREADS else shlex.quote(str(arg))


def command_text(argv):
    """A command as the script spells it."""
    return " ".join(_word(a) for a in argv)


_STEP_FUNCTION = r'''
# step FRAME [SKIP_IF_EXISTS...] -- COMMAND...   runs one frame's command; its first failure is
# the task's exit code, and the task goes on with its other frames.
status=0
step() {
  local frame=$1 skip=0
  shift
  while [[ $1 != -- ]]; do
    [[ $SKIP_EXISTING == 1 && -s $1 ]] && skip=1
    shift
  done
  shift
  if (( skip )); then echo "vdbp-farm: frame $frame: output exists, skipped"; return 0; fi
  echo "vdbp-farm: frame $frame: $*"
  "$@"
  local rc=$?
  if (( rc != 0 )); then
    echo "vdbp-farm: frame $frame: failed with exit code $rc" >&2
    (( status == 0 )) && status=$rc
    return $rc
  fi
}
'''


def stage_script(plan, stage, job_dir, opts, dependency_note=""):
    """The sbatch script of one stage."""
    log = os.path.join(job_dir, "logs", "%s_%%A_%%a.log" % stage.name)
    lines = ["#!/bin/bash",
             "# vdb_photon %s stage of job '%s' (%d tasks), written by pipeline/vdbp-farm."
             % (stage.name, plan.name, len(stage.tasks)),
             "# Frames %s, %d a task%s." % (
                 format_frame_range(plan.frames), plan.chunk,
                 ", %d tiles a frame" % plan.tiles if plan.tiles > 1 else "")]
    if dependency_note:
        lines.append("# " + dependency_note)
    array = "0-%d" % (len(stage.tasks) - 1)
    if opts.max_running:
        array += "%%%d" % opts.max_running
    sb = ["--job-name=%s-%s" % (plan.name, stage.name), "--array=" + array,
          "--output=" + log, "--chdir=" + job_dir, "--nodes=1", "--ntasks=1"]
    if opts.cpus_per_task:
        sb.append("--cpus-per-task=%d" % opts.cpus_per_task)
    for key, value in (("partition", opts.partition), ("mem", opts.mem),
                       ("time", opts.time_limit), ("account", opts.account)):
        if value:
            sb.append("--%s=%s" % (key, value))
    sb += list(opts.extra)
    lines += ["#SBATCH " + s for s in sb]
    lines += ["set -uo pipefail",
              "trap 'echo \"vdbp-farm: task interrupted (SIGTERM)\" >&2; exit 143' TERM",
              "trap 'echo \"vdbp-farm: task interrupted (SIGINT)\" >&2; exit 130' INT",
              "THREADS=${SLURM_CPUS_PER_TASK:-0}",
              "SKIP_EXISTING=%d" % (1 if plan.skip_existing else 0)]
    lines += _STEP_FUNCTION.strip("\n").split("\n")
    lines += ["", 'case "${SLURM_ARRAY_TASK_ID:?this script runs as a Slurm array task}" in']
    for task in stage.tasks:
        what = "frames %s" % format_frame_range(task.frames)
        if plan.tiles > 1 and stage.name == "render":
            what += ", tile %d/%d" % (task.tile + 1, plan.tiles)
        lines.append("  %d)  # %s" % (task.index, what))
        for s in task.steps:
            call = "    step " + " ".join([shlex.quote(str(s.frame))] +
                                          [shlex.quote(p) for p in s.skip_if] +
                                          ["--", command_text(s.argv)])
            if s.remove_after:
                call += " && rm -f -- " + " ".join(shlex.quote(p) for p in s.remove_after)
            lines.append(call)
        lines.append("    ;;")
    lines += ['  *) echo "vdbp-farm: no task $SLURM_ARRAY_TASK_ID in this job" >&2; exit 2 ;;',
              "esac", 'exit "$status"', ""]
    return "\n".join(lines)


def _tool(name):
    path = shutil.which(name)
    if not path:
        raise SlurmError("%s not found on PATH: install Slurm's client commands (Debian: "
                         "slurm-client) or run with --dry-run to only write the scripts" % name)
    return path


def sbatch(script_path, dependency=""):
    """Submits one script; returns its job id."""
    cmd = [_tool("sbatch"), "--parsable"]
    if dependency:
        cmd += ["--dependency=" + dependency, "--kill-on-invalid-dep=yes"]
    cmd.append(script_path)
    try:
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        raise SlurmError("sbatch %s: no answer from slurmctld in 120 s" % script_path)
    if r.returncode != 0:
        msg = (r.stderr.strip() or r.stdout.strip() or "no message").splitlines()[-1]
        raise SlurmError("sbatch %s failed (exit %d): %s" % (script_path, r.returncode, msg))
    job_id = r.stdout.strip().split(";")[0]
    if not job_id.isdigit():
        raise SlurmError("sbatch %s: unexpected answer '%s'" % (script_path, r.stdout.strip()))
    return job_id


def scancel(job_ids):
    path = shutil.which("scancel")
    if path and job_ids:
        subprocess.run([path] + list(job_ids), capture_output=True, timeout=60)


# ---------------------------------------------------------------------------------------------
# Reading jobs back
# ---------------------------------------------------------------------------------------------

FINISHED = {"COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "NODE_FAIL", "PREEMPTED",
            "OUT_OF_MEMORY", "BOOT_FAIL", "DEADLINE", "SPECIAL_EXIT"}


def _task_ids(text):
    """Array task ids of a record: '3', '0-3', '0-7%2', '1,3-4'."""
    ids = []
    for part in text.split("%")[0].split(","):
        if "-" in part:
            a, b = part.split("-")[:2]
            ids += list(range(int(a), int(b.split(":")[0]) + 1))
        elif part.isdigit():
            ids.append(int(part))
    return ids


def job_tasks(job_id):
    """{task id: {state, exit, reason, log}} of a job array from `scontrol show job`; None when
    Slurm no longer knows the job."""
    r = subprocess.run([_tool("scontrol"), "show", "job", "-o", job_id], capture_output=True,
                       text=True, timeout=60)
    if r.returncode != 0:
        if "Invalid job id" in r.stderr:
            return None
        raise SlurmError("scontrol show job %s failed: %s" % (job_id, r.stderr.strip()))
    tasks = {}
    for line in r.stdout.splitlines():
        fields = dict(re.findall(r"(\w+)=(\S*)", line))
        if "JobState" not in fields:
            continue
        info = {"state": fields["JobState"], "exit": fields.get("ExitCode", ""),
                "reason": fields.get("Reason", ""), "log": fields.get("StdOut", "")}
        for i in _task_ids(fields.get("ArrayTaskId", "0")):
            tasks[i] = info
    return tasks


def wait(stages, timeout, poll=2.0, report=print):
    """Waits for the submitted stages ([(name, job id, task count)]) to finish.

    Returns {name: {task id: info}}; raises TimeoutError after `timeout` seconds."""
    deadline = time.monotonic() + timeout
    last = ""
    while True:
        result, done = {}, True
        for name, job_id, count in stages:
            tasks = job_tasks(job_id)
            if tasks is None:  # purged (MinJobAge): count it as finished, outputs decide
                tasks = {i: {"state": "UNKNOWN", "exit": "", "reason": "", "log": ""}
                         for i in range(count)}
            result[name] = tasks
            if len(tasks) < count or any(t["state"] not in FINISHED | {"UNKNOWN"}
                                         for t in tasks.values()):
                done = False
        line = "; ".join("%s job %s: %s" % (n, j, _counts(result[n])) for n, j, _ in stages)
        if line != last:
            report(line)
            last = line
        if done:
            return result
        if time.monotonic() > deadline:
            raise TimeoutError(line)
        time.sleep(poll)


def _counts(tasks):
    by = {}
    for t in tasks.values():
        by[t["state"]] = by.get(t["state"], 0) + 1
    return ", ".join("%d %s" % (n, s.lower()) for s, n in sorted(by.items())) or "no tasks"
