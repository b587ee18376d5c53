"""vdbp-farm submit / wait against stand-ins for sbatch, scontrol, scancel and vdb_photon.

The stand-ins record how they were called; the generated sbatch scripts are also run by bash with
SLURM_ARRAY_TASK_ID set, so the scripts themselves are tested, not only their text. The real
Slurm run is pipeline/ci/slurm_test.sh.
"""
import contextlib
import io
import json
import os
import shutil
import subprocess
import tempfile
import unittest
import xml.etree.ElementTree as ET

from vdbp_farm import cli

FAKE_RENDERER = r'''#!/bin/bash
# vdb_photon stand-in: help text with the features in $FAKE_FEATURES; writes its -o file.
if [[ $1 == --help ]]; then
  printf 'Subcommands:\n  render  Render\n  info  List\n'
  [[ $FAKE_FEATURES == *merge* ]] && printf '  merge  Assemble tiles\n'
  [[ $FAKE_FEATURES == *photons* ]] && printf '  photons  Trace pass 1\n'
  exit 0
fi
if [[ $2 == --help ]]; then
  echo "  --frame INT"
  [[ $FAKE_FEATURES == *frames* ]] && echo "  --frames TEXT  --skip-existing"
  [[ $FAKE_FEATURES == *tile* ]] && echo "  --tile TEXT"
  [[ $FAKE_FEATURES == *photons* ]] && echo "  --photon-map TEXT"
  exit 0
fi
echo "$*" >>"$FAKE_LOG"
while [[ $# -gt 0 ]]; do [[ $1 == -o ]] && out=$2; shift; done
[[ -n $FAKE_FAIL && $out == *$FAKE_FAIL* ]] && { echo "vdb_photon: error: no such file" >&2; exit 3; }
printf 'v/1\001' >"$out"
'''

FAKE_SBATCH = r'''#!/bin/bash
echo "$*" >>"$FAKE_LOG.sbatch"
n=$(wc -l <"$FAKE_LOG.sbatch")
if [[ $n == "${FAKE_SBATCH_FAIL_AT:-}" ]]; then
  echo "sbatch: error: Batch job submission failed: Invalid partition name specified" >&2; exit 1
fi
echo "$((n + 100))"
'''

FAKE_SCANCEL = '#!/bin/bash\necho "$*" >>"$FAKE_LOG.scancel"\n'
# scontrol show job -o ID: the records of $FAKE_JOBS for that job.
FAKE_SCONTROL = '#!/bin/bash\ngrep "ArrayJobId=$4 " "$FAKE_JOBS" || true\n'


def read_json(path):
    with open(path) as f:
        return json.load(f)


class SubmitTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="vdbp-farm-test.")
        self.bin = os.path.join(self.tmp, "bin")
        os.makedirs(self.bin)
        self.renderer = self._script("vdb_photon", FAKE_RENDERER)
        for name, text in (("sbatch", FAKE_SBATCH), ("scancel", FAKE_SCANCEL),
                           ("scontrol", FAKE_SCONTROL)):
            self._script(name, text, self.bin)
        self.log = os.path.join(self.tmp, "calls")
        self.env = {"PATH": self.bin + ":/usr/bin:/bin", "FAKE_LOG": self.log,
                    "FAKE_FEATURES": "", "FAKE_JOBS": os.path.join(self.tmp, "jobs")}
        self.saved = dict(os.environ)
        os.environ.update(self.env)
        seq = os.path.join(self.tmp, "seq")
        os.makedirs(seq)
        for f in (1, 2, 3, 4):
            open(os.path.join(seq, "frame_%04d.vdb" % f), "w").close()
        self.scene = os.path.join(seq, "shot.json")
        with open(self.scene, "w") as f:
            json.dump({"volumes": [{"file": "frame_####.vdb"}]}, f)
        self.out = os.path.join(self.tmp, "renders", "shot.####.exr")
        self.job = os.path.join(self.tmp, "job")

    def tearDown(self):
        os.environ.clear()
        os.environ.update(self.saved)
        shutil.rmtree(self.tmp)

    def _script(self, name, text, where=None):
        path = os.path.join(where or self.tmp, name)
        with open(path, "w") as f:
            f.write(text)
        os.chmod(path, 0o755)
        return path

    def run_cli(self, *args):
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            code = cli.main(list(args))
        return code, out.getvalue(), err.getvalue()

    def submit(self, *extra):
        return self.run_cli("submit", self.scene, "--frames", "1-4", "--chunk", "2", "-o", self.out,
                            "--binary", self.renderer, "--job-dir", self.job, *extra)

    def lines(self, suffix=""):
        try:
            with open(self.log + suffix) as f:
                return f.read().splitlines()
        except FileNotFoundError:
            return []

    def run_task(self, script, index):
        env = dict(os.environ, SLURM_ARRAY_TASK_ID=str(index), SLURM_CPUS_PER_TASK="3")
        return subprocess.run(["bash", script], env=env, capture_output=True, text=True).returncode

    # -----------------------------------------------------------------------------------------

    def test_dry_run_prints_the_scripts_and_writes_nothing(self):
        code, out, _ = self.submit("--dry-run", "--", "--spp", "2")
        self.assertEqual(code, 0)
        self.assertIn("#SBATCH --array=0-1", out)
        self.assertIn("--frame 3 --threads \"$THREADS\" --spp 2", out)
        self.assertIn('"dry_run": true', out)
        _, out, _ = self.submit("--dry-run", "--", "--threads", "5")
        self.assertIn("--frame 3 --threads 5", out)  # the user's, not the allocation's
        self.assertFalse(os.path.exists(self.job))
        self.assertEqual(self.lines(".sbatch"), [])

    def test_submit_writes_scripts_and_summary_and_the_tasks_render(self):
        code, out, _ = self.submit("--partition", "farm", "--cpus-per-task", "3")
        self.assertEqual(code, 0)
        summary = read_json(os.path.join(self.job, "summary.json"))
        self.assertEqual(out.strip(), os.path.join(self.job, "summary.json"))
        self.assertEqual(summary["jobs"][0]["job_id"], "101")
        self.assertEqual([t["frames"] for t in summary["jobs"][0]["tasks"]], [[1, 2], [3, 4]])
        self.assertEqual(self.lines(".sbatch"), ["--parsable " + os.path.join(self.job, "render.sbatch")])
        script = os.path.join(self.job, "render.sbatch")
        with open(script) as f:
            text = f.read()
        self.assertIn("#SBATCH --partition=farm", text)
        self.assertIn("#SBATCH --cpus-per-task=3", text)
        # Task 1 renders frames 3 and 4, with the task's cores as --threads.
        self.assertEqual(self.run_task(script, 1), 0)
        calls = self.lines()
        self.assertEqual(len(calls), 2)
        self.assertIn("--frame 3 --threads 3", calls[0])
        for f in (3, 4):
            self.assertTrue(os.path.isfile(summary["outputs"][str(f)]))
        self.assertFalse(os.path.exists(summary["outputs"]["1"]))
        self.assertEqual(self.run_task(script, 7), 2)  # no such task

    def test_a_failed_frame_fails_the_task_after_the_others(self):
        self.submit()
        os.environ["FAKE_FAIL"] = "0003"
        self.assertEqual(self.run_task(os.path.join(self.job, "render.sbatch"), 1), 3)
        self.assertTrue(os.path.isfile(self.out.replace("####", "0004")))

    def test_skip_existing_leaves_finished_frames_alone(self):
        self.submit("--skip-existing")
        os.makedirs(os.path.dirname(self.out), exist_ok=True)
        with open(self.out.replace("####", "0003"), "w") as f:
            f.write("done")
        self.assertEqual(self.run_task(os.path.join(self.job, "render.sbatch"), 1), 0)
        self.assertEqual(len(self.lines()), 1)
        self.assertIn("--frame 4", self.lines()[0])

    def test_one_process_per_chunk_when_the_binary_has_frames(self):
        os.environ["FAKE_FEATURES"] = "frames"
        code, out, _ = self.submit("--dry-run")
        self.assertEqual(code, 0)
        self.assertIn("-o '%s' --frames 3-4" % self.out, out)
        self.assertNotIn("--frame 3", out)

    def test_tiles_submit_a_dependent_merge_that_removes_the_tiles(self):
        os.environ["FAKE_FEATURES"] = "frames tile merge"
        code, _, _ = self.submit("--tiles", "2")
        self.assertEqual(code, 0)
        calls = self.lines(".sbatch")
        self.assertEqual(len(calls), 2)
        self.assertIn("--dependency=afterok:101 --kill-on-invalid-dep=yes", calls[1])
        summary = read_json(os.path.join(self.job, "summary.json"))
        render, merge = summary["jobs"]
        self.assertEqual(len(render["tasks"]), 4)  # 2 chunks x 2 tiles
        self.assertEqual(render["tasks"][1]["tile"], "2/2")
        self.assertEqual(merge["dependency"], "afterok:101")
        for i in range(4):
            self.assertEqual(self.run_task(render["script"], i), 0)
        tiles = os.listdir(os.path.join(self.job, "tiles"))
        self.assertEqual(len(tiles), 8)
        self.assertTrue(any("--tile 2/2" in c for c in self.lines()))
        for i in range(2):
            self.assertEqual(self.run_task(merge["script"], i), 0)
        self.assertEqual(os.listdir(os.path.join(self.job, "tiles")), [])
        self.assertTrue(any(c.startswith("merge ") for c in self.lines()))

    def test_tiles_share_one_photon_map_a_frame(self):
        os.environ["FAKE_FEATURES"] = "frames tile merge photons"
        code, _, err = self.submit("--tiles", "2", "--", "--spp", "4", "--photons", "900",
                                   "--seed=5")
        self.assertEqual(code, 0, err)
        calls = self.lines(".sbatch")
        self.assertEqual(len(calls), 3)
        self.assertIn("--dependency=afterok:101 ", calls[1])
        self.assertIn("--dependency=afterok:102 ", calls[2])
        summary = read_json(os.path.join(self.job, "summary.json"))
        self.assertTrue(summary["shared_photon_maps"])
        photons, render, merge = summary["jobs"]
        self.assertEqual([j["stage"] for j in summary["jobs"]], ["photons", "render", "merge"])
        # The photon stage gets the photon options only; the tiles read its maps.
        self.assertIn("--photons 900 --seed=5", photons["tasks"][0]["commands"][0])
        self.assertNotIn("--spp", photons["tasks"][0]["commands"][0])
        self.assertIn("--photon-map %s" % photons["tasks"][0]["outputs"][0],
                      render["tasks"][0]["commands"][0])
        for job in (photons, render, merge):
            for t in job["tasks"]:
                self.assertEqual(self.run_task(job["script"], t["index"]), 0)
        self.assertEqual(os.listdir(os.path.join(self.job, "photons")), [])  # removed once merged
        for f in range(1, 5):
            self.assertTrue(os.path.isfile(summary["outputs"][str(f)]))
        # Not with --no-shared-photons, nor for an integrator without photons.
        self.job += "2"
        self.assertEqual(self.submit("--tiles", "2", "--no-shared-photons")[0], 0)
        self.assertFalse(read_json(os.path.join(self.job, "summary.json"))["shared_photon_maps"])
        self.job += "3"
        self.assertEqual(self.submit("--tiles", "2", "--", "--integrator", "path")[0], 0)
        self.assertFalse(read_json(os.path.join(self.job, "summary.json"))["shared_photon_maps"])

    def test_tiles_need_a_binary_that_has_them(self):
        code, _, err = self.submit("--tiles", "2")
        self.assertEqual(code, 3)
        self.assertIn("has no `render --tile` or `merge`", err)

    def test_sbatch_missing_is_a_clear_error(self):
        os.environ["PATH"] = os.path.join(self.tmp, "seq")  # no sbatch there
        code, _, err = self.submit()
        self.assertEqual(code, 4)
        self.assertIn("sbatch not found on PATH", err)
        self.assertIn("--dry-run", err)

    def test_a_refused_merge_cancels_the_render_job(self):
        os.environ["FAKE_FEATURES"] = "tile merge"
        os.environ["FAKE_SBATCH_FAIL_AT"] = "2"
        code, _, err = self.submit("--tiles", "2")
        self.assertEqual(code, 4)
        self.assertIn("Invalid partition name specified", err)
        self.assertEqual(self.lines(".scancel"), ["101"])
        self.assertFalse(os.path.exists(os.path.join(self.job, "summary.json")))

    def test_bad_input_and_usage(self):
        os.remove(os.path.join(self.tmp, "seq", "frame_0003.vdb"))
        code, _, err = self.submit()
        self.assertEqual(code, 3)
        self.assertIn("1 of 4 frames have missing volume files (3)", err)
        self.assertEqual(self.submit("--no-check")[0], 0)
        code, _, err = self.submit("--", "--frame", "3")
        self.assertEqual((code, "vdbp-farm sets" in err), (2, True))
        self.out = os.path.join(self.tmp, "still.exr")
        code, _, err = self.submit()
        self.assertEqual(code, 2)
        self.assertIn("need a frame pattern", err)
        code, _, err = self.run_cli("submit", self.scene, "--frames", "1-x", "-o", "a.####.exr")
        self.assertEqual(code, 2)
        code, _, err = self.run_cli("submit", "nope.json", "--frames", "1", "-o", "a.exr")
        self.assertEqual((code, "no such scene file" in err), (3, True))

    def test_wait_reads_the_tasks_back(self):
        self.submit()
        summary = os.path.join(self.job, "summary.json")
        jobs = self.env["FAKE_JOBS"]
        task_log = os.path.join(self.tmp, "task1.log")
        with open(task_log, "w") as f:
            f.write("vdbp-farm: frame 3: ...\nvdb_photon: error: frame_0003.vdb: no such file\n")
        with open(jobs, "w") as f:
            f.write("JobId=101 ArrayJobId=101 ArrayTaskId=0 JobState=COMPLETED ExitCode=0:0\n"
                    "JobId=102 ArrayJobId=101 ArrayTaskId=1 JobState=FAILED ExitCode=3:0 "
                    "StdOut=%s\n" % task_log)
        code, _, err = self.run_cli("wait", summary, "--poll", "0.01")
        self.assertEqual(code, 4)
        self.assertIn("render task 1 (frames 3-4) FAILED, exit 3:0: " + task_log, err)
        self.assertIn("    vdb_photon: error: frame_0003.vdb: no such file", err)  # the log's end
        self.assertIn("4 of 4 outputs are missing", err)
        self.assertIn("1 tasks failed; 4 of 4 outputs missing", err)
        with open(jobs, "w") as f:  # cancelled while pending: no log, the reason instead
            f.write("JobId=101 ArrayJobId=101 ArrayTaskId=0-1 JobState=CANCELLED ExitCode=0:0 "
                    "Reason=DependencyNeverSatisfied StdOut=/x/render_101_4294967294.log\n")
        code, _, err = self.run_cli("wait", summary, "--poll", "0.01")
        self.assertEqual(code, 4)
        self.assertIn("render task 0 (frames 1-2) CANCELLED before it ran (DependencyNeverSatisfied)",
                      err)
        with open(jobs, "w") as f:
            f.write("JobId=101 ArrayJobId=101 ArrayTaskId=0-1 JobState=PENDING Reason=Priority\n")
        code, _, err = self.run_cli("wait", summary, "--poll", "0.01", "--timeout", "0.05")
        self.assertEqual(code, 124)
        with open(jobs, "w") as f:
            f.write("JobId=101 ArrayJobId=101 ArrayTaskId=0 JobState=COMPLETED ExitCode=0:0\n"
                    "JobId=102 ArrayJobId=101 ArrayTaskId=1 JobState=COMPLETED ExitCode=0:0\n")
        for t in (0, 1):
            self.run_task(os.path.join(self.job, "render.sbatch"), t)
        code, _, err = self.run_cli("wait", summary, "--poll", "0.01")
        self.assertEqual(code, 0, err)
        self.assertIn("4 frames written", err)

    def test_opencue_job_spec(self):
        os.environ["FAKE_FEATURES"] = "tile merge"
        spec = os.path.join(self.tmp, "job.xml")
        code, _, _ = self.submit("--tiles", "2", "--dry-run", "--opencue", spec, "--", "--spp", "4")
        self.assertEqual(code, 0)
        root = ET.parse(spec).getroot()
        layers = root.findall("./job/layers/layer")
        self.assertEqual([l.get("name") for l in layers], ["render_tile1", "render_tile2", "merge"])
        self.assertEqual(layers[0].findtext("range"), "1-4")
        self.assertEqual(layers[0].findtext("chunk"), "1")  # one frame a command without --frames
        cmd = layers[1].findtext("cmd")
        self.assertIn("--frame #IFRAME# --tile 2/2", cmd)
        self.assertIn("shot.#ZFRAME#.tile2of2.exr", cmd)
        self.assertIn("--spp 4", cmd)
        self.assertIn("-o '%s'" % self.out.replace("####", "#ZFRAME#"), layers[2].findtext("cmd"))
        deps = root.findall("./depends/depend")
        self.assertEqual([(d.get("type"), d.findtext("onlayer")) for d in deps],
                         [("FRAME_BY_FRAME", "render_tile1"), ("FRAME_BY_FRAME", "render_tile2")])

    def test_opencue_chunks_with_frames(self):
        os.environ["FAKE_FEATURES"] = "frames"
        spec = os.path.join(self.tmp, "job.xml")
        self.assertEqual(self.submit("--dry-run", "--opencue", spec)[0], 0)
        layer = ET.parse(spec).getroot().find("./job/layers/layer")
        self.assertEqual((layer.findtext("range"), layer.findtext("chunk")), ("1-4", "2"))
        self.assertIn("-o '%s' --frames #FRAMESPEC#" % self.out, layer.findtext("cmd"))


if __name__ == "__main__":
    unittest.main()
