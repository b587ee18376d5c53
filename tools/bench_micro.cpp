// vdb_photon_bench_micro — Google Benchmark micro-benchmarks of the hot pieces.
//
//   build/tools/vdb_photon_bench_micro                        all of them, ~35 s on 2 cores
//   build/tools/vdb_photon_bench_micro --benchmark_filter=Knn  one family (a regex)
//
// Figures are reported (items/s: lookups, rays, flights, photons, queries), never asserted; CTest
// runs the binary once in a tiny configuration only so that it cannot rot (tools/CMakeLists.txt).
// docs/performance.md records a run and a profile of a real render.
//
// | benchmark            | what one item is                                                 |
// |----------------------|------------------------------------------------------------------|
// | GridDensity          | GridMedium::density() at one point (random or along a ray)       |
// | MediaSample          | Media::sample() without emission (a tentative collision's lookup) |
// | Transmittance        | transmittance() (media/free_flight.h) along one random ray       |
// | FreeFlight           | trackToCollision() (spectral tracking) along one random ray      |
// | PhotonTrace          | one photon emitted by PhotonTracer::trace (its whole random walk) |
// | PhotonMapBuild       | one photon put into the FLANN kd-tree (PhotonMap constructor)    |
// | PhotonMapMemory      | (one build) bytes a stored photon: heap held, map, peak RSS      |
// | FlannKnn             | one bare k-NN query on PhotonMap's kd-tree (leaf, result set)    |
// | FlannKnnPrevious     | the same on the previous map (20-byte photons, leaf 32, FLANN's  |
// |                      | L2_Simple and sorted KNNResultSet): the baseline of FlannKnn     |
// | PhotonEstimate       | one PhotonMap::estimate() (k-NN + phase-weighted sum)             |
// | Li                   | one camera ray through Integrator::Li (photon or path)           |
//
// Two media: `procedural`, a 64³ cloud built here (a few soft blobs, sinusoidal detail), and
// `cloud`, vdb_samples/cloud.json read through the scene loader like `vdb_photon render`. Both use
// the sample's coefficients (σ_a 0.1, σ_s 9, g 0.3) and lights (directional + sky). Point, ray
// and photon sets are drawn once from fixed seeds; every benchmark cycles through its set. Only
// PhotonTrace runs on more than one thread (its /threads:N argument limits TBB).
//
// The photon-map families (PhotonMapBuild, PhotonMapMemory, FlannKnn*, PhotonEstimate*) are in
// bench_micro_photons.cpp, linked into the same binary; bench_micro_scenes.h has what the two
// files share (the scenes and their point and ray sets).
#include "bench_micro_scenes.h"

#include "media/free_flight.h"
#include "photons/photon_tracer.h"
#include "scene/scene_loader.h"

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <vector>

#ifndef VDBP_SOURCE_DIR
#define VDBP_SOURCE_DIR "."
#endif

