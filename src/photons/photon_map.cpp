#include "photons/photon_map.h"

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_single_index.h>
#include <flann/util/result_set.h>

namespace vdbp {

using KdTree = flann::KDTreeSingleIndex<flann::L2_Simple<float>>;

struct PhotonMap::Index {
    std::unique_ptr<KdTree> tree;
};

struct PhotonMap::Scratch::Impl {
    explicit Impl(int k_) : k(k_), result(k_), indices(size_t(k_)), dists(size_t(k_)) {}
    int k;
    flann::KNNResultSet<float> result;
    std::vector<size_t> indices;
    std::vector<float> dists;
};

PhotonMap::Scratch::Scratch(int k) : impl(std::make_shared<Impl>(std::max(k, 1))) {}

PhotonMap::PhotonMap() = default;
PhotonMap::~PhotonMap() = default;
PhotonMap::PhotonMap(PhotonMap &&) noexcept = default;
PhotonMap &PhotonMap::operator=(PhotonMap &&) noexcept = default;

PhotonMap::PhotonMap(std::vector<Photon> photons, const Vec3 &origin)
    : photons_(std::move(photons)), origin_(origin) {
    if (photons_.empty()) return;
    points_.resize(photons_.size() * 3);
    for (size_t i = 0; i < photons_.size(); ++i)
        for (int c = 0; c < 3; ++c) points_[i * 3 + c] = photons_[i].pos[c];
    index_ = std::make_unique<Index>();
    // reorder=true: FLANN keeps its own copy of the points in tree order, so a query walks
    // contiguous memory (1.5–2.6× faster k-NN queries than reorder=false in tools/bench_micro,
    // for 12 more bytes per photon); the indices it returns are still positions in photons_.
    flann::KDTreeSingleIndexParams params(/*leaf_max_size=*/12, /*reorder=*/true);
    index_->tree = std::make_unique<KdTree>(
        flann::Matrix<float>(points_.data(), photons_.size(), 3), params);
    index_->tree->buildIndex();
}

size_t PhotonMap::memoryBytes() const {
    return photons_.capacity() * sizeof(Photon) + points_.capacity() * sizeof(float) +
           (index_ ? index_->tree->usedMemory() : 0);
}

RGB PhotonMap::estimate(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, int k,
                        double maxRadius, Scratch &scratch, double *radius, int phaseOrder) const {
    if (radius) *radius = 0;
    if (!index_ || k < 1) return RGB(0.0);
    Scratch::Impl &s = *scratch.impl;
    if (s.k != k) s = Scratch::Impl(k);
    s.result.clear();
    const Vec3 rel = x - origin_;  // in double, then to the photons' float frame
    const float q[3] = {float(rel.x()), float(rel.y()), float(rel.z())};
    index_->tree->findNeighbors(s.result, q, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED, 0.0f));
    const size_t n = s.result.size();
    if (n < 2) return RGB(0.0);
    s.result.copy(s.indices.data(), s.dists.data(), n, true);

    // Gather radius: the farthest photon found (left out of the sum), or the cap.
    double r2 = double(s.dists[n - 1]);
    const double max2 = maxRadius > 0 ? maxRadius * maxRadius : kInfinity;
    size_t inside = n - 1;
    if (r2 > max2) {
        r2 = max2;
        inside = 0;
        while (inside < n && double(s.dists[inside]) < r2) ++inside;
    }
    if (!(r2 > 0) || inside == 0) return RGB(0.0);  // all photons at one point: no density

    RGB sum(0.0);
    for (size_t i = 0; i < inside; ++i) {
        const Photon &p = photons_[s.indices[i]];
        sum += p.flux() * (phaseOrder < 0 ? phase.eval(p.direction(), dOut)
                                          : phase.evalBandLimited(p.direction(), dOut, phaseOrder));
    }
    sum = max(sum, RGB(0.0));  // a band-limited phase function can dip below zero
    if (radius) *radius = std::sqrt(r2);
    const double volume = (4.0 / 3.0) * kPi * r2 * std::sqrt(r2);
    return sum / volume;
}

size_t PhotonMap::nearest(const Vec3 &x, int k, Scratch &scratch, const size_t *&indices,
                          const float *&dist2) const {
    if (!index_ || k < 1) return 0;
    Scratch::Impl &s = *scratch.impl;
    if (s.k != k) s = Scratch::Impl(k);
    s.result.clear();
    const Vec3 rel = x - origin_;
    const float q[3] = {float(rel.x()), float(rel.y()), float(rel.z())};
    index_->tree->findNeighbors(s.result, q, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED, 0.0f));
    const size_t n = s.result.size();
    s.result.copy(s.indices.data(), s.dists.data(), n, true);
    indices = s.indices.data();
    dist2 = s.dists.data();
    return n;
}

}  // namespace vdbp
