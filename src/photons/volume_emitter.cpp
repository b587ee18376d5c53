#include "photons/volume_emitter.h"

#include <algorithm>

namespace vdbp {

namespace {
RGB emissionOf(const GridMedium &v, const Vec3 &p, GridMedium::Accessor &a) {
    return v.emissionSource(p, v.density(p, a), a);
}
}  // namespace

VolumeEmitter::VolumeEmitter(const Media &media) : media_(&media) {
    Media::Accessor acc = media.accessor();
    for (size_t vi = 0; vi < media.volumes().size(); ++vi) {
        const GridMedium &v = *media.volumes()[vi];
        if (!v.hasEmission()) continue;
        GridMedium::Accessor &a = acc.perVolume[vi];
        const Affine &A = v.emissionIndexToWorld();
        v.forEachEmissionVoxel([&](const Vec3 &center, double volume, int size) {
            // A block of a tile is weighted by the most it emits at its centre and eight points
            // a quarter of its edge around it (the density can vary across it). A voxel that
            // emits nothing at its centre (the rim next to emitting voxels, or no density
            // there) is weighted by the mean of what its cell's eight corners emit: lookups
            // interpolate, and the emission of any voxel around reaches a corner, so every
            // point that emits lies in a cell of weight > 0 (short of a cell where σ_a and Le
            // each vanish at the corners where the other does not). Photons start uniformly
            // over a cell, weighted by what is emitted where they start: unbiased.
            RGB e = emissionOf(v, center, a);
            const auto around = [&](int i, double q) {
                return emissionOf(v, center + A.applyVector(Vec3(i & 1 ? q : -q, i & 2 ? q : -q, i & 4 ? q : -q)), a);
            };
            if (size > 1) {
                for (int i = 0; i < 8; ++i) {
                    const RGB ei = around(i, 0.25 * size);
                    if (ei.average() > e.average()) e = ei;
                }
            } else if (!(e.average() > 0)) {
                for (int i = 0; i < 8; ++i) e += around(i, 0.5) / 8.0;
            }
            const double w = e.average() * volume;
            if (!(w > 0)) return;
            total_ += w;
            voxels_.push_back({center, uint32_t(vi), size});
            cdf_.push_back(total_);
            power_ += e * (4.0 * kPi * volume);
        });
    }
}

PhotonEmission VolumeEmitter::emitPhoton(const EmissionSample &s, Rng &rng, Media::Accessor &acc) const {
    // Pick a voxel by its weight, then a uniform point in it.
    const double x = s.u[0] * total_;
    size_t i = size_t(std::upper_bound(cdf_.begin(), cdf_.end(), x) - cdf_.begin());
    i = std::min(i, cdf_.size() - 1);
    const double wi = cdf_[i] - (i ? cdf_[i - 1] : 0.0);
    const Voxel &vx = voxels_[i];
    const GridMedium &v = *media_->volumes()[vx.volume];
    const Affine &A = v.emissionIndexToWorld();
    const Vec3 jitter(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5);
    const Vec3 p = vx.center + A.applyVector(jitter * double(vx.size));
    // Weight = 4π σ_a Le(p) / pdf(p), pdf(p) = wi / (total · cell volume).
    const double volume = std::abs(A.determinant()) * vx.size * vx.size * vx.size;
    const RGB e = emissionOf(v, p, acc.perVolume[vx.volume]);
    return {{p, uniformSphere(s.u[2], s.u[3])}, e * (4.0 * kPi * total_ * volume / wi)};
}

}  // namespace vdbp