namespace vdbp::bench {
namespace {

// ---------------------------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------------------------

/// The procedural cloud: n³ voxels in a unit cube, a union of soft spheres whose surface is
/// displaced by a few octaves of sines (a cheap stand-in for noise), densities in (0, 1].
float cloudVoxel(int n, int i, int j, int k) {
    const double x = (i + 0.5) / n - 0.5, y = (j + 0.5) / n - 0.5, z = (k + 0.5) / n - 0.5;
    struct Blob {
        double x, y, z, r;
    };
    static const Blob kBlobs[] = {{0.0, -0.05, 0.0, 0.30},
                                  {0.18, 0.05, 0.05, 0.22},
                                  {-0.17, 0.02, -0.06, 0.22},
                                  {0.02, 0.18, 0.02, 0.18},
                                  {0.05, -0.12, 0.2, 0.15}};
    double f = -1.0;  // > 0 inside
    for (const Blob &b : kBlobs) {
        const double d =
            std::sqrt((x - b.x) * (x - b.x) + (y - b.y) * (y - b.y) + (z - b.z) * (z - b.z));
        f = std::max(f, 1.0 - d / b.r);
    }
    double detail = 0, amp = 0.25, freq = 9.0;
    for (int o = 0; o < 3; ++o, amp *= 0.5, freq *= 2.1)
        detail += amp * std::sin(freq * x + 1.3 * o) * std::sin(freq * y + 0.7) *
                  std::sin(freq * z + 2.1 * o);
    const double v = std::min(1.0, 2.5 * (f + detail));
    return v > 0.02 ? float(v) : 0.0f;
}

/// The sample's lights (vdb_samples/cloud.json).
std::vector<LightDesc> sampleLights() {
    return {test::directionalLight(Vec3(0.702, -0.551, -0.451), RGB(4.0, 3.8, 3.5)),
            test::environmentLight(RGB(0.20, 0.30, 0.50))};
}

SceneDesc proceduralDesc(const std::string &file) {
    SceneDesc d;
    d.volumes.push_back(test::volumeDesc(file, RGB(0.1), RGB(9.0), 0.3));
    d.lights = sampleLights();
    d.camera = test::camera(Vec3(0.4, 0.35, 2.4), Vec3(0, 0, 0), 40, 320, 240);
    d.render.photons = kScenePhotons;
    return d;
}

void drawSets(BenchScene &s) {
    const Media &media = s.scene->media();
    const Box3 &b = media.bounds();
    const GridMedium &vol = *media.volumes().front();
    GridMedium::Accessor acc = vol.accessor();
    Rng rng(kSetSeed, 1);
    const auto inBox = [&] {
        return Vec3(b.lo.x() + rng.uniform() * (b.hi.x() - b.lo.x()),
                    b.lo.y() + rng.uniform() * (b.hi.y() - b.lo.y()),
                    b.lo.z() + rng.uniform() * (b.hi.z() - b.lo.z()));
    };
    const double dMax = maxDensity(vol);
    while (s.randomPoints.size() < kSetSize) s.randomPoints.push_back(inBox());
    while (s.densePoints.size() < kSetSize) {
        const Vec3 p = inBox();
        if (rng.uniform() * dMax < vol.density(p, acc)) s.densePoints.push_back(p);
    }
    const Vec3 c = b.center();
    const double radius = 0.5 * b.extent().length();
    while (s.rays.size() < kSetSize) {
        const double u = 2 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform();
        const double sz = std::sqrt(std::max(0.0, 1 - u * u));
        const Vec3 org = c + 2 * radius * Vec3(sz * std::cos(phi), sz * std::sin(phi), u);
        s.rays.push_back({org, (inBox() - org).unit()});
    }
    // Half-voxel steps along the rays, inside the media bounds only (slab test).
    const double step = 0.5 * media.finestVoxel();
    for (size_t r = 0; s.rayPoints.size() < kSetSize; r = (r + 1) % s.rays.size()) {
        const Ray &ray = s.rays[r];
        double t0 = 0, t1 = kInfinity;
        for (int a = 0; a < 3; ++a) {
            const double ta = (b.lo[a] - ray.org[a]) / ray.dir[a],
                         tb = (b.hi[a] - ray.org[a]) / ray.dir[a];
            t0 = std::max(t0, std::min(ta, tb));
            t1 = std::min(t1, std::max(ta, tb));
        }
        for (double t = t0; t < t1 && s.rayPoints.size() < kSetSize; t += step)
            s.rayPoints.push_back(ray.at(t));
    }
    const Camera &cam = s.scene->camera();
    while (s.cameraRays.size() < kSetSize)
        s.cameraRays.push_back(
            cam.generateRay(rng.uniform() * cam.width(), rng.uniform() * cam.height()));
}

std::unique_ptr<BenchScene> makeScene(Which which) {
    auto s = std::make_unique<BenchScene>();
    SceneDesc desc;
    if (which == Which::Procedural) {
        s->dir = std::make_unique<test::TempDir>();
        const std::string file = s->dir->file("procedural_cloud.vdb");
        constexpr int n = 64;
        test::writeVdb(file, {test::makeCubeGrid("density", n, 1.0 / n, [](int i, int j, int k) {
                           return cloudVoxel(n, i, j, k);
                       })});
        desc = proceduralDesc(file);
    } else {
        desc = loadSceneFile(std::string(VDBP_SOURCE_DIR) + "/vdb_samples/cloud.json", 0, {});
        desc.render.photons = kScenePhotons;
    }
    // The two integrators over the scene's own settings; pass 1 as `vdb_photon render` runs it.
    SceneDesc photonDesc = desc, pathDesc = desc;
    photonDesc.render.integrator = RenderSettings::Integrator::Photon;
    pathDesc.render.integrator = RenderSettings::Integrator::Path;
    s->photonJob = std::make_unique<RenderJob>(photonDesc);
    s->photonJob->tracePhotons();
    s->photonJob->indexPhotons();
    s->photonJob->prepare();
    s->pathJob = std::make_unique<RenderJob>(pathDesc);
    s->pathJob->prepare();
    s->scene = &s->photonJob->scene();
    s->photons = s->photonJob->photonMap();
    s->photonSettings = s->photonJob->settings();
    s->pathSettings = s->pathJob->settings();
    s->photonLi = &s->photonJob->integrator();
    s->pathLi = &s->pathJob->integrator();
    drawSets(*s);
    return s;
}

}  // namespace

double maxDensity(const GridMedium &g) {
    float lo = 0, hi = 0;
    g.densityGrid().evalMinMax(lo, hi);
    return std::max(1e-6, double(hi));
}

/// Each scene is made on first use, so a filtered run pays only for what it needs.
const BenchScene &scene(Which which) {
    static std::map<Which, std::unique_ptr<BenchScene>> scenes;
    auto &s = scenes[which];
    if (!s) s = makeScene(which);
    return *s;
}

namespace {

// ---------------------------------------------------------------------------------------------
// Media: density lookups, transmittance, free flight
// ---------------------------------------------------------------------------------------------

enum class Points { Random, Dense, AlongRay };

const std::vector<Vec3> &pointSet(const BenchScene &s, Points which) {
    return which == Points::Random  ? s.randomPoints
           : which == Points::Dense ? s.densePoints
                                    : s.rayPoints;
}

void BM_GridDensity(benchmark::State &state, Which which, Points points) {
    const BenchScene &s = scene(which);
    const GridMedium &vol = *s.scene->media().volumes().front();
    const std::vector<Vec3> &pts = pointSet(s, points);
    GridMedium::Accessor acc = vol.accessor();
    size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(vol.density(pts[i], acc));
        i = (i + 1) % pts.size();
    }
    state.SetItemsProcessed(int64_t(state.iterations()));
}

void BM_MediaSample(benchmark::State &state, Which which, Points points) {
    const BenchScene &s = scene(which);
    const Media &media = s.scene->media();
    const std::vector<Vec3> &pts = pointSet(s, points);
    Media::Accessor acc = media.accessor();
    size_t i = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(media.sample(pts[i], acc, /*withEmission=*/false));
        i = (i + 1) % pts.size();
    }
    state.SetItemsProcessed(int64_t(state.iterations()));
}

