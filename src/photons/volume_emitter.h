// vdb_photon — emissive volumes as photon sources.
//
// Fire lights its own smoke: photons start inside emissive voxels with power ∝ σ_a·Le, in
// uniformly distributed directions. Voxels are chosen in proportion to σ_a·Le at their centre
// (at their cell's corners where the centre emits nothing: the rim around the emitting voxels,
// which the trilinear lookups make emit), the position is uniform in the voxel, and the
// photon's power is re-weighted by the true σ_a·Le at that point, so the estimate is unbiased.
#pragma once

#include "lights/light.h"
#include "media/media.h"

#include <vector>

namespace vdbp {

class VolumeEmitter {
public:
    explicit VolumeEmitter(const Media &media);
    bool empty() const { return cdf_.empty() || !(total_ > 0); }
    /// Estimated emitted power, W (RGB), 4π ∫ σ_a Le dV.
    RGB power() const { return power_; }
    /// `acc` must come from the same Media. The voxel from s.u[0], the direction from s.u[2..3],
    /// the point in the voxel from `rng`.
    PhotonEmission emitPhoton(const EmissionSample &s, Rng &rng, Media::Accessor &acc) const;

private:
    struct Voxel {
        Vec3 center;
        uint32_t volume;
        int size;  ///< edge of the emitting cell in index voxels (1, or 8 for a block of a tile)
    };
    const Media *media_;
    std::vector<Voxel> voxels_;
    std::vector<double> cdf_;  ///< running sums of the proposal weights
    double total_ = 0;
    RGB power_;
};

}  // namespace vdbp
