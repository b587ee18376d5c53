// vdb_photon — every volume of a scene behind one interface.
//
// Coefficients of overlapping volumes add; the phase function at a point is the mixture of the
// volumes' HG lobes weighted by their scattering. One MajorantGrid covers all volumes.
#pragma once

#include "media/grid_medium.h"
#include "media/majorant_grid.h"
#include "media/phase_hg.h"
#include "core/work_counts.h"

#include <memory>
#include <vector>

namespace vdbp {

/// @brief The medium at one point.
struct MediumPoint {
    RGB sigmaA, sigmaS;
    RGB emission;   ///< the source term σ_a·Le (W·m⁻³·sr⁻¹ per unit length of ray)
    PhaseMix phase;
    RGB sigmaT() const { return sigmaA + sigmaS; }
};

class Media {
public:
    /// Per-thread lookup state; it also counts the work done through it.
    struct Accessor {
        std::vector<GridMedium::Accessor> perVolume;
        WorkCounts counts;
    };

    Media() = default;
    /// Takes the volumes and builds the majorant grid (cells of `majorantCellVoxels` voxels).
    explicit Media(std::vector<std::unique_ptr<GridMedium>> volumes, double majorantCellVoxels = 4.0);

    Accessor accessor() const;
    /// Coefficients at p; emission is only looked up when `withEmission`.
    MediumPoint sample(const Vec3 &p, Accessor &acc, bool withEmission = true) const;
    /// σ_t at p alone, bit for bit sample(p).sigmaT() (the same sums in the same order), for
    /// ratio tracking, which needs nothing else.
    RGB sigmaT(const Vec3 &p, Accessor &acc) const;

    bool empty() const { return volumes_.empty() || bounds_.empty(); }
    const Box3 &bounds() const { return bounds_; }
    double finestVoxel() const { return finestVoxel_; }
    bool hasEmission() const { return hasEmission_; }
    bool hasScattering() const { return hasScattering_; }
    const MajorantGrid &majorants() const { return majorants_; }
    const std::vector<std::unique_ptr<GridMedium>> &volumes() const { return volumes_; }
    /// The largest |g| of the volumes' Henyey–Greenstein phase functions (0 without volumes).
    double maxAbsPhaseG() const;

private:
    std::vector<std::unique_ptr<GridMedium>> volumes_;
    MajorantGrid majorants_;
    Box3 bounds_;
    double finestVoxel_ = 1.0;
    bool hasEmission_ = false, hasScattering_ = false;
};

}  // namespace vdbp
