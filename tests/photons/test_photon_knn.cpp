// The photon maps' k-nearest search (photons/photon_knn.h): the bounded max-heap result set
// finds the same photons as FLANN's KNNResultSet on the same kd-tree (same indices, same k-th
// distance, the same photon left out as the k-th when several are equally far), and
// PhotonMap::estimate is the brute-force k-nearest estimate.
#include "core/rng.h"
#include "photons/photon_knn.h"
#include "photons/photon_map.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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
