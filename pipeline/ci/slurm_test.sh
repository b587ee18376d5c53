#!/usr/bin/env bash
# End-to-end test of pipeline/ on a real Slurm: a one-node cluster on localhost (munged,
# slurmctld, slurmd; pipeline/ci/slurm.conf.in) under a temporary folder, a 4-frame sequence
# submitted through `pipeline/vdbp-farm submit` and waited for, the 4 EXRs checked; with a
# vdb_photon that has `render --tile` and `merge`, also 2 frames in 2 tiles each merged by the
# dependent job, whose pixels must equal the full renders' bit for bit; a frame whose .vdb is
# missing must fail its task and make `wait` exit 4 naming it; and a render cancelled with
# scancel must leave nothing behind.
# Installs Debian's slurm-wlm and munge when they are missing. The daemons are always stopped
# (trap), and the whole test has a hard timeout (SLURM_TEST_TIMEOUT, default 240 s).
#
# Usage: pipeline/ci/slurm_test.sh [BUILD_DIR]        (`make slurm-test`; `make test` runs it)
# Environment: SLURM_TEST_TIMEOUT (s), SLURM_TEST_PORT (slurmctld port; slurmd takes the next),
#              SLURM_TEST_KEEP=1 keeps the temporary folder.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=$(cd "${1:-$repo/build}" && pwd)

# Step 0: the hard timeout. timeout(1) signals its whole process group, the daemons included
# (they run in the foreground of this group), and TERM runs the cleanup trap below.
if [[ -z "${VDBP_SLURM_TEST_INNER:-}" ]]; then
  export VDBP_SLURM_TEST_INNER=1
  exec timeout --kill-after=15 "${SLURM_TEST_TIMEOUT:-240}" bash "$0" "$build"
fi

say() { echo "slurm_test: $*"; }
fail() { echo "slurm_test: FAIL: $*" >&2; exit 1; }
t0=$(date +%s)

[[ -x "$build/vdb_photon" ]] || fail "no $build/vdb_photon (build first: make build)"

# Step 1: Slurm and munge from Debian, when missing. Services are kept from starting at install
# time (policy-rc.d) when the machine has no policy of its own; this test starts its own.
need=()
for tool in slurmctld:slurmctld slurmd:slurmd sbatch:slurm-client munged:munge; do
  command -v "${tool%%:*}" >/dev/null || need+=("${tool#*:}")
