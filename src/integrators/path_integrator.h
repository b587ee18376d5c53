// vdb_photon — the unbiased reference: a volumetric path tracer.
//
// | parameter   | type | default | meaning                                              |
// |-------------|------|---------|------------------------------------------------------|
// | spp         | int  | 16      | camera paths per pixel                               |
// | max_bounces | int  | 100000  | scattering events per path at most (RR ends most)     |
//
// Spectral (delta) tracking on the shared majorant walk; emission σ_a·Le/σ̄ is collected at
// every tentative collision (pbrt-v4); next-event estimation at every scattering vertex with
// ratio-tracking transmittance; new directions by HG sampling; Russian roulette on the
// throughput after three bounces. Lights are reached only by next-event estimation (and by
// camera rays directly), so no light is counted twice.
#pragma once

#include "integrators/integrator.h"

namespace vdbp {

class PathIntegrator : public Integrator {
public:
    using Integrator::Integrator;
    RadianceSample Li(const Ray &ray, Rng &rng, ThreadState &ts) const override;
};

}  // namespace vdbp
