// vdb_photon render: parse → load → prepare (photon pass) → render → write.
#include "cli/commands.h"

#include "cli/frame_steps.h"

#include "core/cancel.h"
#include "core/error.h"
#include "core/log.h"
#include "core/memory.h"
#include "core/progress.h"
#include "core/version_config.h"
#include "cli/output.h"
#include "integrators/renderer.h"
#include "photons/photon_map_file.h"
#include "render/render_job.h"
#include "scene/quicklook.h"
#include "scene/scene.h"
#include "scene/scene_hash.h"
#include "scene/scene_loader.h"

#include <tbb/global_control.h>

#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <optional>
#include <sstream>

namespace vdbp {

namespace {

/// The part of the image this run renders (--crop, --tile), or nullopt for all of it.
/// @throw vdbp::Error(kExitUsage) when it does not fit the image.
std::optional<PixelWindow> imageWindow(const RenderOptions &o, const CameraDesc &c) {
    const std::string size = std::to_string(c.width) + "x" + std::to_string(c.height);
    if (!o.crop.empty()) {
        int v[4];
        RenderOptions::parseCrop(o.crop, v);  // validated
        if (v[2] > c.width || v[3] > c.height)
            throw Error(kExitUsage, "render: --crop " + o.crop + " reaches outside the " + size +
                                        " image (x1 <= width, y1 <= height)");
        return PixelWindow{v[0], v[1], v[2], v[3]};
    }
    if (!o.tile.empty()) {
        int i = 0, n = 0;
        RenderOptions::parseTile(o.tile, i, n);  // validated
        if (n > c.height)
            throw Error(kExitUsage, "render: --tile " + o.tile + ": " + std::to_string(n) +
                                        " tiles are more than the " + std::to_string(c.height) +
                                        " rows of the " + size + " image");
        // Band i of n: rows floor((i-1)·H/n) up to floor(i·H/n), the full width.
        const int y0 = int(int64_t(i - 1) * c.height / n), y1 = int(int64_t(i) * c.height / n);
        return PixelWindow{0, y0, c.width, y1};
    }
    return std::nullopt;
}

/// The pixels this run renders.
uint64_t windowPixels(const std::optional<PixelWindow> &w, const CameraDesc &c) {
    return w ? uint64_t(w->width()) * uint64_t(w->height()) : uint64_t(c.width) * uint64_t(c.height);
}

// ---------------------------------------------------------------------------------------------
// The memory check: the big buffers against --max-memory (or the machine's memory)
// ---------------------------------------------------------------------------------------------

/// Bytes of image buffers a render allocates at its peak: beauty RGBA; with any AOV, the 16 AOV
/// channels (all are rendered, then the asked ones kept) and the colour conversion's scratch;
/// the preview (float RGB while converted, 8-bit RGB kept until written); half copies.
uint64_t imageBufferBytes(const RenderOptions &o, const SceneDesc &d) {
    const uint64_t pixels = windowPixels(imageWindow(o, d.camera), d.camera);
    const bool aovs = !d.render.aovs.empty();
    uint64_t perPixel = 4 * sizeof(float);
    if (aovs) perPixel += 16 * sizeof(float) + 3 * sizeof(float);
    if (!o.preview.empty()) perPixel += 3 * sizeof(float) + 3;
    if (o.half) perPixel += 2 * (4 + (aovs ? 16 : 0));
    return pixels * perPixel;
}

/// Refuses (kExitOutOfMemory) a render whose image buffers and photon map, on top of the
/// `resident` bytes in use after loading the scene (0 before), would exceed the memory limit.
/// The photon map is estimated from render.photons, the photons pass 1 stores
/// (PhotonTracer::memoryForPhotons); the tracer itself stops a map that outgrows what is left.
void checkMemory(const SceneDesc &d, uint64_t imageBytes, bool photonPass, uint64_t resident) {
    const uint64_t limit = memoryLimitBytes();
    const uint64_t photonBytes =
        photonPass ? PhotonTracer::memoryForPhotons(uint64_t(std::max(0LL, d.render.photons))) : 0;
    const std::string over = " over " + memoryLimitText();
    const std::string image = formatBytes(imageBytes) + " of image buffers for " +
                              std::to_string(d.camera.width) + "x" +
                              std::to_string(d.camera.height);
    const std::string photons = std::to_string(d.render.photons) + " stored photons need about " +
                                formatBytes(photonBytes) + " for the photon map (" +
                                std::to_string(PhotonTracer::kBytesPerStoredPhoton) +
                                " bytes a stored photon)";
    if (imageBytes + resident > limit)
        throw Error(kExitOutOfMemory,
                    resident ? "render: the loaded scene takes " + formatBytes(resident) +
                                   " (the program and its grids); with " + image +
                                   " that is" + over + "; raise --max-memory"
                             : "render: resolution " + std::to_string(d.camera.width) + "x" +
                                   std::to_string(d.camera.height) + " needs " +
                                   formatBytes(imageBytes) + " of image buffers," + over +
                                   "; lower the resolution or raise --max-memory");
    if (imageBytes + photonBytes + resident > limit)
        throw Error(kExitOutOfMemory,
                    "render: " + photons + "; with " +
                        (resident ? "the " + formatBytes(resident) + " the loaded scene takes and "
                                  : std::string()) +
                        image + " that is" + over + "; lower --photons or raise --max-memory");
}

/// Pass 1 from a photon-map file (render --photon-map): refused unless it was made for this
/// scene's media, lights and photon settings.
void loadPhotonMap(const RenderOptions &o, RenderJob &job, const std::string &expectedHash) {
    const Scene &scene = job.scene();
    const auto t = std::chrono::steady_clock::now();
    PhotonMapFile f = readPhotonMapFile(o.photonMap);
    if (f.sceneHash != expectedHash)
        throw inputError(o.photonMap, "made for another scene (scene hash " + f.sceneHash + ", this frame's is " +
                                          expectedHash + "): the media, lights, photon count or seed differ; "
                                          "run `vdb_photon photons` for this frame again");
    const Vec3 origin = scene.photonOrigin();
    if (f.origin.x() != origin.x() || f.origin.y() != origin.y() || f.origin.z() != origin.z())
        throw inputError(o.photonMap, "photon origin differs from the scene's: made for other media");
    PhotonPassStats stats;
    stats.emitted = f.emitted;
    stats.stored = f.photons.size();
    stats.seconds = secondsSince(t);
    verbose("photon map: read ", f.photons.size(), " photons from ", o.photonMap, " (traced in ", f.seconds, " s)");
    job.usePhotons(std::move(f.photons), f.multipleScatteringShare, stats);
}

/// CPU time of the whole process so far (all threads), for the -v summary's per-pass CPU times.
double processCpuSeconds() {
    timespec ts{};
    if (clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts) != 0) return 0;
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

/// Renders one frame (`o.frame`, outputs already substituted). Returns false when the frame
/// was skipped (--missing-frames skip).
bool renderFrame(const RenderOptions &o) {
    const auto tStart = std::chrono::steady_clock::now();
    throwIfCancelled();

    // Parse; a frame whose volume files are missing is an error (or skipped) naming the frame;
    // refuse what cannot fit before anything is allocated or created; settle the colour
    // pipeline and outputs before any long work.
    if (!frameInputsPresent(o, nullptr)) return false;
    const SceneDesc desc = describeScene(o);
    if (!frameInputsPresent(o, &desc)) return false;
    const RenderSettings &st = desc.render;
    const bool photonIntegrator = st.integrator == RenderSettings::Integrator::Photon;
    if (!o.photonMap.empty() && !photonIntegrator)
        throw Error(kExitUsage, "render: --photon-map needs the photon integrator, not '" +
                                    std::string(integratorName(st.integrator)) + "'");
    if (!o.photonMap.empty() && !desc.surfaces.empty())
        throw Error(kExitUsage, "render: --photon-map cannot serve a scene with surfaces: a "
                                "photon-map file holds the volume photons, not the surfaces' "
                                "caustic and global maps; render without --photon-map");
    const uint64_t imageBytes = imageBufferBytes(o, desc);
    checkMemory(desc, imageBytes, photonIntegrator, 0);
    const OutputSetup output = prepareOutput(o, desc);
    const std::optional<PixelWindow> window = imageWindow(o, desc.camera);
    const int threads = workerThreads(st);
    tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism, size_t(threads));
    const std::string photonHash = photonSceneHash(desc, photonExtra(o, output));

