// The photon maps' k-nearest search (photons/photon_knn.h): the bounded max-heap result set
// finds the same photons as FLANN's KNNResultSet on the same kd-tree (same indices, same k-th
// distance, the same photon left out as the k-th when several are equally far), and
// PhotonMap::estimate is the brute-force k-nearest estimate; a map split into a forest of trees
// finds the brute-force k nearest too, the same at one and two threads.
#include "core/rng.h"
#include "photons/photon_knn.h"
#include "photons/photon_map.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

using namespace vdbp;

namespace {

/// n photons: uniform in a unit cube, a tenth of them copies of others' positions and a tenth on
/// a coarse lattice, so that many queries meet photons at equal distances.
std::vector<Photon> randomPhotons(size_t n, uint64_t seed) {
    Rng rng(seed, 1);
    std::vector<Photon> v(n);
    for (size_t i = 0; i < n; ++i) {
        const double u = rng.uniform();
        for (int c = 0; c < 3; ++c) {
            double x = rng.uniform();
            if (u < 0.1) x = std::floor(x * 8) / 8;
            v[i].pos[c] = float(x);
        }
        if (u > 0.9 && i > 0) {
            const size_t j = size_t(rng.uniform() * double(i));
            for (int c = 0; c < 3; ++c) v[i].pos[c] = v[j].pos[c];
        }
        v[i].setFlux(RGB(rng.uniform(), rng.uniform(), rng.uniform()), rng.uniform());
        const double z = 2 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform(), s = std::sqrt(1 - z * z);
        v[i].setDirection(Vec3(s * std::cos(phi), s * std::sin(phi), z));
    }
    return v;
}

}  // namespace

TEST(PhotonKnn, HeapFindsWhatKnnResultSetFinds) {
    const std::vector<Photon> photons = randomPhotons(20000, 11);
    Rng rng(12, 1);
    size_t queries = 0, ties = 0;
    for (int leaf : {1, 16, 64}) {
        PhotonKdTree tree(flann::Matrix<PackedFloat>(const_cast<PackedFloat *>(photons.data()->pos),
                                                     photons.size(), 3, sizeof(Photon)),
                          flann::KDTreeSingleIndexParams(leaf, false));
        tree.buildIndex();
        for (int k : {1, 2, 7, 32, 64, 500}) {
            NearestPhotons heap(k);
            flann::KNNResultSet<float> knn(k);
            std::vector<size_t> idx(static_cast<size_t>(k));
            std::vector<float> dist(static_cast<size_t>(k));
            for (int q = 0; q < 300; ++q) {
                PackedFloat x[3];
                for (auto &c : x) {
                    double v = rng.uniform() * 1.4 - 0.2;  // some outside the cube
                    if (q % 3 == 0) v = std::floor(v * 8) / 8;  // on the lattice: equal distances
                    c = float(v);
                }
                if (q % 5 == 0)
                    for (int c = 0; c < 3; ++c) x[c] = photons[size_t(q) * 37 % photons.size()].pos[c];
                const flann::SearchParams params(flann::FLANN_CHECKS_UNLIMITED, 0.0f);
                heap.clear();
                knn.clear();
                tree.findNeighbors(heap, x, params);
                tree.findNeighbors(knn, x, params);
                heap.finish();
                ASSERT_EQ(heap.size(), knn.size());
                const size_t n = knn.size();
                knn.copy(idx.data(), dist.data(), n, true);
                // The heap's entries in (distance, order found) order are KNNResultSet's list.
                std::vector<PhotonNeighbour> e(heap.entries(), heap.entries() + n);
                EXPECT_EQ(e[0].index, idx[n - 1]) << "the k-th photon, leaf " << leaf << " k " << k;
                EXPECT_EQ(e[0].dist2, dist[n - 1]);
                std::sort(e.begin(), e.end(), [](const PhotonNeighbour &a, const PhotonNeighbour &b) {
                    return a.dist2 != b.dist2 ? a.dist2 < b.dist2 : a.order < b.order;
                });
                for (size_t i = 0; i < n; ++i) {
                    ASSERT_EQ(e[i].index, idx[i]) << "leaf " << leaf << " k " << k << " query " << q << " #" << i;
                    ASSERT_EQ(e[i].dist2, dist[i]);
                }
                for (size_t i = 1; i < n; ++i) ties += dist[i] == dist[i - 1];
                ++queries;
            }
        }
    }
    std::cout << queries << " queries, " << ties << " equal neighbouring distances\n";
    EXPECT_GT(ties, 100u);  // the ties were exercised
}

