#include "photons/photon_map.h"

#include "core/error.h"
#include "photons/morton_order.h"
#include "photons/photon_knn.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace vdbp {

struct PhotonMap::Index {
    std::unique_ptr<PhotonKdTree> tree;
};

struct PhotonMap::Scratch::Impl {
    explicit Impl(int k_) : k(k_), result(k_) {}
    int k;
    NearestPhotons result;
};

PhotonMap::Scratch::Scratch(int k) : impl(std::make_shared<Impl>(std::max(k, 1))) {}

PhotonMap::PhotonMap() = default;
PhotonMap::~PhotonMap() = default;
PhotonMap::PhotonMap(PhotonMap &&) noexcept = default;
PhotonMap &PhotonMap::operator=(PhotonMap &&) noexcept = default;

PhotonMap::PhotonMap(std::vector<Photon> photons, const Vec3 &origin, int leafSize)
    : photons_(std::move(photons)), origin_(origin) {
    if (photons_.empty()) return;
    if (photons_.size() >= size_t(0x7fffffff))
        throw Error(kExitOutOfMemory, "photon map: " + std::to_string(photons_.size()) +
                                          " photons stored, more than the kd-tree indexes (2^31 - 1)");
    sortAlongMortonCurve(photons_);
    index_ = std::make_unique<Index>();
    // FLANN's exact single kd-tree, indexing the photons' positions in place (a row stride of
    // sizeof(Photon); reorder=false, so it keeps no copy of the points): with the photons in
    // Morton order a leaf's photons are neighbours in memory anyway. Memory per stored photon:
    // 18 (the photon) + 8 (FLANN's row pointer) + 4 (its index permutation) + the nodes.
    flann::KDTreeSingleIndexParams params(/*leaf_max_size=*/std::max(1, leafSize), /*reorder=*/false);
    index_->tree = std::make_unique<PhotonKdTree>(
        flann::Matrix<PackedFloat>(photons_.data()->pos, photons_.size(), 3, sizeof(Photon)), params);
    index_->tree->buildIndex();
}

size_t PhotonMap::memoryBytes() const {
    if (!index_) return photons_.capacity() * sizeof(Photon);
    // FLANN's usedMemory counts its node pool and permutation, not its row pointers
    // (NNIndex::points_, resized to exactly one pointer a photon).
    return photons_.capacity() * sizeof(Photon) + size_t(index_->tree->usedMemory()) +
           photons_.size() * sizeof(PackedFloat *);
}

namespace {
/// The k nearest photons to the query into s.result (finished: entry 0 the farthest).
size_t query(const PhotonKdTree &tree, const Vec3 &rel, PhotonMap::Scratch::Impl &s) {
    s.result.clear();
    const PackedFloat q[3] = {float(rel.x()), float(rel.y()), float(rel.z())};
    tree.findNeighbors(s.result, q, flann::SearchParams(flann::FLANN_CHECKS_UNLIMITED, 0.0f));
    s.result.finish();
    return s.result.size();
}
}  // namespace

RGB PhotonMap::estimate(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, int k,
                        double maxRadius, Scratch &scratch, double *radius, int phaseOrder) const {
    if (radius) *radius = 0;
    if (!index_ || k < 1) return RGB(0.0);
    Scratch::Impl &s = *scratch.impl;
    if (s.k != k) s = Scratch::Impl(k);
    const size_t n = query(*index_->tree, x - origin_, s);  // in double, then to the photons' float frame
    if (n < 2) return RGB(0.0);
    const PhotonNeighbour *found = s.result.entries();

    // Gather radius: the farthest photon found (found[0], left out of the sum), or the cap
    // (then every photon inside it counts).
    double r2 = double(found[0].dist2);
    const double max2 = maxRadius > 0 ? maxRadius * maxRadius : kInfinity;
    const bool capped = r2 > max2;
    if (capped) r2 = max2;
    if (!(r2 > 0)) return RGB(0.0);  // all photons at one point: no density

    RGB sum(0.0);
    size_t inside = 0;
    for (size_t i = capped ? 0 : 1; i < n; ++i) {
        if (capped && !(double(found[i].dist2) < r2)) continue;
        ++inside;
        const Photon &p = photons_[found[i].index];
        sum += p.flux() * (phaseOrder < 0 ? phase.eval(p.direction(), dOut)
                                          : phase.evalBandLimited(p.direction(), dOut, phaseOrder));
    }
    if (inside == 0) return RGB(0.0);
    sum = max(sum, RGB(0.0));  // a band-limited phase function can dip below zero
    if (radius) *radius = std::sqrt(r2);
    const double volume = (4.0 / 3.0) * kPi * r2 * std::sqrt(r2);
    return sum / volume;
}

void PhotonMap::forSpreadPhotons(size_t samples, int k, double maxRadius,
                                 const std::function<void(const Vec3 &, double)> &fn) const {
    const size_t n = size();
    if (k < 1 || n == 0) return;
    samples = std::min(n, samples);
    Scratch scratch(k);
    for (size_t s = 0; s < samples; ++s) {
        const Vec3 x = photons_[(2 * s + 1) * n / (2 * samples)].position() + origin_;
        const PhotonNeighbour *found = nullptr;
        if (nearest(x, k, scratch, found) < 2) continue;
        double r = std::sqrt(double(found[0].dist2));
        if (maxRadius > 0) r = std::min(r, maxRadius);
        fn(x, r);
    }
}

size_t PhotonMap::nearest(const Vec3 &x, int k, Scratch &scratch, const PhotonNeighbour *&found) const {
    found = nullptr;
    if (!index_ || k < 1) return 0;
    Scratch::Impl &s = *scratch.impl;
    if (s.k != k) s = Scratch::Impl(k);
    const size_t n = query(*index_->tree, x - origin_, s);
    found = s.result.entries();
    return n;
}

}  // namespace vdbp
