// vdb_photon — a radiance cache over the volume photon map: the k-nearest-photon estimate
// evaluated once per point of a regular lattice, where and when pass 2 first needs it, and
// interpolated trilinearly in between (Jensen's precomputed irradiance, in volume form).
//
// | parameter               | type          | default  | meaning                                  |
// |-------------------------|---------------|----------|------------------------------------------|
// | radiance_cache          | bool / "auto" | "auto"   | auto: on where the phase function's first band it leaves out weighs ≤ 0.08 (|g| ≤ 0.6), at the lowest such order |
// | radiance_cache_spacing  | double        | 0 (auto) | lattice spacing, in median gather radii; auto: 2 final gather, 1 plain |
//
// "auto" (autoOrder): the lookup band-limits the phase function to order L, leaving out the bands
// l > L, which weigh g^l; the cache is on at the smallest order L ≤ kMaxOrder whose first band
// left out, |g|^(L+1) for the most anisotropic volume, is at most kMaxOmittedBand (0.08): order 0
// for |g| ≤ 0.08, 1 to 0.28, 2 to 0.43, 3 to 0.53, 4 to 0.60, off above. The image's error is a
// small part of that weight, since the multiply scattered light the map holds carries little of
// its energy in the high bands: the Blender smoke at g 0.6 (sun, 32×32, 32 spp, 4 maps; image
// mean against the path tracer) read 0.9920 at order 2 (the band left out weighs 0.22), 0.9984
// at order 3 (0.13), 0.9986 without the cache. The cache takes 3–4× less pass-2 time there at
// the same relMSE (photon queries with their 32 density lookups are most of a gather's cost).
//
// What a lattice point holds. The estimate towards dOut, Σ_i ΔΦ_i p(ω_i → dOut) / V, with the
// phase function band-limited to Legendre order L (PhaseMix::evalBandLimited) is, by the
// addition theorem, Σ_l G_l Σ_m Y_lm(dOut) C_lm with C_lm = Σ_i ΔΦ_i Y_lm(ω_i) / V (real
// spherical harmonics) and G_l = g^l (a mixture: the lobes' weighted g^l). So a point stores the
// (L+1)² moments C_lm per channel, whatever g, plus the gather radius r and the mean σ_s over
// the gather ball (the density-normalised gather's 32-point mean; its photons weighted by the
// ball's local-linear kernel, photons/ball_kernel.h, as the direct estimate's). A lookup interpolates the
// moments and the mean σ_s, evaluates the moments towards dOut with the phase function there and
// scales by σ_s(x)/σ̄_s (capped at 8), as the direct estimate does: both factors are smooth at
// the scale r, so interpolating them at spacing r/2 adds little blur, while the sharp σ_s(x)
// stays exact.
//
// Cost: one k-NN query and 33 density lookups per lattice point instead of per gather; a lookup
// reads 8 points. Points are filled lazily, each by whichever thread first needs it; a point's
// value depends only on where it is, so images are the same whatever the thread count or tile.
// Only bricks of 4³ points that overlap a non-empty majorant cell exist (the rest of the box is
// empty space no gather reaches); the worst case, all of them filled, is checked against the
// memory budget up front (the spacing doubles until it fits).
#pragma once

#include "media/media.h"
#include "photons/photon_map.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

namespace vdbp {

class RadianceCache {
public:
    /// The highest spherical-harmonic order a lattice point holds (25 moments a channel).
    static constexpr int kMaxOrder = 4;
    /// The weight of the first band left out that "auto" accepts (see the file comment).
    static constexpr double kMaxOmittedBand = 0.08;
    /// render.radiance_cache "auto": the order for media whose largest |g| is `maxAbsG`, or −1
    /// (no cache) where even kMaxOrder leaves out a band heavier than kMaxOmittedBand.
    static int autoOrder(double maxAbsG);

    struct Params {
        int k = 32;                  ///< photons per estimate (gather_k)
        double maxRadius = 0;        ///< max_gather_radius; 0 = none
        int order = 2;               ///< Legendre / spherical-harmonic order L, 0..kMaxOrder
        double spacingRadii = 0.5;   ///< lattice spacing in median gather radii
        bool densityNormalized = true;
        uint64_t memoryBudget = 0;   ///< bytes the filled cache may take at most; 0 = no limit
    };

    /// Sizes the lattice from the gather radii at a spread sample of the photons. The cache is
    /// usable() unless the map holds fewer than k photons or nothing fits the budget.
    RadianceCache(const PhotonMap &map, const Media &media, const Params &params);
    ~RadianceCache();
    RadianceCache(const RadianceCache &) = delete;
    RadianceCache &operator=(const RadianceCache &) = delete;

    bool usable() const { return usable_; }
    double spacing() const { return h_; }
    int order() const { return order_; }
    /// Points the lattice could hold (in the bricks that exist), and their bytes when filled.
    size_t capacityPoints() const { return size_t(brickCount_) * kBrickPoints; }
    size_t capacityBytes() const { return size_t(brickCount_) * brickBytes(); }
    /// Points filled so far (a statistic: it depends on thread timing only through races that
    /// compute a point twice).
    size_t filledPoints() const { return filled_.load(std::memory_order_relaxed); }

    /// The estimate at x towards dOut (σ_s·∫p·L_in, as PhotonMap::estimate times the density
    /// ratio when densityNormalized), and the interpolated gather radius. `sigmaS` is σ_s at x.
    /// False when x's lattice cell is outside the cache (then take the direct estimate).
    bool lookup(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, const RGB &sigmaS,
                Media::Accessor &acc, PhotonMap::Scratch &scratch, RGB &E, double &radius) const;

private:
    static constexpr int kBrickSide = 4, kBrickPoints = kBrickSide * kBrickSide * kBrickSide;
    struct Brick;
    int stride() const { return 3 * coeffs_ + 2; }  ///< floats a point: moments, σ̄_s, r
    size_t brickBytes() const;
    /// Chooses h_ and marks the bricks that exist; false when none fits the budget.
    bool layOut(double h, uint64_t budget);
    /// The values of lattice point (i, j, k) (filled on first use), or null outside the cache.
    const float *point(int i, int j, int k, Media::Accessor &acc, PhotonMap::Scratch &scratch) const;
    void fill(const Vec3 &p, float *out, Media::Accessor &acc, PhotonMap::Scratch &scratch) const;

    const PhotonMap &map_;
    const Media &media_;
    Params params_;
    int order_ = 2, coeffs_ = 9;
    bool usable_ = false;
    double h_ = 0;
    Vec3 lo_{0, 0, 0};
    int n_[3] = {0, 0, 0};       ///< lattice points per axis
    int nb_[3] = {0, 0, 0};      ///< bricks per axis
    std::vector<int32_t> slot_;  ///< brick → index into bricks_, −1: no brick (empty space)
    int32_t brickCount_ = 0;
    std::unique_ptr<std::atomic<Brick *>[]> bricks_;
    mutable std::atomic<size_t> filled_{0};
};

}  // namespace vdbp
