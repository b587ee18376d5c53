// vdb_photon_bench_micro — the photon-map benchmarks: the FLANN kd-tree build and its memory,
// bare k-NN queries (and the previous map's as a baseline), the radiance estimate. Linked into
// the same binary as bench_micro.cpp, whose header comment says what one item of each is; the
// scenes and point sets come from bench_micro_scenes.h.
#include "bench_micro_scenes.h"

#include "photons/photon_knn.h"
#include "photons/photon_map.h"

#include <benchmark/benchmark.h>
#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/result_set.h>

#include <malloc.h>
#include <tbb/global_control.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace vdbp::bench {
namespace {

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

/// PhotonMap's `maxTreePhotons` for a benchmark's "forest" argument: 1 the forest (the
/// renderer's), 0 one kd-tree over all photons (the map before the forest).
size_t maxTreePhotons(int64_t forest) { return forest ? 0 : std::numeric_limits<size_t>::max(); }

/// A PhotonMap of syntheticPhotons(n), built once (one tree when `forest` is 0).
const PhotonMap &syntheticMap(size_t n, int64_t forest = 1) {
    static std::map<std::pair<size_t, int64_t>, std::unique_ptr<PhotonMap>> maps;
    auto &m = maps[{n, forest}];
    if (!m)
        m = std::make_unique<PhotonMap>(syntheticPhotons(n), Vec3(0, 0, 0), PhotonMap::kLeafSize,
                                        maxTreePhotons(forest));
    return *m;
}

// ---------------------------------------------------------------------------------------------
// The kd-tree build and its memory
// ---------------------------------------------------------------------------------------------

/// Morton sort and kd-tree build of range(0) photons: range(1) 1 the forest (its trees built
/// in parallel), 0 one tree; on range(2) threads (wall time: the forest at 2 threads against
/// 1 is what its parallel build gains).
void BM_PhotonMapBuild(benchmark::State &state) {
    const std::vector<Photon> &photons = syntheticPhotons(size_t(state.range(0)));
    tbb::global_control threads(tbb::global_control::max_allowed_parallelism, size_t(state.range(2)));
    size_t trees = 0;
    for (auto _ : state) {
        state.PauseTiming();
        std::vector<Photon> copy = photons;
        state.ResumeTiming();
        PhotonMap map(std::move(copy), Vec3(0, 0, 0), PhotonMap::kLeafSize, maxTreePhotons(state.range(1)));
        trees = map.treeCount();
        benchmark::DoNotOptimize(map.size());
        state.PauseTiming();
        { PhotonMap gone(std::move(map)); }  // free outside the timing
        state.ResumeTiming();
    }
    state.SetItemsProcessed(int64_t(state.iterations()) * state.range(0));
    state.counters["trees"] = double(trees);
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
/// growing the RSS). One iteration; the time is the build's. range(1) the leaf size, range(2)
/// 1 the forest, 0 one tree.
void BM_PhotonMapMemory(benchmark::State &state) {
    const size_t n = size_t(state.range(0));
    const int leaf = int(state.range(1));
    const size_t maxTree = maxTreePhotons(state.range(2));
    const std::vector<Photon> &photons = syntheticPhotons(n);
    double heap = 0, map = 0, rss = 0;
    for (auto _ : state) {
        std::ofstream("/proc/self/clear_refs") << "5";
        const size_t rss0 = peakRss(), heap0 = heapInUse();
        PhotonMap m(std::vector<Photon>(photons), Vec3(0, 0, 0), leaf, maxTree);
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

/// PhotonMap::estimate on a synthetic map of range(1) photons, k = range(0); range(2) 1 the
/// forest, 0 one tree (what the forest's search between trees costs a query).
void BM_PhotonEstimate(benchmark::State &state) {
    const PhotonMap &map = syntheticMap(size_t(state.range(1)), state.range(2));
    state.counters["trees"] = double(map.treeCount());
    estimateLoop(state, map, scene(Which::Procedural), int(state.range(0)));
}

/// PhotonMap::estimate on a scene's own traced map (kScenePhotons emitted), k = range(0).
void BM_PhotonEstimateTraced(benchmark::State &state, Which which) {
    const BenchScene &s = scene(which);
    state.counters["map_photons"] = double(s.photons->size());
    estimateLoop(state, *s.photons, s, int(state.range(0)));
}

// ---------------------------------------------------------------------------------------------
// Registration (after bench_micro.cpp's)
// ---------------------------------------------------------------------------------------------

BENCHMARK(BM_PhotonMapBuild)
    ->ArgNames({"photons", "forest", "threads"})
    ->ArgsProduct({{100000, 1000000}, {0, 1}, {1, 2}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PhotonMapMemory)
    ->ArgNames({"photons", "leaf", "forest"})
    ->Apply([](benchmark::internal::Benchmark *b) {
        for (int n : {100000, 1000000}) {
            for (int leaf : {16, 32, 64, 96, 128}) b->Args({n, leaf, 1});
            b->Args({n, PhotonMap::kLeafSize, 0});
        }
    })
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
    ->ArgNames({"k", "photons", "forest"})
    ->ArgsProduct({{32, 64}, {100000, 1000000}, {0, 1}});
BENCHMARK_CAPTURE(BM_PhotonEstimateTraced, cloud, Which::Cloud)->ArgName("k")->Arg(32)->Arg(64);

}  // namespace
}  // namespace vdbp::bench
