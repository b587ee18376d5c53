// vdb_photon — the steps `render` and `photons` share for each frame (docs/farm.md): the frame
// list and its output patterns, the scene description with the command-line overrides, the
// check for missing volume files, the memory policy, pass 1 with farm progress, photon-map
// files.
#pragma once

#include "cli/options.h"
#include "cli/output.h"
#include "photons/photon_map.h"
#include "photons/photon_tracer.h"
#include "render/render_job.h"
#include "scene/scene.h"
#include "scene/scene_desc.h"

#include <chrono>
#include <string>
#include <vector>

namespace vdbp {

/// Share of a frame's progress that pass 1 reports (0..kPhotonShare %); pass 2 reports the rest.
constexpr int kPhotonShare = 25;

bool endsWith(const std::string &s, const std::string &suffix);
double secondsSince(std::chrono::steady_clock::time_point t);
/// True when @p path holds a frame pattern (`#`, `%04d`, `$F4`): substituteFrame changes it.
bool hasFramePattern(const std::string &path);

/// The frames to run (--frames, else --frame). Several frames need a frame pattern in each
/// of `outputs` (named by `what`, e.g. "-o").
/// @throw vdbp::Error(kExitUsage).
std::vector<int> framesToRun(const RenderOptions &o, const std::string &command,
                             const std::vector<std::pair<std::string, std::string>> &outputs);

/// The options of one frame: the frame set and substituted into the input, outputs and photon map.
RenderOptions optionsForFrame(const RenderOptions &o, int frame);

/// --max-memory and the VDB read policy (sandbox limit, --levelset-as-fog).
void applyMemoryPolicy(const RenderOptions &o);

/// Worker threads: --threads / render.threads, else (0) the CPUs the scheduler gives the
/// process, its affinity mask bounded by the cgroup CPU quota (core/cpu_count.h).
int workerThreads(const RenderSettings &st);

/// The scene description from the input and the command-line overrides.
SceneDesc describeScene(const RenderOptions &o);

/// Whether the frame's volume files exist. When one is missing: false after a warning with
/// --missing-frames skip, else vdbp::Error(kExitBadInput) naming the frame and the files.
/// Call before describeScene() for a bare .vdb input (quickLookScene opens it).
bool frameInputsPresent(const RenderOptions &o, const SceneDesc *desc);

/// What changes the photons beyond the scene description: the colour matrix blackbody
/// emission is converted with, and --levelset-as-fog (scene/scene_hash.h).
std::string photonExtra(const RenderOptions &o, const OutputSetup &out);

/// Pass 1 of `job` (RenderJob::tracePhotons) with progress lines (0..kPhotonShare % of the
/// frame) and, with -v, what the pass decided; throws when cancelled.
void tracePhotonPass(const RenderOptions &o, RenderJob &job);

}  // namespace vdbp
