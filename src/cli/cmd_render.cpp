// vdb_photon render: parse → load → prepare (photon pass) → render → write.
#include "cli/commands.h"

#include "core/cancel.h"
#include "core/error.h"
#include "core/frame_range.h"
#include "core/log.h"
#include "core/memory.h"
#include "core/progress.h"
#include "core/version_config.h"
#include "integrators/renderer.h"
#include "io/vdb_reader.h"
#include "cli/output.h"
#include "scene/quicklook.h"
#include "scene/scene.h"
#include "scene/scene_hash.h"
#include "scene/scene_loader.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <sstream>

namespace vdbp {

namespace {

bool endsWith(const std::string &s, const std::string &suffix) {
    return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

/// The scene description from the input and the command-line overrides.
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
    for (const std::string &a : o.aovs) r.aovs.push_back(a);
    return d;
}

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

/// What changes the photons or the pixels beyond the scene description: the colour matrix
/// blackbody emission is converted with, --levelset-as-fog; for the image, the output space
/// and --half.
std::string photonExtra(const RenderOptions &o, const OutputSetup &out) {
    const Mat3 m = out.color.xyzD65To(out.renderingSpace);
    std::string s = "levelset_as_fog=" + std::to_string(int(o.levelSetAsFog)) + ";xyz_to_rendering=";
    char buf[32];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            std::snprintf(buf, sizeof buf, "%.17g,", m.m[i][j]);
            s += buf;
        }
    return s;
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
/// The photon map is estimated from the photons emitted, one stored photon each
/// (PhotonTracer::memoryForPhotons); the tracer itself stops a map that outgrows what is left.
void checkMemory(const SceneDesc &d, uint64_t imageBytes, bool photonPass, uint64_t resident) {
    const uint64_t limit = memoryLimitBytes();
    const uint64_t photonBytes =
        photonPass ? PhotonTracer::memoryForPhotons(uint64_t(std::max(0LL, d.render.photons))) : 0;
    const std::string over = " over " + memoryLimitText();
    const std::string image = formatBytes(imageBytes) + " of image buffers for " +
                              std::to_string(d.camera.width) + "x" +
                              std::to_string(d.camera.height);
    const std::string photons = std::to_string(d.render.photons) + " photons need about " +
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

double secondsSince(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// Share of a frame's progress that pass 1 reports (0..kPhotonShare %), pass 2 the rest.
constexpr int kPhotonShare = 25;

/// True when @p path holds a frame pattern (`#`, `%04d`, `$F4`): substituteFrame changes it.
bool hasFramePattern(const std::string &path) { return substituteFrame(path, 0) != substituteFrame(path, 1); }

/// The volume files of a frame that do not exist, as "volumes[0].file 'smoke.0007.vdb'".
std::vector<std::string> missingVolumeFiles(const RenderOptions &o, const SceneDesc &d) {
    std::vector<std::string> missing;
    std::error_code ec;
    if (endsWith(o.input, ".vdb") && !std::filesystem::exists(o.input, ec))
        missing.push_back("'" + o.input + "'");
    for (const VolumeDesc &v : d.volumes)
        if (!std::filesystem::exists(v.file, ec))
            missing.push_back((v.keyPath.empty() ? std::string("volume") : v.keyPath) + ".file '" + v.file + "'");
    return missing;
}

/// Renders one frame (`o.frame`, outputs already substituted). Returns false when the frame
/// was skipped (--missing-frames skip).
bool renderFrame(const RenderOptions &o) {
    const auto tStart = std::chrono::steady_clock::now();
    throwIfCancelled();

    // Parse; a frame whose volume files are missing is an error (or skipped) naming the frame;
    // refuse what cannot fit before anything is allocated or created; settle the colour
    // pipeline and outputs before any long work.
    if (endsWith(o.input, ".vdb") && !std::filesystem::exists(o.input) && o.missingFrames == "skip") {
        warn("frame ", o.frame, ": skipped, '", o.input, "' does not exist (--missing-frames skip)");
        return false;
    }
    const SceneDesc desc = describeScene(o);
    if (const std::vector<std::string> missing = missingVolumeFiles(o, desc); !missing.empty()) {
        std::string list;
        for (const std::string &m : missing) list += (list.empty() ? "" : ", ") + m;
        if (o.missingFrames == "skip") {
            warn("frame ", o.frame, ": skipped, missing ", list, " (--missing-frames skip)");
            return false;
        }
        throw Error(kExitBadInput, "frame " + std::to_string(o.frame) + ": missing " + list +
                                       " (--missing-frames skip renders the other frames)");
    }
    const RenderSettings &st = desc.render;
    const bool photonIntegrator = st.integrator == RenderSettings::Integrator::Photon;
    const uint64_t imageBytes = imageBufferBytes(o, desc);
    checkMemory(desc, imageBytes, photonIntegrator, 0);
    const OutputSetup output = prepareOutput(o, desc);
    const std::optional<PixelWindow> window = imageWindow(o, desc.camera);
    const std::string frameLabel = "frame " + std::to_string(o.frame);
    const int threads = st.threads > 0 ? st.threads : tbb::info::default_concurrency();
    tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism, size_t(std::max(1, threads)));
    verbose("threads: ", threads);

    // Load.
    const auto tLoad = std::chrono::steady_clock::now();
    std::unique_ptr<Scene> scene = Scene::load(desc, output.color.xyzD65To(output.renderingSpace));
    const double loadSeconds = secondsSince(tLoad);
    throwIfCancelled();
    if (scene->media().empty()) warn(o.input, ": the scene has no density to render");
    const bool photonPass = scene->runsPhotonPass(st);
    checkMemory(desc, imageBytes, photonPass, residentMemoryBytes());
    reserveMemory(imageBytes);  // the photon pass leaves room for the image

    // Pass 1: photons, unless the integrator or the scene does not need them.
    PhotonPassStats pstats;
    double indexSeconds = 0;
    PhotonMap photonMap;
    if (photonPass) {
        // Pass 1 is the first quarter of the frame's progress, pass 2 the rest (docs/farm.md).
        Progress bar(frameLabel + " photons", uint64_t(st.photons), !o.quiet, 0, kPhotonShare);
        std::vector<Photon> photons =
            scene->tracePhotons(st, pstats, [&](uint64_t d, uint64_t) { bar.update(d); });
        throwIfCancelled();
        bar.finish();
        const auto tIndex = std::chrono::steady_clock::now();
        photonMap = PhotonMap(std::move(photons), scene->photonOrigin());
        indexSeconds = secondsSince(tIndex);
        verbose("photon map: ", photonMap.size(), " photons, ", formatBytes(photonMap.memoryBytes()),
                ", kd-tree built in ", indexSeconds, " s");
    } else if (photonIntegrator) {
        verbose("photon pass skipped: ", scene->needsPhotons() ? "--photons 0" : "nothing scatters light into the media");
    }

    // Pass 2: camera rays.
    const SceneView view{scene->media(), scene->lights(), photonPass ? &photonMap : nullptr, st};
    std::unique_ptr<Integrator> integrator = createIntegrator(view);
    RenderLoopStats rstats;
    Image img;
    reserveMemory(0);
    {
        Progress bar(frameLabel + " render", windowPixels(window, desc.camera), !o.quiet,
                     photonPass ? kPhotonShare : 0, 100);
        img = renderImage(scene->camera(), *integrator, st, !st.aovs.empty(), rstats,
                          [&](uint64_t d, uint64_t) { bar.update(d); }, window ? &*window : nullptr);
        throwIfCancelled();
    }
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
    const std::string photonHash = photonSceneHash(desc, photonExtra(o, output));
    rec.extra["vdbp/photon_scene_hash"] = photonHash;
    rec.extra["vdbp/image_hash"] =
        imageHash(desc, photonHash, "output_space=" + output.outputSpace + ";half=" + std::to_string(int(o.half)));
    if (window) {
        char buf[96];
        std::snprintf(buf, sizeof buf, "%d,%d,%d,%d", window->x0, window->y0, window->x1, window->y1);
        rec.extra["vdbp/window"] = buf;
        if (!o.tile.empty()) rec.extra["vdbp/tile"] = o.tile;
    }
    writeOutputs(o, desc, output, img, rec);

    // Summary.
    std::ostringstream sum;
    sum << "vdb_photon: wrote " << o.output << " (" << desc.camera.width << "x" << desc.camera.height;
    if (window) sum << ", pixels " << window->x0 << "," << window->y0 << " to " << window->x1 << "," << window->y1;
    sum << ", " << st.spp << " spp, "
        << integratorName(st.integrator) << ")\n";
    sum << "  load        " << loadSeconds << " s\n";
    if (photonPass)
        sum << "  pass 1      " << pstats.seconds << " s: " << pstats.emitted << " photons emitted, "
            << pstats.stored << " stored; kd-tree " << indexSeconds << " s\n";
    sum << "  pass 2      " << rstats.seconds << " s: " << rstats.cameraSamples << " camera samples\n";
    sum << "  total       " << secondsSince(tStart) << " s, peak memory " << formatBytes(peakMemoryBytes()) << "\n";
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

    // The frames, each with its own outputs: several frames need a pattern in each output name.
    const std::vector<int> frames = o.frames.empty() ? std::vector<int>{o.frame} : parseFrameRange(o.frames);
    if (frames.size() > 1) {
        if (!hasFramePattern(o.output))
            throw Error(kExitUsage, "render: --frames " + o.frames + " renders " + std::to_string(frames.size()) +
                                        " frames but -o " + o.output +
                                        " has no frame pattern (####, %04d or $F4)");
        if (!o.preview.empty() && !hasFramePattern(o.preview))
            throw Error(kExitUsage, "render: --frames " + o.frames + ": --preview " + o.preview +
                                        " has no frame pattern (####, %04d or $F4)");
    }

    // The memory budget and the VDB reads it bounds (the sandbox child gets the same limit).
    setMemoryLimit(o.maxMemoryBytes());
    VdbReadPolicy policy = vdbReadPolicy();
    if (o.maxMemoryBytes()) policy.memoryBytes = o.maxMemoryBytes();
    policy.levelSetAsFog = o.levelSetAsFog;
    setVdbReadPolicy(policy);
    verbose("memory limit: ", memoryLimitText());

    int rendered = 0, skipped = 0;
    for (const int f : frames) {
        throwIfCancelled();
        RenderOptions fo = o;
        fo.frames.clear();
        fo.frame = f;
        fo.input = substituteFrame(o.input, f);
        fo.output = substituteFrame(o.output, f);
        if (!o.preview.empty()) fo.preview = substituteFrame(o.preview, f);
        if (o.skipExisting && std::filesystem::exists(fo.output) &&
            (fo.preview.empty() || std::filesystem::exists(fo.preview))) {
            info("frame ", f, ": skipped, ", fo.output, " exists (--skip-existing)");
            ++skipped;
            continue;
        }
        if (renderFrame(fo)) ++rendered; else ++skipped;
    }
    if (frames.size() > 1) info("vdb_photon: ", rendered, " frames rendered, ", skipped, " skipped");
    return kExitOk;
}

}  // namespace vdbp