void BM_Transmittance(benchmark::State &state, Which which) {
    const BenchScene &s = scene(which);
    const Media &media = s.scene->media();
    Media::Accessor acc = media.accessor();
    Rng rng(kSetSeed, 3);
    size_t i = 0;
    double sum = 0;
    for (auto _ : state) {
        const RGB T = transmittance(media, acc, s.rays[i], 0.0, kInfinity, rng);
        sum += T.r;
        benchmark::DoNotOptimize(sum);
        i = (i + 1) % s.rays.size();
    }
    state.SetItemsProcessed(int64_t(state.iterations()));
    state.counters["mean_T"] = sum / double(std::max<int64_t>(1, int64_t(state.iterations())));
}

void BM_FreeFlight(benchmark::State &state, Which which) {
    const BenchScene &s = scene(which);
    const Media &media = s.scene->media();
    Media::Accessor acc = media.accessor();
    Rng rng(kSetSeed, 4);
    size_t i = 0;
    uint64_t tentative = 0, scattered = 0;
    for (auto _ : state) {
        RGB beta(1.0);
        const RealCollision rc =
            trackToCollision(media, acc, s.rays[i], kInfinity, rng, false, beta,
                             [&](double, const MediumPoint &, double) { ++tentative; });
        scattered += rc.scattered;
        benchmark::DoNotOptimize(beta);
        i = (i + 1) % s.rays.size();
    }
    state.SetItemsProcessed(int64_t(state.iterations()));
    state.counters["tentative/s"] =
        benchmark::Counter(double(tentative), benchmark::Counter::kIsRate);
    state.counters["scattered"] =
        double(scattered) / double(std::max<int64_t>(1, int64_t(state.iterations())));
}

