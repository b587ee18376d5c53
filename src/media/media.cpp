#include "media/media.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace vdbp {

Media::Media(std::vector<std::unique_ptr<GridMedium>> volumes, double majorantCellVoxels)
    : volumes_(std::move(volumes)) {
    finestVoxel_ = kInfinity;
    for (const auto &v : volumes_) {
        bounds_.extend(v->bounds());
        finestVoxel_ = std::min(finestVoxel_, v->voxelSize());
        hasEmission_ = hasEmission_ || v->hasEmission();
        hasScattering_ = hasScattering_ || v->sigmaS().maxComponent() > 0;
    }
    if (!std::isfinite(finestVoxel_)) finestVoxel_ = 1.0;
    if (bounds_.empty()) return;

    // One majorant grid for all volumes: per volume the max over each cell, then summed.
    majorants_ = MajorantGrid(bounds_, majorantCellVoxels * finestVoxel_);
    for (const auto &v : volumes_) {
        MajorantGrid mine(bounds_, majorantCellVoxels * finestVoxel_);
        const double sigmaTMax = (v->sigmaA() + v->sigmaS()).maxComponent();
        v->forEachDensityBlock([&](const Box3 &box, double maxDensity) {
            // A small relative margin keeps the bound safe under float rounding.
            mine.splatMax(box, maxDensity * sigmaTMax * (1.0 + 1e-6));
        });
        // Emission outside the density (density mask): about one tentative collision per
        // voxel, all of them null collisions, so emission is collected there.
        v->forEachMaskBlock([&](const Box3 &box) { mine.splatMax(box, 1.0 / v->voxelSize()); });
        // Minorants for residual ratio tracking: min-channel σ_t times the least density over
        // each non-empty cell (one z-slice of cells per task).
        const double sigmaTMin = (v->sigmaA() + v->sigmaS()).minComponent();
        if (sigmaTMin > 0) {
            tbb::parallel_for(0, mine.res(2), [&](int z) {
                GridMedium::Accessor acc = v->accessor();
                for (int y = 0; y < mine.res(1); ++y)
                    for (int x = 0; x < mine.res(0); ++x)
                        if (mine.cell(x, y, z) > 0)
                            mine.setMinorant(x, y, z, v->minDensityIn(mine.cellBox(x, y, z), acc) *
                                                          sigmaTMin * (1.0 - 1e-6));
            });
        }
        majorants_.add(mine);
    }
}

Media::Accessor Media::accessor() const {
    Accessor a;
    a.perVolume.reserve(volumes_.size());
    for (const auto &v : volumes_) a.perVolume.push_back(v->accessor());
    return a;
}

MediumPoint Media::sample(const Vec3 &p, Accessor &acc, bool withEmission) const {
    MediumPoint mp;
    for (size_t i = 0; i < volumes_.size(); ++i) {
        const GridMedium &v = *volumes_[i];
        if (!v.bounds().contains(p)) continue;
        const double d = v.density(p, acc.perVolume[i]);
        ++acc.counts.densityLookups;
        if (withEmission && v.hasEmission()) {
            mp.emission += v.emissionSource(p, d, acc.perVolume[i]);
            ++acc.counts.emissionLookups;
        }
        if (!(d > 0)) continue;
        const RGB ss = v.sigmaS() * d;
        mp.sigmaA += v.sigmaA() * d;
        mp.sigmaS += ss;
        mp.phase.add(v.phaseG(), ss.average());
    }
    return mp;
}

RGB Media::sigmaT(const Vec3 &p, Accessor &acc) const {
    RGB sigmaA(0.0), sigmaS(0.0);
    for (size_t i = 0; i < volumes_.size(); ++i) {
        const GridMedium &v = *volumes_[i];
        if (!v.bounds().contains(p)) continue;
        const double d = v.density(p, acc.perVolume[i]);
        ++acc.counts.densityLookups;
        if (!(d > 0)) continue;
        sigmaA += v.sigmaA() * d;
        sigmaS += v.sigmaS() * d;
    }
    return sigmaA + sigmaS;
}

double Media::maxAbsPhaseG() const {
    double g = 0;
    for (const auto &v : volumes_) g = std::max(g, std::abs(v->phaseG()));
    return g;
}

}  // namespace vdbp