TEST(PhotonKnn, EstimateIsTheBruteForceEstimate) {
    // No ties here (random float positions), so the k nearest are unambiguous.
    std::vector<Photon> photons = randomPhotons(5000, 21);
    Rng pr(22, 1);
    for (Photon &p : photons)
        for (int c = 0; c < 3; ++c) p.pos[c] = float(pr.uniform());
    const Vec3 origin(1, -2, 3);
    const PhotonMap map(photons, origin);
    PhaseMix phase;
    phase.add(0.6, 1.0);
    PhotonMap::Scratch scratch(1);
    Rng rng(23, 1);
    for (int q = 0; q < 200; ++q) {
        const int k = q % 2 ? 32 : 9;
        const double cap = q % 4 == 3 ? 0.03 : 0.0;  // a radius cap on some
        const Vec3 rel(rng.uniform(), rng.uniform(), rng.uniform()), dOut = Vec3(1, 2, -2).unit();
        double r = -1;
        const RGB got = map.estimate(origin + rel, dOut, phase, k, cap, scratch, &r);
        // Brute force: the k nearest by float distance (as the tree measures it).
        std::vector<std::pair<float, size_t>> d;
        const PackedFloat x[3] = {float(rel.x()), float(rel.y()), float(rel.z())};
        for (size_t i = 0; i < photons.size(); ++i) d.emplace_back(PhotonDistance()(x, photons[i].pos, 3), i);
        std::sort(d.begin(), d.end());
        double r2 = d[size_t(k) - 1].first;
        size_t inside = size_t(k) - 1;
        if (cap > 0 && r2 > cap * cap) {
            r2 = cap * cap;
            inside = 0;
            while (double(d[inside].first) < r2) ++inside;
        }
        RGB sum(0.0);
        for (size_t i = 0; i < inside; ++i) {
            const Photon &p = photons[d[i].second];
            sum += p.flux() * phase.eval(p.direction(), dOut);
        }
        const RGB want = inside ? sum / ((4.0 / 3.0) * kPi * r2 * std::sqrt(r2)) : RGB(0.0);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 1e-9 * std::abs(want[c])) << q;
        EXPECT_NEAR(r, inside ? std::sqrt(r2) : 0.0, 1e-12) << q;
    }
}

namespace {

/// n photons in clusters of very different density (a dense core, a sparse halo, a thin sheet
/// on x = 0.5, where the forest's first cells meet) plus randomPhotons' copies and lattice
/// points, so that cells differ in size and queries meet photons at equal distances.
std::vector<Photon> clusteredPhotons(size_t n, uint64_t seed) {
    std::vector<Photon> v = randomPhotons(n, seed);
    Rng rng(seed, 2);
    for (size_t i = 0; i < n; ++i) {
        const double u = rng.uniform();
        if (u < 0.4)  // the core: a tenth of the box across
            for (int c = 0; c < 3; ++c) v[i].pos[c] = float(0.45 + 0.1 * rng.uniform());
        else if (u < 0.5)  // the sheet
            v[i].pos[0] = 0.5f;
    }
    return v;
}

/// The k smallest squared distances from rel to the photons, ascending.
std::vector<float> bruteForceDistances(const std::vector<Photon> &photons, const Vec3 &rel, size_t k) {
    const PackedFloat x[3] = {float(rel.x()), float(rel.y()), float(rel.z())};
    std::vector<float> d(photons.size());
    for (size_t i = 0; i < photons.size(); ++i) d[i] = PhotonDistance()(x, photons[i].pos, 3);
    k = std::min(k, d.size());
    std::partial_sort(d.begin(), d.begin() + ptrdiff_t(k), d.end());
    d.resize(k);
    return d;
}

}  // namespace

