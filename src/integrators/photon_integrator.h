// vdb_photon — pass 2 of Jensen & Christensen (1998): the adaptive ray marcher.
//
// | parameter          | type   | default | meaning                                          |
// |--------------------|--------|---------|--------------------------------------------------|
// | step               | double | 0.5     | march step, in voxels of the finest volume       |
// | adaptive_threshold | double | 0.05    | change of a step's optical depth (or relative change of its emission) that halves it |
// | max_subdivisions   | int    | 3       | halvings of one step at most                     |
// | min_transmittance  | double | 1e-4    | stop marching below this camera transmittance    |
// | gather_k           | int    | 64      | photons per radiance estimate                    |
// | max_gather_radius  | double | 0       | world units, 0 = no limit                        |
//
// Along each camera ray, inside the media bounds and skipping empty majorant cells, a step of
// length Δ takes one jittered sample x of the source term
//     S(x) = σ_s(x)·L_direct(x) + L_photons(x) + σ_a(x)·Le(x)
// (direct: one shadow ray per light with ratio-tracking transmittance; photons: the k-nearest
// estimate, which already contains σ_s), and adds T·S·(1 − e^{−σ_t Δ})/σ_t, the exact integral
// of a constant source over the step. A step whose source differs from the previous one by more
// than the threshold (optical depth over the step, or the relative change of the emission it adds)
// is halved recursively. The photon estimate is re-used while the sample
// stays within a quarter of the last gather radius along the ray.
#pragma once

#include "integrators/integrator.h"

namespace vdbp {

class PhotonIntegrator : public Integrator {
public:
    using Integrator::Integrator;
    RadianceSample Li(const Ray &ray, Rng &rng, ThreadState &ts) const override;

private:
    struct March;
    void marchStep(March &m, double a, double len, int depth) const;
};

}  // namespace vdbp
