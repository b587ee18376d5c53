// vdb_photon photons: pass 1 of a frame into a photon-map file, for renders to share
// (render --photon-map; docs/farm.md).
#include "cli/commands.h"

#include "cli/frame_steps.h"
#include "cli/output.h"
#include "core/cancel.h"
#include "core/error.h"
#include "core/log.h"
#include "core/memory.h"
#include "photons/photon_map_file.h"
#include "scene/scene_hash.h"

#include <CLI/CLI.hpp>

#include <tbb/global_control.h>

#include <cstdio>
#include <filesystem>

namespace vdbp {

namespace {

/// Writes one frame's photon map; false when the frame was skipped (--missing-frames skip).
bool photonsForFrame(const RenderOptions &o) {
    const auto tStart = std::chrono::steady_clock::now();
    throwIfCancelled();
    if (!frameInputsPresent(o, nullptr)) return false;
    SceneDesc desc = describeScene(o);
    if (!frameInputsPresent(o, &desc)) return false;
    // The photons a render with the photon integrator would trace, whatever the scene's integrator.
    desc.render.integrator = RenderSettings::Integrator::Photon;
    if (!desc.surfaces.empty())
        throw Error(kExitUsage, "photons: " + o.input + " has surfaces: a photon-map file holds the "
                                "volume photons, not the surfaces' caustic and global maps, so "
                                "its renders must trace their own (render without --photon-map)");
    const RenderSettings &st = desc.render;
    const uint64_t need = PhotonTracer::memoryForPhotons(uint64_t(std::max(0LL, st.photons)));
    if (need > memoryLimitBytes())
        throw Error(kExitOutOfMemory, "photons: " + std::to_string(st.photons) +
                                          " stored photons need about " + formatBytes(need) +
                                          ", over " + memoryLimitText() +
                                          "; lower --photons or raise --max-memory");
    const OutputSetup output = prepareOutput(o, desc);
    const int threads = workerThreads(st);
    tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism, size_t(threads));

    setMemoryStage("loading the scene");
    RenderJob job(desc, output.color.xyzTo(output.renderingSpace));
    throwIfCancelled();
    PhotonMapFile map;
    map.sceneHash = photonSceneHash(desc, photonExtra(o, output));
    map.origin = job.scene().photonOrigin();
    if (job.runsPhotonPass()) {
        setMemoryStage("the photon pass");
        tracePhotonPass(o, job);
        map.photons = job.takePhotons();
    } else {
        warn(o.input, ": no photons to trace (", job.scene().needsPhotons() ? "--photons 0" : "nothing scatters light",
             "); the map is empty");
    }
    const PhotonPassStats &stats = job.photonStats();
    setMemoryStage("writing the photon map");
    map.emitted = stats.emitted;
    map.seconds = stats.seconds;
    map.multipleScatteringShare = stats.multipleScatteringShare();
    writePhotonMapFile(o.output, map);

    char done[64];
    std::snprintf(done, sizeof done, "Finished frame %d in %.3f s: ", o.frame, secondsSince(tStart));
    info("vdb_photon: wrote ", o.output, " (", map.photons.size(), " photons stored of ", map.emitted,
         " emitted, ", formatBytes(uint64_t(map.photons.size()) * sizeof(Photon)), ", scene hash ", map.sceneHash,
         ")\n", done, o.output);
    return true;
}

}  // namespace

CLI::App *addPhotonsCommand(CLI::App &app, RenderOptions &o) {
    CLI::App *cmd = app.add_subcommand("photons", "Trace pass 1 of a frame into a photon-map file (render --photon-map)");
    cmd->add_option("input", o.input, "Scene file (.json) or a bare .vdb")->required();
    cmd->add_option("-o,--output", o.output, "Output photon map (.photons; a frame pattern with --frames)")->required();
    cmd->add_option("--frame", o.frame, "Frame number substituted for ####, %04d, $F4 in file names")->capture_default_str();
    cmd->add_option("--frames", o.frames, "Frames, OpenCue syntax: 1-100, 1-100x2, 1,5,10-20 (docs/farm.md)");
    cmd->add_flag("--skip-existing", o.skipExisting, "Leave frames whose map already exists alone");
    cmd->add_option("--missing-frames", o.missingFrames, "error or skip a frame whose .vdb is missing")->capture_default_str();
    cmd->add_option("--photons", o.photons,
                    "Photons stored (the pass emits what it takes) [scene]");
    cmd->add_option("--seed", o.seed, "Random seed [scene, else 0]");
    addThreadsOption(*cmd, o.threads);
    cmd->add_option("--set", o.sets, "Override a scene value: key.path=JSON (repeatable)");
    cmd->add_option("--up", o.up, "Quick look: up axis of the .vdb (y or z; either case)")
        ->capture_default_str()
        ->transform(lowerCase);
    cmd->add_option("--max-memory", o.maxMemory, "Memory budget, e.g. 8G [the machine's memory]");
    cmd->add_flag("--levelset-as-fog", o.levelSetAsFog, "Render a level set given as density as a fog volume");
    cmd->add_option("--ocio", o.ocio, "OpenColorIO config [$OCIO, else the bundled config]");
    cmd->add_option("--rendering-space", o.renderingSpace, "Scene-linear colour space of the scene's RGB values");
    addVerbosityFlags(*cmd, o.verbose, o.quiet, "No progress or summary, errors only");
    return cmd;
}

int runPhotons(const RenderOptions &o) {
    if (!endsWith(o.output, ".photons"))
        throw Error(kExitUsage, "photons: -o " + o.output + ": the output must be a .photons file");
    RenderOptions check = o;  // the render checks, on an .exr name
    check.output = "check.exr";
    if (const std::string err = check.validate(); !err.empty()) throw Error(kExitUsage, err);
    installCancelHandlers();
    const std::vector<int> frames = framesToRun(o, "photons", {{"-o", o.output}});
    applyMemoryPolicy(o);
    for (const int f : frames) {
        throwIfCancelled();
        const RenderOptions fo = optionsForFrame(o, f);
        if (o.skipExisting && std::filesystem::exists(fo.output)) {
            info("frame ", f, ": skipped, ", fo.output, " exists (--skip-existing)");
            continue;
        }
        photonsForFrame(fo);
    }
    return kExitOk;
}

}  // namespace vdbp
