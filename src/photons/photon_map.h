// vdb_photon — the volume photon map: photons indexed by FLANN's exact kd-tree, and the
// k-nearest-photon radiance estimate of Jensen & Christensen (1998).
//
// | parameter         | type   | default | meaning                                           |
// |-------------------|--------|---------|---------------------------------------------------|
// | gather_k          | int    | 64      | photons in the estimate                           |
// | max_gather_radius | double | 0       | world units; 0 = no limit                         |
//
// The index is a forest: FLANN's exact kd-tree over each Morton cell of at most
// max(2^16, n/16) photons, the trees built in parallel, under a small tree of the cells' boxes
// that a query descends nearest first, skipping boxes beyond the k-th photon found. It finds
// the k nearest that one tree finds; only the order of search (which of equally far photons
// counts as the k-th) can differ.
//
// estimate(x, ω) = Σ_{i<k} p(ω_i → ω) ΔΦ_i / (4/3 π r_k³) approximates σ_s ∫ p L dω' (the
// photons were stored with density σ_s·fluence, so σ_s cancels). r_k is the distance to the
// k-th photon, which itself is left out of the sum: (k−1)/V_k is the unbiased density estimate
// for a Poisson process.
#pragma once

#include "media/media.h"
#include "media/phase_hg.h"
#include "photons/photon.h"

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

namespace vdbp {

/// One of the k nearest photons of a query (PhotonMap::nearest).
struct PhotonNeighbour {
    float dist2;     ///< squared distance to the query point
    uint32_t index;  ///< in PhotonMap::photons()
    uint32_t order;  ///< when the search found it (ties at one distance: the first found is nearer)
};

class PhotonMap {
public:
    /// Per-thread scratch for queries (no allocation per query).
    struct Scratch {
        explicit Scratch(int k = 1);
        struct Impl;
        std::shared_ptr<Impl> impl;
    };

    PhotonMap();
    ~PhotonMap();
    /// Photons a kd-tree leaf holds at most (FLANN's leaf_max_size), chosen by measurement
    /// (docs/performance.md, "The three hottest functions"): FLANN's 48-byte nodes cost 8.6,
    /// 4.3, 2.1, 1.4 and 1.05 bytes a photon at leaves of 16, 32, 64, 96 and 128, while k = 32
    /// and 64 queries took the same time from 16 to 128 within the busy machine's ±20 % (the
    /// photons are in Morton order, so a leaf is one run of memory). 96 keeps a map under 32
    /// bytes a photon.
    static constexpr int kLeafSize = 96;

    /// Takes the photons, whose positions are relative to `origin` (photonOrigin()), puts them
    /// in Morton order (photons() is in that order) and builds the kd-trees over them.
    /// `leafSize` other than kLeafSize and `maxTreePhotons` (photons a tree holds at most; 0 =
    /// the forest's rule, SIZE_MAX = one tree) are for the micro-benchmarks.
    PhotonMap(std::vector<Photon> photons, const Vec3 &origin, int leafSize = kLeafSize,
              size_t maxTreePhotons = 0);
    PhotonMap(PhotonMap &&) noexcept;
    PhotonMap &operator=(PhotonMap &&) noexcept;

    size_t size() const { return photons_.size(); }
    const std::vector<Photon> &photons() const { return photons_; }
    /// What the photons' positions are relative to (world = position() + origin()).
    const Vec3 &origin() const { return origin_; }
    /// The share of the pass's scatterings that came after a photon's first
    /// (PhotonPassStats::multipleScatteringShare, or the photon-map file's), which decides the
    /// final gather; −1: not measured (a map built from photons alone), which takes the gather.
    double multipleScatteringShare() const { return multipleShare_; }
    void setMultipleScatteringShare(double share) { multipleShare_ = share; }
    /// What the map holds: the photons, FLANN's row pointers (8 bytes a photon), its index
    /// permutation (4) and its node pool (48-byte nodes, ~1.4 bytes a photon at kLeafSize).
    size_t memoryBytes() const;
    /// How many kd-trees the map is split into (one up to 2^16 photons; photon_map.cpp, PhotonMap::Index):
    /// their builds run in parallel, and a query searches them nearest first.
    size_t treeCount() const;

    /// In-scattered radiance from the stored photons at x towards dOut (direction of travel
    /// of the scattered light). Writes the gather radius used to `radius`.
    /// `phaseOrder` ≥ 0 evaluates the phase function band-limited to that Legendre order
    /// (PhaseMix::evalBandLimited); −1 uses the exact HG.
    RGB estimate(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, int k,
                 double maxRadius, Scratch &scratch, double *radius = nullptr,
                 int phaseOrder = -1) const;
    /// The density-normalised estimate at x, where the medium's σ_s is `sigmaS` (the
    /// integrator's default, render.density_normalized_gather): the ball's photons weighted by
    /// its local-linear kernel (photons/ball_kernel.h; weights 1 when `localLinear` is false),
    /// times min(σ_s(x) / ⟨σ_s⟩, BallKernel::kMaxDensityRatio) (the estimate is kept as it is
    /// where the ball holds no scattering medium). Clamped at 0 per channel.
    RGB estimateNormalized(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, int k,
                           double maxRadius, Scratch &scratch, const Media &media, Media::Accessor &acc,
                           const RGB &sigmaS, bool localLinear, double *radius = nullptr,
                           int phaseOrder = -1) const;

    /// The k nearest photons to x (fewer in a smaller map), held in `scratch` until its next
    /// query: `found[0]` is the farthest (of equally far ones, the last the search found: the
    /// one FLANN's sorted KNNResultSet would put last had it searched the trees in the same
    /// order), the others in no particular order.
    /// Returns how many. The estimates need no more (photons/photon_knn.h).
    size_t nearest(const Vec3 &x, int k, Scratch &scratch, const PhotonNeighbour *&found) const;

    /// For up to `samples` photons spread evenly through the map (it is in Morton order, so
    /// through space too): fn(position, r), r the radius of the k-nearest ball there (the
    /// farthest photon's distance, capped at maxRadius when > 0). Photons with fewer than two
    /// neighbours are skipped. The gather radii the radiance cache and the integrator size
    /// themselves by.
    void forSpreadPhotons(size_t samples, int k, double maxRadius,
                          const std::function<void(const Vec3 &, double)> &fn) const;

private:
    struct Index;
    std::vector<Photon> photons_;
    Vec3 origin_{0, 0, 0};
    double multipleShare_ = -1;
    std::unique_ptr<Index> index_;
};

}  // namespace vdbp
