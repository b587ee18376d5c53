// vdb_photon_bench_micro — Google Benchmark micro-benchmarks of the hot pieces (issue 5).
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
#include "support/test_scenes.h"

#include "integrators/integrator.h"
#include "media/free_flight.h"
#include "photons/photon_knn.h"
#include "photons/photon_map.h"
#include "photons/photon_tracer.h"
#include "scene/scene.h"
#include "scene/scene_loader.h"

#include <benchmark/benchmark.h>
#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/result_set.h>
#include <tbb/global_control.h>

#include <malloc.h>

#include <cmath>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#ifndef VDBP_SOURCE_DIR
#define VDBP_SOURCE_DIR "."
#endif

namespace vdbp::bench {
namespace {

constexpr size_t kSetSize = 4096;  ///< points / rays per set (cycled through)
constexpr uint64_t kSetSeed = 0xbe4c'0001ULL;
constexpr long long kScenePhotons = 200000;  ///< photons of each scene's own map (Li, estimate)

// ---------------------------------------------------------------------------------------------
// Scenes
// ---------------------------------------------------------------------------------------------

enum class Which { Procedural, Cloud };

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

/// A scene loaded and prepared once: media, lights, its own photon map, both integrators, and
/// the point and ray sets the benchmarks draw from.
struct BenchScene {
    std::unique_ptr<test::TempDir> dir;  ///< holds the procedural .vdb while it is read
    std::unique_ptr<Scene> scene;
    RenderSettings photonSettings, pathSettings;
    PhotonMap photons;
    std::unique_ptr<SceneView> photonView, pathView;
    std::unique_ptr<Integrator> photonLi, pathLi;
    std::vector<Vec3> randomPoints;  ///< uniform in the media bounds
    std::vector<Vec3> densePoints;   ///< density-weighted (where collisions and gathers happen)
    std::vector<Vec3> rayPoints;     ///< consecutive half-voxel steps along rays (coherent)
    std::vector<Ray> rays;           ///< from a sphere around the bounds towards points inside
    std::vector<Ray> cameraRays;     ///< through random image positions
};

double maxDensity(const GridMedium &g) {
    float lo = 0, hi = 0;
    g.densityGrid().evalMinMax(lo, hi);
    return std::max(1e-6, double(hi));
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
    if (which == Which::Procedural) {
        s->dir = std::make_unique<test::TempDir>();
        const std::string file = s->dir->file("procedural_cloud.vdb");
        constexpr int n = 64;
        test::writeVdb(file, {test::makeCubeGrid("density", n, 1.0 / n, [](int i, int j, int k) {
                           return cloudVoxel(n, i, j, k);
                       })});
        s->scene = Scene::load(proceduralDesc(file));
    } else {
        SceneDesc desc =
            loadSceneFile(std::string(VDBP_SOURCE_DIR) + "/vdb_samples/cloud.json", 0, {});
        desc.render.photons = kScenePhotons;
        s->scene = Scene::load(desc);
    }
    // Pass 1 with the scene's settings, as `vdb_photon render` does.
    s->photonSettings = s->scene->desc().render;
    s->photonSettings.integrator = RenderSettings::Integrator::Photon;
    s->pathSettings = s->photonSettings;
    s->pathSettings.integrator = RenderSettings::Integrator::Path;
    PhotonPassStats stats;
    s->photons = PhotonMap(s->scene->tracePhotons(s->photonSettings, stats, nullptr),
                           s->scene->photonOrigin());
    const Scene &sc = *s->scene;
    s->photonView.reset(new SceneView{sc.media(), sc.lights(), &s->photons, s->photonSettings});
    s->pathView.reset(new SceneView{sc.media(), sc.lights(), nullptr, s->pathSettings});
    s->photonLi = createIntegrator(*s->photonView);
    s->pathLi = createIntegrator(*s->pathView);
    drawSets(*s);
    return s;
}

/// Each scene is made on first use, so a filtered run pays only for what it needs.
const BenchScene &scene(Which which) {
    static std::map<Which, std::unique_ptr<BenchScene>> scenes;
    auto &s = scenes[which];
    if (!s) s = makeScene(which);
    return *s;
}

/// `n` photons at density-weighted points of the procedural cloud, random directions, equal
/// power: a map of any size with the spatial spread of a real one, without tracing it.
const std::vector<Photon> &syntheticPhotons(size_t n) {
    static std::map<size_t, std::vector<Photon>> sets;
    std::vector<Photon> &v = sets[n];
    if (!v.empty()) return v;
    const Media &media = scene(Which::Procedural).scene->media();
    const GridMedium &vol = *media.volumes().front();
    GridMedium::Accessor acc = vol.accessor();
    const Box3 &b = media.bounds();
    const double dMax = maxDensity(vol);
    Rng rng(kSetSeed, 2, n);
    v.reserve(n);
    while (v.size() < n) {
        const Vec3 p(b.lo.x() + rng.uniform() * (b.hi.x() - b.lo.x()),
                     b.lo.y() + rng.uniform() * (b.hi.y() - b.lo.y()),
                     b.lo.z() + rng.uniform() * (b.hi.z() - b.lo.z()));
        if (!(rng.uniform() * dMax < vol.density(p, acc))) continue;
        const double u = 2 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform();
        const double sz = std::sqrt(std::max(0.0, 1 - u * u));
        Photon ph;
        for (int c = 0; c < 3; ++c) ph.pos[c] = float(p[c]);  // PackedFloat
        ph.setFlux(RGB(1.0 / double(n)));
        ph.setDirection(Vec3(sz * std::cos(phi), sz * std::sin(phi), u));
        v.push_back(ph);
    }
    return v;
}

const PhotonMap &syntheticMap(size_t n) {
    static std::map<size_t, std::unique_ptr<PhotonMap>> maps;
    auto &m = maps[n];
    if (!m) m = std::make_unique<PhotonMap>(syntheticPhotons(n), Vec3(0, 0, 0));
    return *m;
}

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
// Photons: tracing, kd-tree build, k-NN, the radiance estimate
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

void BM_PhotonMapBuild(benchmark::State &state) {
    const std::vector<Photon> &photons = syntheticPhotons(size_t(state.range(0)));
    for (auto _ : state) {
        state.PauseTiming();
        std::vector<Photon> copy = photons;
        state.ResumeTiming();
        PhotonMap map(std::move(copy), Vec3(0, 0, 0));
        benchmark::DoNotOptimize(map.size());
        state.PauseTiming();
        { PhotonMap gone(std::move(map)); }  // free outside the timing
        state.ResumeTiming();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * state.range(0));
}

/// Heap bytes in use (glibc's arena and mmapped chunks).
size_t heapInUse() {
    const struct mallinfo2 m = mallinfo2();
    return m.uordblks + m.hblkhd;
}

/// VmHWM (peak resident set) of this process, in bytes; 0 when /proc is not there.
size_t peakRss() {
    std::ifstream f("/proc/self/status");
    std::string key;
    while (f >> key) {
        if (key == "VmHWM:") {
            size_t kb = 0;
            f >> kb;
            return kb * 1024;
        }
        f.ignore(1 << 16, '\n');
    }
    return 0;
}

/// What a map of range(0) synthetic photons costs, per stored photon: `heap_B` the heap the map
/// holds (mallinfo2 before the photons are copied and after the map is built: the photons and
/// everything FLANN allocates), `map_B` PhotonMap::memoryBytes() (its own accounting: photons,
/// FLANN's row pointers, permutation and node pool), `peak_rss_B` the growth of the peak RSS
/// over the copy and the build (reset with /proc/self/clear_refs; run this benchmark alone in
/// its process for a clean figure: memory freed by earlier benchmarks is reused without
/// growing the RSS). One iteration; the time is the build's.
void BM_PhotonMapMemory(benchmark::State &state) {
    const size_t n = size_t(state.range(0));
    const int leaf = int(state.range(1));
    const std::vector<Photon> &photons = syntheticPhotons(n);
    double heap = 0, map = 0, rss = 0;
    for (auto _ : state) {
        std::ofstream("/proc/self/clear_refs") << "5";
        const size_t rss0 = peakRss(), heap0 = heapInUse();
        PhotonMap m(std::vector<Photon>(photons), Vec3(0, 0, 0), leaf);
        heap = double(heapInUse() - heap0) / double(n);
        rss = double(peakRss() - rss0) / double(n);
        map = double(m.memoryBytes()) / double(n);
        benchmark::DoNotOptimize(m.size());
    }
    state.counters["heap_B"] = heap;
    state.counters["map_B"] = map;
    state.counters["peak_rss_B"] = rss;
}

/// The photons of PhotonMap's own map of n synthetic photons, in its (Morton) order.
const std::vector<Photon> &sortedPhotons(size_t n) { return syntheticMap(n).photons(); }

/// Bare FLANN k-NN queries on the tree PhotonMap builds (PhotonDistance over the 18-byte
/// photons in place, Morton order, reorder=false), built once per (n, leaf size).
const PhotonKdTree &photonTree(size_t n, int leaf) {
    static std::map<std::pair<size_t, int>, std::unique_ptr<PhotonKdTree>> trees;
    auto &t = trees[{n, leaf}];
    if (t) return *t;
    const std::vector<Photon> &p = sortedPhotons(n);
    t = std::make_unique<PhotonKdTree>(
        flann::Matrix<PackedFloat>(const_cast<PackedFloat *>(p.data()->pos), n, 3, sizeof(Photon)),
        flann::KDTreeSingleIndexParams(leaf, false));
    t->buildIndex();
    return *t;
}

template <class Tree, class Element, class Result>
void knnLoop(benchmark::State &state, const Tree &tree, Result &result) {
    const flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f);
    const std::vector<Vec3> &queries = scene(Which::Procedural).densePoints;
    size_t i = 0;
    for (auto _ : state) {
        result.clear();
        const Element q[3] = {float(queries[i].x()), float(queries[i].y()), float(queries[i].z())};
        tree.findNeighbors(result, q, params);
        benchmark::DoNotOptimize(result.worstDist());
        i = (i + 1) % queries.size();
    }
    state.SetItemsProcessed(int64_t(state.iterations()));
}

/// FLANN alone on PhotonMap's tree: k = range(0), photons range(1), leaf size range(2), result
/// set range(3): 0 FLANN's KNNResultSet (sorted, duplicate check), 1 NearestPhotons (the
/// bounded heap PhotonMap uses). PhotonEstimate minus this is the estimate's own work.
void BM_FlannKnn(benchmark::State &state) {
    const int k = int(state.range(0));
    const PhotonKdTree &tree = photonTree(size_t(state.range(1)), int(state.range(2)));
    if (state.range(3) == 0) {
        flann::KNNResultSet<float> result(k);
        knnLoop<PhotonKdTree, PackedFloat>(state, tree, result);
    } else {
        NearestPhotons result(k);
        knnLoop<PhotonKdTree, PackedFloat>(state, tree, result);
    }
}

/// The previous PhotonMap's query (before the 18-byte photons and the heap): 20-byte records of
/// floats (the positions at offset 0, Morton order), FLANN's L2_Simple<float>, leaf size 32,
/// KNNResultSet. k = range(0), photons range(1).
void BM_FlannKnnPrevious(benchmark::State &state) {
    using OldTree = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;
    struct Old {
        std::vector<float> rows;  // 5 floats (20 bytes) a photon: position + 8 bytes of payload
        std::unique_ptr<OldTree> tree;
    };
    static std::map<size_t, Old> olds;
    const size_t n = size_t(state.range(1));
    Old &o = olds[n];
    if (!o.tree) {
        const std::vector<Photon> &p = sortedPhotons(n);
        o.rows.assign(n * 5, 0.0f);
        for (size_t i = 0; i < n; ++i)
            for (int c = 0; c < 3; ++c) o.rows[i * 5 + size_t(c)] = p[i].pos[c];
        o.tree = std::make_unique<OldTree>(flann::Matrix<float>(o.rows.data(), n, 3, 5 * sizeof(float)),
                                           flann::KDTreeSingleIndexParams(32, false));
        o.tree->buildIndex();
    }
    flann::KNNResultSet<float> result(int(state.range(0)));
    knnLoop<OldTree, float>(state, *o.tree, result);
}

void estimateLoop(benchmark::State &state, const PhotonMap &map, const BenchScene &s, int k) {
    const Media &media = s.scene->media();
    Media::Accessor acc = media.accessor();
    std::vector<PhaseMix> phases;
    for (const Vec3 &p : s.densePoints) phases.push_back(media.sample(p, acc, false).phase);
    PhotonMap::Scratch scratch(k);
    Rng rng(kSetSeed, 5);
    std::vector<Vec3> dirs;
    for (size_t i = 0; i < s.densePoints.size(); ++i) {
        const double u = 2 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform();
        const double sz = std::sqrt(std::max(0.0, 1 - u * u));
        dirs.emplace_back(sz * std::cos(phi), sz * std::sin(phi), u);
    }
    size_t i = 0;
    double radius = 0, rSum = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(
            map.estimate(s.densePoints[i], dirs[i], phases[i], k, 0.0, scratch, &radius));
        rSum += radius;
        i = (i + 1) % s.densePoints.size();
    }
    state.SetItemsProcessed(int64_t(state.iterations()));
    state.counters["radius_voxels"] =
        rSum / media.finestVoxel() / double(std::max<int64_t>(1, int64_t(state.iterations())));
}