    // Load.
    const auto tLoad = std::chrono::steady_clock::now();
    const double cpuStart = processCpuSeconds(), cpuLoad0 = cpuStart;
    setMemoryStage("loading the scene");
    RenderJob job(desc, output.color.xyzTo(output.renderingSpace));
    const Scene &scene = job.scene();
    const double loadSeconds = secondsSince(tLoad);
    const double cpuLoad = processCpuSeconds() - cpuLoad0;
    throwIfCancelled();
    if (scene.media().empty()) warn(o.input, ": the scene has no density to render");
    const bool photonPass = job.runsPhotonPass();
    checkMemory(desc, imageBytes, photonPass, residentMemoryBytes());
    reserveMemory(imageBytes);  // the photon pass leaves room for the image

    // Pass 1: photons (traced, or read from --photon-map), unless the integrator or the scene
    // does not need them. Surface photons (caustic, global maps) come from the photon pass only:
    // a photon-map file holds the volume map.
    double indexSeconds = 0, cpuPass1 = 0, cpuIndex = 0;
    if (photonPass) {
        const double cpu0 = processCpuSeconds();
        setMemoryStage(o.photonMap.empty() ? "the photon pass" : "reading the photon map");
        if (o.photonMap.empty()) tracePhotonPass(o, job);
        else loadPhotonMap(o, job, photonHash);
        const auto tIndex = std::chrono::steady_clock::now();
        const double cpu1 = processCpuSeconds();
        cpuPass1 = cpu1 - cpu0;
        setMemoryStage("building the photon map's kd-tree");
        job.indexPhotons();
        const PhotonMap &photonMap = *job.photonMap();
        if (scene.surfaces())
            verbose("surface photons: ", job.causticPhotons().size(), " caustic, ", job.globalPhotons().size(),
                    " global");
        indexSeconds = secondsSince(tIndex);
        cpuIndex = processCpuSeconds() - cpu1;
        verbose("photon map: ", photonMap.size(), " photons, ", formatBytes(photonMap.memoryBytes()), ", ",
                photonMap.treeCount(), photonMap.treeCount() == 1 ? " kd-tree" : " kd-trees", " built in ",
                indexSeconds, " s");
    } else if (photonIntegrator) {
        verbose("photon pass skipped: ", scene.needsPhotons() ? "--photons 0" : "nothing scatters light into the media");
    }
    const PhotonPassStats &pstats = job.photonStats();
    // Pass 2: camera rays.
    setMemoryStage("rendering (pass 2)");
    job.prepare();
    const Integrator &integrator = job.integrator();
    RenderLoopStats rstats;
    Image img;
    reserveMemory(0);
    const double cpuRender0 = processCpuSeconds();
    {
        Progress bar("frame " + std::to_string(o.frame) + " render", windowPixels(window, desc.camera), !o.quiet,
                     photonPass ? kPhotonShare : 0, 100);
        img = job.render(!st.aovs.empty(), rstats, [&](uint64_t d, uint64_t) { bar.update(d); },
                         window ? &*window : nullptr);
        throwIfCancelled();
    }
    const double cpuRender = processCpuSeconds() - cpuRender0;
    // Only the AOVs asked for are written.
    if (!st.aovs.empty()) {
        std::map<std::string, std::vector<float>> keep;
        for (auto &kv : img.aovs) {
            const std::string layer = kv.first.substr(0, kv.first.find('.'));
            for (const std::string &a : st.aovs)
                if (a == layer) keep[kv.first] = std::move(kv.second);
        }
        img.aovs = std::move(keep);
    }