done
if [[ ${#need[@]} -gt 0 ]]; then
  [[ $(id -u) -eq 0 ]] || fail "Slurm is not installed (${need[*]}) and this is not root"
  say "installing slurm-wlm and munge (missing: ${need[*]})"
  policy_added=0
  if [[ ! -e /usr/sbin/policy-rc.d ]]; then
    printf '#!/bin/sh\nexit 101\n' >/usr/sbin/policy-rc.d && chmod +x /usr/sbin/policy-rc.d
    policy_added=1
  fi
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >/dev/null
  apt-get -o DPkg::Lock::Timeout=120 install -y -q --no-install-recommends slurm-wlm munge >/dev/null
  [[ $policy_added -eq 1 ]] && rm -f /usr/sbin/policy-rc.d
  say "installed in $(( $(date +%s) - t0 )) s"
fi

# Step 2: a private cluster under a temporary folder.
tmp=$(mktemp -d "${TMPDIR:-/tmp}/vdbp-slurm.XXXXXX")
chmod 755 "$tmp"
pids=()
cleanup() {
  local rc=$?
  trap - EXIT INT TERM
  if [[ -n "${SLURM_CONF:-}" && -f "$SLURM_CONF" ]] && command -v scancel >/dev/null; then
    timeout 10 scancel --full --quiet $(squeue -h -o %A 2>/dev/null | sort -u) 2>/dev/null || true
    for _ in 1 2 3 4 5 6 7 8 9 10; do   # let slurmstepd end the jobs before slurmd goes
      [[ -z "$(timeout 5 squeue -h 2>/dev/null)" ]] && break
      sleep 0.5
    done
  fi
  # Each slurmstepd keeps a socket in the spool folder (NODE_JOB.STEP) until it has exited.
  for _ in $(seq 40); do
    compgen -G "$tmp/spool/*/*_[0-9]*.[0-9]*" >/dev/null || break
    sleep 0.25
  done
  for (( i=${#pids[@]}-1; i>=0; i-- )); do kill "${pids[i]}" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do
    for _ in 1 2 3 4 5 6 7 8 9 10; do kill -0 "$pid" 2>/dev/null || break; sleep 0.3; done
    kill -9 "$pid" 2>/dev/null || true
  done
  if [[ $rc -ne 0 && -d "$tmp/log" ]]; then
    for f in "$tmp"/log/*.log; do echo "--- $f (last lines)" >&2; tail -n 15 "$f" >&2; done
  fi
  [[ "${SLURM_TEST_KEEP:-0}" == 1 ]] && say "kept $tmp" || rm -rf "$tmp"
  exit $rc
}
trap cleanup EXIT
trap 'exit 143' TERM
trap 'exit 130' INT

mkdir -p "$tmp/munge" "$tmp/state" "$tmp/spool/$(hostname -s)" "$tmp/log"
chmod 700 "$tmp/munge"
dd if=/dev/urandom of="$tmp/munge/munge.key" bs=1024 count=1 status=none
chmod 400 "$tmp/munge/munge.key"
munged --force --foreground --key-file="$tmp/munge/munge.key" --socket="$tmp/munge/munge.socket" \
  --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/log/munged.log" \
  --seed-file="$tmp/munge/munged.seed" 2>>"$tmp/log/munged.log" &
pids+=($!)
for _ in $(seq 50); do [[ -S "$tmp/munge/munge.socket" ]] && break; sleep 0.1; done
munge -n -S "$tmp/munge/munge.socket" | unmunge -S "$tmp/munge/munge.socket" >/dev/null ||
  fail "munged does not answer on $tmp/munge/munge.socket"

host=$(hostname -s)
port=${SLURM_TEST_PORT:-16817}
sed -e "s|@DIR@|$tmp|g" -e "s|@HOST@|$host|g" -e "s|@CTLD_PORT@|$port|g" \
    -e "s|@SLURMD_PORT@|$((port + 1))|g" -e "s|@CPUS@|$(nproc)|g" -e "s|@MEM_MB@|1024|g" \
    -e "s|@PARTITION@|ci|g" "$here/slurm.conf.in" >"$tmp/slurm.conf"
export SLURM_CONF=$tmp/slurm.conf
slurmctld -D -c -f "$SLURM_CONF" >>"$tmp/log/slurmctld.out" 2>&1 &
pids+=($!)
slurmd -D -f "$SLURM_CONF" -N "$host" >>"$tmp/log/slurmd.out" 2>&1 &
pids+=($!)
for _ in $(seq 100); do
  state=$(sinfo -h -N -o %T 2>/dev/null || true)
  [[ "$state" == idle* ]] && break
  sleep 0.2
done
[[ "$state" == idle* ]] || fail "the node did not come up (state '${state:-none}')"
say "Slurm up on $host:$port in $(( $(date +%s) - t0 )) s"

# Step 3: a 4-frame sequence (links to one sample) and a small scene using ####.
mkdir -p "$tmp/seq" "$tmp/renders"
for f in 0001 0002 0003 0004 0005; do ln -s "$repo/vdb_samples/cloud.vdb" "$tmp/seq/frame_$f.vdb"; done
rm "$tmp/seq/frame_0005.vdb"   # for the failure case below
python3 - "$repo/vdb_samples/cloud.json" "$tmp/seq/shot.json" <<'PY'
import json, sys
scene = json.load(open(sys.argv[1]))
scene["volumes"][0]["file"] = "frame_####.vdb"
scene["camera"]["resolution"] = [48, 36]
scene["render"].update({"photons": 20000, "spp": 2})
json.dump(scene, open(sys.argv[2], "w"), indent=1)
PY
farm=("$repo/pipeline/vdbp-farm")
exr_ok() { [[ -s "$1" && "$(od -An -tx1 -N4 "$1" | tr -d ' ')" == "762f3101" ]]; }

# Step 4: frames 1-4, two a task.
"${farm[@]}" submit "$tmp/seq/shot.json" --frames 1-4 --chunk 2 -o "$tmp/renders/shot.####.exr" \
  --binary "$build/vdb_photon" --job-dir "$tmp/job4" --cpus-per-task 1 --wait --timeout 90 \
  -- --seed 3 --compression none >"$tmp/submit4.out" || fail "the 4-frame job failed (exit $?)"
for f in 0001 0002 0003 0004; do
  exr_ok "$tmp/renders/shot.$f.exr" || fail "frame $f: no EXR at $tmp/renders/shot.$f.exr"
done
python3 - "$tmp/job4/summary.json" <<'PY' || fail "the job summary is not what was submitted"
import json, sys
s = json.load(open(sys.argv[1]))
assert s["frames"] == "1-4" and s["chunk"] == 2 and len(s["outputs"]) == 4, s
job = s["jobs"][0]
assert job["stage"] == "render" and job["job_id"].isdigit() and len(job["tasks"]) == 2, job
assert all("--seed 3" in c for t in job["tasks"] for c in t["commands"]), job
PY
ls "$tmp"/job4/logs/render_*_0.log "$tmp"/job4/logs/render_*_1.log >/dev/null ||
  fail "no task logs in $tmp/job4/logs"
say "4 frames rendered through Slurm ($(( $(date +%s) - t0 )) s so far)"

# Step 5: tiles and the dependent merge, when this vdb_photon has them.
tiles=0
if "$build/vdb_photon" --help | grep -qE '^\s+merge\b' && "$build/vdb_photon" render --help | grep -q -- '--tile'; then
  tiles=1
  "${farm[@]}" submit "$tmp/seq/shot.json" --frames 1-2 --chunk 1 --tiles 2 \
    -o "$tmp/renders/tiled.####.exr" --binary "$build/vdb_photon" --job-dir "$tmp/jobt" \
    --cpus-per-task 1 --wait --timeout 90 -- --seed 3 --compression none >"$tmp/submitt.out" ||
    fail "the tiled job failed (exit $?)"
  for f in 0001 0002; do
    exr_ok "$tmp/renders/tiled.$f.exr" || fail "tiled frame $f: no merged EXR"
    python3 "$here/exr_pixels_equal.py" "$tmp/renders/tiled.$f.exr" "$tmp/renders/shot.$f.exr" ||
      fail "tiled frame $f: the merged pixels differ from the full render's"
  done
  [[ -z "$(ls -A "$tmp/jobt/tiles")" ]] || fail "the merged tiles were not removed: $(ls "$tmp/jobt/tiles")"
  if "$build/vdb_photon" --help | grep -qE '^\s+photons\b'; then  # one photon map a frame
    python3 -c 'import json, sys; s = json.load(open(sys.argv[1]))
assert [j["stage"] for j in s["jobs"]] == ["photons", "render", "merge"], s["jobs"]
assert s["jobs"][1]["dependency"] == "afterok:" + s["jobs"][0]["job_id"], s["jobs"][1]' \
      "$tmp/jobt/summary.json" || fail "the tiled job did not share one photon map a frame"
    [[ -z "$(ls -A "$tmp/jobt/photons")" ]] || fail "the photon maps were not removed after the merge"
  fi
  say "2 frames in 2 tiles (one photon map a frame) merged by the dependent job, equal to the full renders bit for bit ($(( $(date +%s) - t0 )) s so far)"
else
  say "skipped the tiles case: this vdb_photon has no render --tile / merge yet"
fi

# Step 6: a missing frame fails its task, and wait says so (exit 4) naming the frame.
set +e
"${farm[@]}" submit "$tmp/seq/shot.json" --frames 4-5 --chunk 1 -o "$tmp/renders/bad.####.exr" \
  --binary "$build/vdb_photon" --job-dir "$tmp/jobbad" --no-check --wait --timeout 60 \
  >"$tmp/submitbad.out" 2>"$tmp/submitbad.err"
code=$?
set -e
[[ $code -eq 4 ]] || { cat "$tmp/submitbad.err" >&2; fail "a missing frame: exit $code, expected 4"; }
grep -q "render task 1 (frames 5) FAILED" "$tmp/submitbad.err" ||
  { cat "$tmp/submitbad.err" >&2; fail "a missing frame: wait did not name the failed task"; }
exr_ok "$tmp/renders/bad.0004.exr" || fail "a missing frame: frame 4 should still be rendered"
[[ ! -e "$tmp/renders/bad.0005.exr" ]] || fail "a missing frame: frame 5 has an output"

# Step 6b: with tiles, a failure cancels the jobs that depend on it (--kill-on-invalid-dep)
# instead of leaving them pending for ever.
if [[ $tiles -eq 1 ]]; then
  set +e
  "${farm[@]}" submit "$tmp/seq/shot.json" --frames 4-5 --chunk 1 --tiles 2 \
    -o "$tmp/renders/badtiles.####.exr" --binary "$build/vdb_photon" --job-dir "$tmp/jobbadt" \
    --no-check --wait --timeout 60 >"$tmp/submitbadt.out" 2>"$tmp/submitbadt.err"
  code=$?
  set -e
  [[ $code -eq 4 ]] || { cat "$tmp/submitbadt.err" >&2; fail "a missing tiled frame: exit $code, expected 4"; }
  grep -q "merge task 1 (frames 5) CANCELLED" "$tmp/submitbadt.err" ||
    { cat "$tmp/submitbadt.err" >&2; fail "a missing tiled frame: the merge was not cancelled"; }
  say "a failed tiled frame cancelled the jobs after it ($(( $(date +%s) - t0 )) s so far)"
fi

# Step 7: scancel of a running render: the task ends CANCELLED, wait exits 4, and the render
# leaves nothing behind (no EXR, no temporary file).
"${farm[@]}" submit "$tmp/seq/shot.json" --frames 1 -o "$tmp/renders/kill.####.exr" \
  --binary "$build/vdb_photon" --job-dir "$tmp/jobkill" --cpus-per-task 1 \
  -- --resolution 320 240 --photons 4000000 --spp 64 >"$tmp/submitkill.out" 2>&1 ||
  fail "the job to cancel was not submitted"
job=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["jobs"][0]["job_id"])' \
  "$tmp/jobkill/summary.json")
for _ in $(seq 150); do
  grep -qs "Progress:" "$tmp/jobkill/logs/render_${job}_0.log" && break
  sleep 0.2
done
grep -qs "Progress:" "$tmp/jobkill/logs/render_${job}_0.log" || fail "the render to cancel never started"
scancel "$job"
set +e
"${farm[@]}" wait "$tmp/jobkill/summary.json" --timeout 60 --poll 0.5 2>"$tmp/waitkill.err"
code=$?
set -e
[[ $code -eq 4 ]] || { cat "$tmp/waitkill.err" >&2; fail "a cancelled job: wait exit $code, expected 4"; }
grep -q "render task 0 (frames 1) CANCELLED" "$tmp/waitkill.err" ||
  { cat "$tmp/waitkill.err" >&2; fail "a cancelled job: wait did not say CANCELLED"; }
left=$(cd "$tmp/renders" && ls -A | grep -v -E '^(shot|tiled|bad|badtiles)\.[0-9]{4}\.exr$' || true)
[[ -z "$left" ]] || fail "a cancelled render left files behind: $left"
say "a cancelled render left nothing behind ($(( $(date +%s) - t0 )) s so far)"

say "ok in $(( $(date +%s) - t0 )) s"
