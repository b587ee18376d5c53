// vdb_photon — the weights of the photons in a gather ball: the density-normalised, local-linear
// radiance estimate.
//
// A volume photon map's photons are spread with density ∝ σ_s(y)·L(y) (L the in-scattered
// radiance, direction aside), so the ball estimate Σ ΔΦ_i / V reads the ball's mean of σ_s·L.
// The density-normalised estimate divides by the ball's mean σ_s (M0) and multiplies by σ_s(x):
// exact where L is constant over the ball, whatever the density does in it. Where L changes
// across the ball it reads L at the ball's σ_s-weighted centroid, not at x: at a medium's face
// the ball's part inside lies deeper than x, where the multiply scattered light is brighter, so
// the estimate there is biased high, and more so the sharper the face (a Nadaraya–Watson
// estimator's boundary bias). The local-linear estimate removes that first-order term: with the
// photon density modelled as σ_s(y)·(a + b·(y − x)) over the ball, least squares on the σ_s
// moments M0 = ⟨σ_s⟩, M1 = ⟨σ_s·o⟩, M2 = ⟨σ_s·o·oᵀ⟩ (o = y − x, ⟨⟩ the mean over the ball) give
//     a = Σ ΔΦ_i (1 − z·o_i) / (V·(M0 − M1·z)),   z = M2⁻¹ M1,
// a kernel estimate whose photon weights are w(o) = M0·(1 − z·o)/(M0 − M1·z) (1 everywhere
// inside a ball of uniform density: M1 = 0). Measured against the path tracer (image means,
// albedo 0.99, 500k photons, 3 maps each): a hard-edged homogeneous sphere lit by a sun 1.0057
// → 1.0013, by a point light 1.0129 → 1.0031; the Blender smoke (g 0.6) 1.0110 → 1.0026 and
// 1.0092 → 0.9982; the sample cloud 1.0054 → 1.0004 and 1.0155 → 1.0080; relMSE unchanged or
// lower (the smoke at 64×64, 16 spp: 7.2e-4 → 7.0e-4, 1.32e-3 → 1.25e-3).
//
// The moments come from 32 points of equal weight spread through the ball (the centres of the
// 4×4×4 cells of its bounding cube that lie inside it). Where the fit is ill-conditioned (M0 −
// M1·z below a quarter of M0: a ball that holds only a thin sliver of medium) the weights fall
// back to 1, the density-normalised estimate.
#pragma once

#include "media/media.h"

namespace vdbp {

/// @brief The σ_s moments of a ball (means over 32 points spread through it, σ_s averaged over
/// the channels) and the local-linear photon weights built on them.
class BallKernel {
public:
    /// The density-normalised estimates multiply by σ_s(x)/⟨σ_s⟩ up to this ratio (a dense
    /// point in a ball of thin medium would otherwise amplify the few photons there).
    static constexpr double kMaxDensityRatio = 8.0;

    BallKernel() = default;
    /// Reads σ_s at the ball's 32 points and fits the weights. `localLinear` false: the weights
    /// are 1 (only M0 is used).
    BallKernel(const Media &media, const Vec3 &center, double radius, Media::Accessor &acc,
               bool localLinear = true);
    /// ⟨σ_s⟩ over the ball.
    double meanSigmaS() const { return m0_; }
    /// The weight of a photon at `offset` from the centre: 1 for the density-normalised
    /// estimate, M0·(1 − z·offset)/(M0 − M1·z) when the linear fit is used (can be negative near
    /// the ball's far side; the weighted sum is an unbiased estimate of M0·L(x) for L linear).
    double weight(const Vec3 &offset) const { return corrected_ ? scale_ * (1.0 - z_.dot(offset)) : 1.0; }
    /// Whether the linear fit is in use (not ill-conditioned, not a uniform ball).
    bool corrected() const { return corrected_; }

private:
    double m0_ = 0;
    Vec3 z_{0, 0, 0};
    double scale_ = 1;  ///< M0 / (M0 − M1·z)
    bool corrected_ = false;
};

}  // namespace vdbp
