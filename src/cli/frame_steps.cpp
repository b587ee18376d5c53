#include "cli/frame_steps.h"

#include "core/cancel.h"
#include "core/cpu_count.h"
#include "core/error.h"
#include "core/frame_range.h"
#include "core/log.h"
#include "core/memory.h"
#include "core/progress.h"
#include "io/vdb_reader.h"
#include "scene/quicklook.h"
#include "scene/scene_loader.h"

#include <cstdio>
#include <filesystem>

namespace vdbp {

bool endsWith(const std::string &s, const std::string &suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

double secondsSince(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

bool hasFramePattern(const std::string &path) { return substituteFrame(path, 0) != substituteFrame(path, 1); }

std::vector<int> framesToRun(const RenderOptions &o, const std::string &command,
                             const std::vector<std::pair<std::string, std::string>> &outputs) {
    const std::vector<int> frames = o.frames.empty() ? std::vector<int>{o.frame} : parseFrameRange(o.frames);
    if (frames.size() > 1)
        for (const auto &[what, path] : outputs)
            if (!path.empty() && !hasFramePattern(path))
                throw Error(kExitUsage, command + ": --frames " + o.frames + " names " +
                                            std::to_string(frames.size()) + " frames but " + what + " " + path +
                                            " has no frame pattern (####, %04d or $F4)");
    return frames;
}

RenderOptions optionsForFrame(const RenderOptions &o, int frame) {
    RenderOptions fo = o;
    fo.inSequence = o.inSequence || !o.frames.empty();
    fo.frames.clear();
    fo.frame = frame;
    fo.input = substituteFrame(o.input, frame);
    fo.output = substituteFrame(o.output, frame);
    if (!o.preview.empty()) fo.preview = substituteFrame(o.preview, frame);
    if (!o.photonMap.empty()) fo.photonMap = substituteFrame(o.photonMap, frame);
    return fo;
}

void applyMemoryPolicy(const RenderOptions &o) {
    // The memory budget and the VDB reads it bounds (the sandbox child gets the same limit).
    applyMaxMemory(o.maxMemoryBytes());
    VdbReadPolicy policy = vdbReadPolicy();
    policy.levelSetAsFog = o.levelSetAsFog;
    setVdbReadPolicy(policy);
    verbose("memory limit: ", memoryLimitText());
}

int workerThreads(const RenderSettings &st) {
    if (st.threads > 0) {
        verbose("threads: ", st.threads, " (--threads)");
        return st.threads;
    }
    const CpuBudget b = cpuBudget();
    verbose("threads: ", b.describe());
    return std::max(1, b.cpus());
}

SceneDesc describeScene(const RenderOptions &o) {
    SceneDesc d;
    if (endsWith(o.input, ".vdb")) {
        const int w = o.resolution ? (*o.resolution)[0] : 480, h = o.resolution ? (*o.resolution)[1] : 360;
        d = quickLookScene(o.input, o.up[0], w, h);
        if (!o.sets.empty()) throw Error(kExitUsage, "render: --set needs a scene file, not a bare .vdb");
    } else {
        d = loadSceneFile(o.input, o.frame, o.sets);
        if (o.resolution) { d.camera.width = (*o.resolution)[0]; d.camera.height = (*o.resolution)[1]; }
    }
    RenderSettings &r = d.render;
    if (o.photons) r.photons = *o.photons;
    if (o.spp) r.spp = *o.spp;
    if (o.threads) r.threads = *o.threads;
    if (o.seed) r.seed = *o.seed;
    if (o.integrator) integratorFromName(*o.integrator, r.integrator);  // validated by RenderOptions
    r.applyIntegratorDefaults();  // the march's defaults follow the integrator (single: coarser)
    if (o.maxDepth) r.maxBounces = *o.maxDepth;
    for (const std::string &a : o.aovs) r.aovs.push_back(a);
    return d;
}

bool frameInputsPresent(const RenderOptions &o, const SceneDesc *desc) {
    std::vector<std::string> missing;
    std::error_code ec;
    if (endsWith(o.input, ".vdb") && !std::filesystem::exists(o.input, ec)) missing.push_back("'" + o.input + "'");
    if (desc)
        for (const VolumeDesc &v : desc->volumes)
            if (!std::filesystem::exists(v.file, ec))
                missing.push_back((v.keyPath.empty() ? std::string("volume") : v.keyPath) + ".file '" + v.file + "'");
    if (missing.empty()) return true;
    std::string list;
    for (const std::string &m : missing) list += (list.empty() ? "" : ", ") + m;
    // Frames are mentioned only where there are frames: a single render of a file that is not
    // there is told so plainly.
    if (!o.inSequence)
        throw Error(kExitBadInput, "missing " + list + (missing.size() > 1 ? ": no such files" : ": no such file"));
    if (o.missingFrames == "skip") {
        warn("frame ", o.frame, ": skipped, missing ", list, " (--missing-frames skip)");
        return false;
    }
    throw Error(kExitBadInput, "frame " + std::to_string(o.frame) + ": missing " + list +
                                   " (--missing-frames skip goes on with the other frames)");
}

std::string photonExtra(const RenderOptions &o, const OutputSetup &out) {
    const Mat3 m = out.color.xyzTo(out.renderingSpace);
    std::string s = "levelset_as_fog=" + std::to_string(int(o.levelSetAsFog)) + ";xyz_to_rendering=";
    char buf[32];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            std::snprintf(buf, sizeof buf, "%.17g,", m.m[i][j]);
            s += buf;
        }
    return s;
}

void tracePhotonPass(const RenderOptions &o, RenderJob &job) {
    // The bar counts photons emitted, a number the pass's pilot decides (render.photons is the
    // count stored): the tracer gives it with every report, the first before the pass starts.
    Progress bar("frame " + std::to_string(o.frame) + " photons", 0, !o.quiet, 0, kPhotonShare);
    job.tracePhotons([&](uint64_t d, uint64_t total) {
        bar.setTotal(total);
        bar.update(d);
    });
    throwIfCancelled();
    bar.finish();
    const PhotonPassStats &stats = job.photonStats();
    if (stats.target > 0)
        verbose("photon budget: ", stats.target, " stored asked; the pilot traced ", stats.pilotPhotons,
                " photons, ", stats.pilotStoresPerPhoton, " stored a photon emitted (store probability ",
                stats.storeProbability, "), so ", stats.emitted, " emitted",
                stats.emissionCapped ? " (the cap)" : stats.emissionFloored ? " (the floor)" : "");
    verbose("photon pass: ", stats.firstScatterings + stats.laterScatterings, " scatterings in the media, ",
            100.0 * stats.multipleScatteringShare(), "% of them after a photon's first");
}

}  // namespace vdbp
