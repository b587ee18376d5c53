// vdb_photon — the FLANN plumbing of the photon maps (PhotonMap, SurfacePhotonMap): the kd-tree
// type over packed photons and the result set of a k-nearest query.
//
// Internal to src/photons (and the tests and micro-benchmarks that measure it): it pulls in
// FLANN's headers, which photon_map.h keeps out of everything else.
//
// **PhotonDistance** is squared Euclidean distance on the photons' PackedFloat positions. FLANN
// indexes the 18-byte photons in place (a Matrix with a row stride of sizeof(Photon),
// reorder=false): its ElementType is PackedFloat, so no misaligned float is ever loaded, and the
// three coordinates are unrolled (FLANN's L2_Simple loops over a run-time length).
//
// **NearestPhotons** is what the radiance estimates need from a query and nothing more: the k
// nearest photons in no particular order and the k-th distance. A bounded max-heap (Jensen's
// photon-map heap): an insertion while it fills is an append, the heap is built once when it is
// full, and a closer photon then replaces the farthest in O(log k), against FLANN's
// KNNResultSet, which keeps the k sorted (an O(k) shift a closer photon) and scans for a
// duplicate index (which a single kd-tree's exact search never produces). Ties are broken as
// KNNResultSet breaks them: among photons at the same distance the one found first is the
// nearer, so the set (and the photon left out as the k-th) is the one KNNResultSet keeps,
// checked on random queries by tests/photons/test_photon_knn.cpp.
#pragma once

#include "photons/photon.h"
#include "photons/photon_map.h"

#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/result_set.h>

#include <cstdint>
#include <limits>
#include <vector>

namespace vdbp {

struct PhotonDistance {
    typedef bool is_kdtree_distance;
    typedef PackedFloat ElementType;
    typedef float ResultType;

    /// Squared distance between two points of `size` (= 3) coordinates.
    template <typename It1, typename It2>
    ResultType operator()(It1 a, It2 b, size_t size, ResultType /*worst_dist*/ = -1) const {
        if (size == 3) {
            const float d0 = float(a[0]) - float(b[0]), d1 = float(a[1]) - float(b[1]),
                        d2 = float(a[2]) - float(b[2]);
            return d0 * d0 + d1 * d1 + d2 * d2;
        }
        ResultType r = 0;
        for (size_t i = 0; i < size; ++i) {
            const float d = float(a[i]) - float(b[i]);
            r += d * d;
        }
        return r;
    }
    /// One coordinate's share of the squared distance (FLANN's kd-tree bounds).
    template <typename U, typename V>
    ResultType accum_dist(const U &a, const V &b, int) const {
        const float d = float(a) - float(b);
        return d * d;
    }
};

using PhotonKdTree = flann::KDTreeSingleIndex<PhotonDistance>;

/// @brief The k nearest photons of one query, unordered; entry 0 is the farthest once the query
/// is done (finish()).
class NearestPhotons final : public flann::ResultSet<float> {
public:
    using Entry = PhotonNeighbour;  ///< `order` breaks ties as KNNResultSet does

    explicit NearestPhotons(int k) : k_(size_t(std::max(k, 1))), heap_(k_) { clear(); }

    void clear() {
        n_ = 0;
        found_ = 0;
        base_ = 0;
        worst_ = std::numeric_limits<float>::max();
    }
    /// What the tree searched next numbers its points from (a tree over photons[base, …) of the
    /// map reports index i as photon base + i): PhotonMap's forest searches several trees into
    /// one result. clear() sets it to 0.
    void setBase(uint32_t base) { base_ = base; }
    bool full() const override { return n_ == k_; }
    float worstDist() const override { return worst_; }
    void addPoint(float dist, size_t index) override {
        if (!(dist < worst_)) return;  // KNNResultSet keeps the first of equal distances too
        const Entry e{dist, base_ + uint32_t(index), found_++};
        if (n_ < k_) {
            heap_[n_++] = e;
            if (n_ == k_) {
                for (size_t i = k_ / 2; i-- > 0;) siftDown(i);
                worst_ = heap_[0].dist2;
            }
            return;
        }
        heap_[0] = e;  // closer than the farthest: replaces it
        siftDown(0);
        worst_ = heap_[0].dist2;
    }
    /// Puts the farthest (the last found of equal farthest) first when fewer than k were found.
    void finish() {
        if (n_ < k_)
            for (size_t i = n_ / 2; i-- > 0;) siftDown(i);
    }

    size_t size() const { return n_; }
    const Entry *entries() const { return heap_.data(); }
    int k() const { return int(k_); }

private:
    /// a is farther than b: larger distance, or equal distance and found later.
    static bool farther(const Entry &a, const Entry &b) {
        return a.dist2 > b.dist2 || (a.dist2 == b.dist2 && a.order > b.order);
    }
    void siftDown(size_t i) {
        const Entry e = heap_[i];
        for (;;) {
            size_t c = 2 * i + 1;
            if (c >= n_) break;
            if (c + 1 < n_ && farther(heap_[c + 1], heap_[c])) ++c;
            if (!farther(heap_[c], e)) break;
            heap_[i] = heap_[c];
            i = c;
        }
        heap_[i] = e;
    }

    size_t k_;
    std::vector<Entry> heap_;
    size_t n_ = 0;
    uint32_t found_ = 0;
    uint32_t base_ = 0;
    float worst_;
};

}  // namespace vdbp
