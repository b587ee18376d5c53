// vdb_photon render: parse → load → prepare (photon pass) → render → write.
#include "cli/commands.h"

#include "core/cancel.h"
#include "core/error.h"
#include "core/log.h"
#include "core/memory.h"
#include "core/progress.h"
#include "core/version_config.h"
#include "integrators/renderer.h"
#include "io/vdb_reader.h"
#include "cli/output.h"
#include "scene/quicklook.h"
#include "scene/scene.h"
#include "scene/scene_loader.h"

#include <tbb/global_control.h>
#include <tbb/info.h>

#include <chrono>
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

// ---------------------------------------------------------------------------------------------
// The memory check: the big buffers against --max-memory (or the machine's memory)
// ---------------------------------------------------------------------------------------------

/// Bytes of image buffers a render allocates at its peak: beauty RGBA; with any AOV, the 16 AOV
/// channels (all are rendered, then the asked ones kept) and the colour conversion's scratch;
/// the preview (float RGB while converted, 8-bit RGB kept until written); half copies.
uint64_t imageBufferBytes(const RenderOptions &o, const SceneDesc &d) {
    const uint64_t pixels = uint64_t(d.camera.width) * uint64_t(d.camera.height);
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

}  // namespace

int runRender(const RenderOptions &o) {
    if (const std::string err = o.validate(); !err.empty()) throw Error(kExitUsage, err);
    const auto tStart = std::chrono::steady_clock::now();
    installCancelHandlers();
    verbose("command: ", o.commandLine());

    // The memory budget and the VDB reads it bounds (the sandbox child gets the same limit).
    setMemoryLimit(o.maxMemoryBytes());
    VdbReadPolicy policy = vdbReadPolicy();
    if (o.maxMemoryBytes()) policy.memoryBytes = o.maxMemoryBytes();
    policy.levelSetAsFog = o.levelSetAsFog;
    setVdbReadPolicy(policy);
    verbose("memory limit: ", memoryLimitText());

    // Parse; refuse what cannot fit before anything is allocated or created; settle the colour
    // pipeline and outputs before any long work.
    const SceneDesc desc = describeScene(o);
    const RenderSettings &st = desc.render;
    const bool photonIntegrator = st.integrator == RenderSettings::Integrator::Photon;
    const uint64_t imageBytes = imageBufferBytes(o, desc);
    checkMemory(desc, imageBytes, photonIntegrator, 0);
    const OutputSetup output = prepareOutput(o, desc);
    const int threads = st.threads > 0 ? st.threads : tbb::info::default_concurrency();
    tbb::global_control threadLimit(tbb::global_control::max_allowed_parallelism, size_t(std::max(1, threads)));
    verbose("threads: ", threads);

    // Load.
    const auto tLoad = std::chrono::steady_clock::now();
    std::unique_ptr<Scene> scene = Scene::load(desc, output.color.xyzD65To(output.renderingSpace));
    const double loadSeconds = secondsSince(tLoad);
    if (scene->media().empty()) warn(o.input, ": the scene has no density to render");
    const bool photonPass = scene->runsPhotonPass(st);
    checkMemory(desc, imageBytes, photonPass, residentMemoryBytes());
    reserveMemory(imageBytes);  // the photon pass leaves room for the image

    // Pass 1: photons, unless the integrator or the scene does not need them.
    PhotonPassStats pstats;
    double indexSeconds = 0;
    PhotonMap photonMap;
    SurfacePhotonMap causticMap, globalMap;  // surface photon maps (scenes with surfaces)
    if (photonPass) {
        Progress bar("photons", uint64_t(st.photons), !o.quiet);
        SurfacePhotonLists surfacePhotons;
        std::vector<Photon> photons =
            scene->tracePhotons(st, pstats, [&](uint64_t d, uint64_t) { bar.update(d); },
                                scene->surfaces() ? &surfacePhotons : nullptr);
        throwIfCancelled();
        bar.finish();
        const auto tIndex = std::chrono::steady_clock::now();
        photonMap = PhotonMap(std::move(photons), scene->photonOrigin());
        if (scene->surfaces()) {
            verbose("surface photons: ", surfacePhotons.caustic.size(), " caustic, ",
                    surfacePhotons.global.size(), " global");
            causticMap = SurfacePhotonMap(std::move(surfacePhotons.caustic), scene->photonOrigin());
            globalMap = SurfacePhotonMap(std::move(surfacePhotons.global), scene->photonOrigin());
        }
        indexSeconds = secondsSince(tIndex);
        verbose("photon map: ", photonMap.size(), " photons, ", formatBytes(photonMap.memoryBytes()),
                ", kd-tree built in ", indexSeconds, " s");
    } else if (photonIntegrator) {
        verbose("photon pass skipped: ", scene->needsPhotons() ? "--photons 0" : "nothing scatters light into the media");
    }

    // Pass 2: camera rays.
    const SceneView view{scene->media(),   scene->lights(), photonPass ? &photonMap : nullptr, st,
                         scene->surfaces(), &causticMap,     &globalMap};
    std::unique_ptr<Integrator> integrator = createIntegrator(view);
    RenderLoopStats rstats;
    Image img;
    reserveMemory(0);
    {
        Progress bar("render", uint64_t(desc.camera.width) * desc.camera.height, !o.quiet);
        img = renderImage(scene->camera(), *integrator, st, !st.aovs.empty(), rstats,
                          [&](uint64_t d, uint64_t) { bar.update(d); });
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
    writeOutputs(o, desc, output, img, rec);

    // Summary.
    std::ostringstream sum;
    sum << "vdb_photon: wrote " << o.output << " (" << desc.camera.width << "x" << desc.camera.height
        << ", " << st.spp << " spp, "
        << integratorName(st.integrator) << ")\n";
    sum << "  load        " << loadSeconds << " s\n";
    if (photonPass)
        sum << "  pass 1      " << pstats.seconds << " s: " << pstats.emitted << " photons emitted, "
            << pstats.stored << " stored; kd-tree " << indexSeconds << " s\n";
    sum << "  pass 2      " << rstats.seconds << " s: " << rstats.cameraSamples << " camera samples\n";
    sum << "  total       " << secondsSince(tStart) << " s, peak memory " << formatBytes(peakMemoryBytes());
    if (!o.quiet) info(sum.str());
    return kExitOk;
}

}  // namespace vdbp