    // Write.
    RenderRecord rec;
    rec.photonsEmitted = pstats.emitted;
    rec.photonsStored = pstats.stored;
    rec.loadSeconds = loadSeconds;
    rec.photonSeconds = pstats.seconds;
    rec.indexSeconds = indexSeconds;
    rec.renderSeconds = rstats.seconds;
    // What tells this render's tiles from another's (`vdb_photon merge` checks it).
    rec.extra["vdbp/photon_scene_hash"] = photonHash;
    rec.extra["vdbp/image_hash"] =
        imageHash(desc, photonHash, "output_space=" + output.outputSpace + ";half=" + std::to_string(int(o.half)));
    if (window) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%d,%d,%d,%d", window->x0, window->y0, window->x1, window->y1);
        rec.extra["vdbp/window"] = buf;
        if (!o.tile.empty()) rec.extra["vdbp/tile"] = o.tile;
    }
    if (!o.photonMap.empty()) rec.extra["vdbp/photon_map"] = o.photonMap;
    setMemoryStage("writing the outputs");
    writeOutputs(o, desc, output, img, rec);
    setMemoryStage("");

    // Summary.
    std::ostringstream sum;
    sum << "vdb_photon: wrote " << o.output << " (" << desc.camera.width << "x" << desc.camera.height;
    if (window) sum << ", pixels " << window->x0 << "," << window->y0 << " to " << window->x1 << "," << window->y1;
    sum << ", " << st.spp << " spp, "
        << integratorName(st.integrator) << ")\n";
    sum << "  load        " << formatSeconds(loadSeconds) << "\n";
    if (photonPass && !o.photonMap.empty())
        sum << "  pass 1      read " << pstats.stored << " photons from " << o.photonMap << " in "
            << formatSeconds(pstats.seconds) << "; kd-tree " << formatSeconds(indexSeconds) << "\n";
    else if (photonPass) {
        sum << "  pass 1      " << formatSeconds(pstats.seconds) << ": " << pstats.emitted << " photons emitted, "
            << pstats.stored << " stored; kd-tree " << formatSeconds(indexSeconds);
        // After the kd-tree time (tools/bench_scaling.py parses the line up to it).
        if (pstats.storeProbability < 1 || !pstats.storeProbabilityAuto)
            sum << "; store probability " << pstats.storeProbability
                << (pstats.storeProbabilityAuto ? " (auto)" : "");
        if (pstats.emissionCapped)
            sum << "; " << pstats.target << " asked, emission capped at "
                << PhotonTracer::kMaxEmittedPerStored << " a photon asked (the pilot found "
                << pstats.pilotStoresPerPhoton << " stored a photon emitted)";
        else if (pstats.emissionFloored)
            sum << "; " << pstats.target << " asked, emission raised to the floor of "
                << PhotonTracer::kMinEmitted << " (the pilot found "
                << pstats.pilotStoresPerPhoton << " stored a photon emitted)";
        sum << "\n";
    }
    sum << "  pass 2      " << formatSeconds(rstats.seconds) << ": " << rstats.cameraSamples << " camera samples\n";
    const WorkCounts &w = rstats.work;
    verbose("pass 2 work: ", w.marchSteps, " march steps, ", w.densityLookups, " density lookups, ",
            w.emissionLookups, " emission lookups, ", w.shadowRays, " shadow rays (",
            w.shadowCacheLookups, " read from a shadow cache), ", w.photonQueries, " photon queries");
    if (const std::string note = integrator.statsLine(); !note.empty()) verbose(note);
    if (rstats.seconds > 0)
        verbose("pass 2 threads: ", rstats.threads, ", ", rstats.tiles, " tiles, busy ",
                100.0 * rstats.busySeconds / (rstats.seconds * rstats.threads),
                " % of the threads' wall time (the rest idle at the frame's end or taken by other processes)");
    verbose("cpu time (all threads): load ", cpuLoad, " s, pass 1 ", cpuPass1, " s, kd-tree ", cpuIndex,
            " s, pass 2 ", cpuRender, " s, frame ", processCpuSeconds() - cpuStart, " s");
    sum << "  total       " << formatSeconds(secondsSince(tStart)) << ", peak memory " << formatBytes(peakMemoryBytes())
        << "\n";
    // The farm's line: one per frame, last (docs/farm.md).
    char done[64];
    std::snprintf(done, sizeof done, "Finished frame %d in %.3f s: ", o.frame, secondsSince(tStart));
    sum << done << o.output;
    if (!o.quiet) info(sum.str());
    return true;
}

}  // namespace

int runRender(const RenderOptions &o) {
    if (const std::string err = o.validate(); !err.empty()) throw Error(kExitUsage, err);
    installCancelHandlers();
    verbose("command: ", o.commandLine());
    const std::vector<int> frames =
        framesToRun(o, "render", {{"-o", o.output}, {"--preview", o.preview}});
    applyMemoryPolicy(o);

    int rendered = 0, skipped = 0;
    for (const int f : frames) {
        throwIfCancelled();
        const RenderOptions fo = optionsForFrame(o, f);
        if (o.skipExisting && std::filesystem::exists(fo.output) &&
            (fo.preview.empty() || std::filesystem::exists(fo.preview))) {
            info("frame ", f, ": skipped, ", fo.output, " exists (--skip-existing)");
            ++skipped;
            continue;
        }
        if (renderFrame(fo)) ++rendered; else ++skipped;
    }
    if (frames.size() > 1) info("vdb_photon: ", rendered, " frames rendered, ", skipped, " skipped");
    if (cancelExitCode())  // a signal during the last write: its file is whole, the exit code says so
        throw Error(ExitCode(cancelExitCode()), "interrupted after the last frame was written");
    return kExitOk;
}

}  // namespace vdbp