TEST(PhotonKnn, ForestFindsTheBruteForceNearestAtOneAndTwoThreads) {
    // 300k photons: a forest of several trees (cells of at most 2^16 photons).
    const std::vector<Photon> photons = clusteredPhotons(300000, 31);
    const Vec3 origin(0.25, 0, -1);
    std::unique_ptr<PhotonMap> maps[2];
    for (int t = 0; t < 2; ++t) {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(t + 1));
        maps[t] = std::make_unique<PhotonMap>(photons, origin);
    }
    ASSERT_GT(maps[0]->treeCount(), size_t(4));
    ASSERT_EQ(maps[0]->treeCount(), maps[1]->treeCount());
    // The same photons in the same (Morton) order, whatever the threads.
    ASSERT_EQ(maps[0]->size(), photons.size());
    for (size_t i = 0; i < photons.size(); ++i)
        for (int c = 0; c < 3; ++c)
            ASSERT_EQ(float(maps[0]->photons()[i].pos[c]), float(maps[1]->photons()[i].pos[c])) << i;

    Rng rng(32, 1);
    PhotonMap::Scratch s0(1), s1(1);
    for (int q = 0; q < 240; ++q) {
        const int k = q % 3 == 0 ? 1 : q % 3 == 1 ? 32 : 200;
        Vec3 rel(rng.uniform(), rng.uniform(), rng.uniform());
        if (q % 4 == 1) rel = Vec3(0.5 + 1e-3 * (rng.uniform() - 0.5), rel.y(), rel.z());  // at the first split
        if (q % 4 == 2) rel = Vec3(0.45 + 0.1 * rng.uniform(), 0.45 + 0.1 * rng.uniform(), 0.5);  // in the core
        if (q % 8 == 3) rel = Vec3(-0.5 + 2 * rng.uniform(), 1.5, -0.2);  // outside every box
        const PhotonNeighbour *f0 = nullptr, *f1 = nullptr;
        const size_t n0 = maps[0]->nearest(origin + rel, k, s0, f0);
        const size_t n1 = maps[1]->nearest(origin + rel, k, s1, f1);
        ASSERT_EQ(n0, size_t(k)) << q;
        ASSERT_EQ(n1, n0) << q;
        // Identical answers at one and two threads, entry by entry.
        for (size_t i = 0; i < n0; ++i) {
            ASSERT_EQ(f0[i].index, f1[i].index) << q << " " << i;
            ASSERT_EQ(f0[i].dist2, f1[i].dist2) << q << " " << i;
        }
        // The k nearest distances, and the farthest first.
        std::vector<float> got;
        for (size_t i = 0; i < n0; ++i) {
            const PackedFloat x[3] = {float(rel.x()), float(rel.y()), float(rel.z())};
            EXPECT_EQ(f0[i].dist2, PhotonDistance()(x, maps[0]->photons()[f0[i].index].pos, 3)) << q;
            got.push_back(f0[i].dist2);
        }
        EXPECT_EQ(f0[0].dist2, *std::max_element(got.begin(), got.end())) << q;
        std::sort(got.begin(), got.end());
        EXPECT_EQ(got, bruteForceDistances(photons, rel, size_t(k))) << q;
    }
}

TEST(PhotonKnn, SmallMapAndOnePointMapAreOneTree) {
    EXPECT_EQ(PhotonMap(randomPhotons(65536, 41), Vec3(0, 0, 0)).treeCount(), size_t(1));
    EXPECT_EQ(PhotonMap(randomPhotons(65537, 41), Vec3(0, 0, 0)).treeCount(), size_t(2));
    EXPECT_EQ(PhotonMap().treeCount(), size_t(0));
    // Every photon at one point: no Morton bit tells them apart, so one tree, and still exact.
    std::vector<Photon> same = randomPhotons(140000, 42);
    for (Photon &p : same)
        for (int c = 0; c < 3; ++c) p.pos[c] = 0.25f;
    const PhotonMap one(same, Vec3(0, 0, 0));
    EXPECT_EQ(one.treeCount(), size_t(1));
    PhotonMap::Scratch s(1);
    const PhotonNeighbour *f = nullptr;
    ASSERT_EQ(one.nearest(Vec3(0.25, 0.25, 0.5), 16, s, f), size_t(16));
    EXPECT_FLOAT_EQ(f[0].dist2, 0.0625f);
}