/// PhotonMap::estimate on a synthetic map of range(1) photons, k = range(0).
void BM_PhotonEstimate(benchmark::State &state) {
    estimateLoop(state, syntheticMap(size_t(state.range(1))), scene(Which::Procedural),
                 int(state.range(0)));
}


/// PhotonMap::estimate on a scene's own traced map (kScenePhotons emitted), k = range(0).
void BM_PhotonEstimateTraced(benchmark::State &state, Which which) {
    const BenchScene &s = scene(which);
    state.counters["map_photons"] = double(s.photons.size());
    estimateLoop(state, s.photons, s, int(state.range(0)));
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
BENCHMARK(BM_PhotonMapBuild)
    ->ArgName("photons")
    ->Arg(100000)
    ->Arg(1000000)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhotonMapMemory)
    ->ArgNames({"photons", "leaf"})
    ->ArgsProduct({{100000, 1000000}, {16, 32, 64, 96, 128}})
    ->Iterations(1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FlannKnn)
    ->ArgNames({"k", "photons", "leaf", "heap"})
    ->Apply([](benchmark::internal::Benchmark *b) {
        for (int k : {32, 64})
            for (int n : {100000, 1000000}) {
                for (int leaf : {16, 32, 64, 96, 128}) b->Args({k, n, leaf, 1});
                for (int leaf : {32, 96}) b->Args({k, n, leaf, 0});
            }
    });
BENCHMARK(BM_FlannKnnPrevious)->ArgNames({"k", "photons"})->ArgsProduct({{32, 64}, {100000, 1000000}});
BENCHMARK(BM_PhotonEstimate)
    ->ArgNames({"k", "photons"})
    ->ArgsProduct({{32, 64}, {100000, 1000000}});
BENCHMARK_CAPTURE(BM_PhotonEstimateTraced, cloud, Which::Cloud)->ArgName("k")->Arg(32)->Arg(64);
BENCHMARK_CAPTURE(BM_Li, procedural_photon, Which::Procedural, I::Photon)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Li, procedural_path, Which::Procedural, I::Path)
    ->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Li, cloud_photon, Which::Cloud, I::Photon)->Unit(benchmark::kMicrosecond);
BENCHMARK_CAPTURE(BM_Li, cloud_path, Which::Cloud, I::Path)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace vdbp::bench

BENCHMARK_MAIN();