// ---------------------------------------------------------------------------------------------
// Photons: tracing (kd-tree build, k-NN and the radiance estimate: bench_micro_photons.cpp)
// ---------------------------------------------------------------------------------------------

/// Photons emitted per iteration: four of the tracer's 4096-photon blocks, so two threads share.
constexpr uint64_t kTracePerIteration = 16384;

void BM_PhotonTrace(benchmark::State &state, Which which) {
    const BenchScene &s = scene(which);
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism,
                                size_t(state.range(0)));
    const Scene &sc = *s.scene;
    std::vector<const Light *> lights;
    for (const auto &l : sc.lights()) lights.push_back(l.get());
    const PhotonTracer tracer(sc.media(), lights, sc.emitter(), s.photonSettings.maxBounces);
    uint64_t seed = 1, stored = 0;
    for (auto _ : state) {
        PhotonPassStats stats;
        const std::vector<Photon> out = tracer.trace(kTracePerIteration, seed++, stats, nullptr);
        stored += out.size();
        benchmark::DoNotOptimize(out.data());
    }
    state.SetItemsProcessed(int64_t(state.iterations() * kTracePerIteration));
    state.counters["stored/s"] = benchmark::Counter(double(stored), benchmark::Counter::kIsRate);
}

// ---------------------------------------------------------------------------------------------
// Integrators: one camera ray
// ---------------------------------------------------------------------------------------------

void BM_Li(benchmark::State &state, Which which, RenderSettings::Integrator integrator) {
    const BenchScene &s = scene(which);
    const Integrator &li =
        integrator == RenderSettings::Integrator::Photon ? *s.photonLi : *s.pathLi;
    ThreadState ts = li.makeThreadState();
    uint64_t n = 0;
    double sum = 0;
    for (auto _ : state) {
        Rng rng(kSetSeed, 6, n);
        const RadianceSample r = li.Li(s.cameraRays[n % s.cameraRays.size()], rng, ts);
        sum += r.L.average();
        benchmark::DoNotOptimize(sum);
        ++n;
    }
    state.SetItemsProcessed(int64_t(state.iterations()));
    state.counters["mean_L"] = sum / double(std::max<uint64_t>(1, n));
}

// ---------------------------------------------------------------------------------------------
// Registration
// ---------------------------------------------------------------------------------------------

using I = RenderSettings::Integrator;

BENCHMARK_CAPTURE(BM_GridDensity, procedural_random, Which::Procedural, Points::Random);
BENCHMARK_CAPTURE(BM_GridDensity, procedural_dense, Which::Procedural, Points::Dense);
BENCHMARK_CAPTURE(BM_GridDensity, procedural_along_ray, Which::Procedural, Points::AlongRay);
BENCHMARK_CAPTURE(BM_GridDensity, cloud_random, Which::Cloud, Points::Random);
BENCHMARK_CAPTURE(BM_GridDensity, cloud_along_ray, Which::Cloud, Points::AlongRay);
BENCHMARK_CAPTURE(BM_MediaSample, procedural_random, Which::Procedural, Points::Random);
BENCHMARK_CAPTURE(BM_MediaSample, procedural_along_ray, Which::Procedural, Points::AlongRay);
BENCHMARK_CAPTURE(BM_MediaSample, cloud_along_ray, Which::Cloud, Points::AlongRay);
BENCHMARK_CAPTURE(BM_Transmittance, procedural, Which::Procedural);
BENCHMARK_CAPTURE(BM_Transmittance, cloud, Which::Cloud);
BENCHMARK_CAPTURE(BM_FreeFlight, procedural, Which::Procedural);
BENCHMARK_CAPTURE(BM_FreeFlight, cloud, Which::Cloud);
BENCHMARK_CAPTURE(BM_PhotonTrace, procedural, Which::Procedural)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_PhotonTrace, cloud, Which::Cloud)
    ->ArgName("threads")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();
BENCHMARK_CAPTURE(BM_Li, procedural_photon, Which::Procedural, I::Photon)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Li, procedural_path, Which::Procedural, I::Path)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Li, cloud_photon, Which::Cloud, I::Photon)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Li, cloud_path, Which::Cloud, I::Path)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace vdbp::bench

BENCHMARK_MAIN();