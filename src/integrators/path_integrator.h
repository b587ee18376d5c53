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
// throughput after three bounces. Lights are reached by next-event estimation (and by camera
// rays directly), with one exception: the environment, which next-event estimation samples
// through the phase function — the same density the path continues with — is shared between
// the two by multiple importance sampling (power heuristic; equal pdfs give weights ½ and ½):
// half the shadow ray's estimate, and half the environment a scattered ray reaches when it
// escapes. In a dense medium the escaping path is the better estimator (in a white furnace it
// alone would have no variance), in a thin one the ratio-tracked shadow ray; the mix halves the
// spread of the worse. No light is counted twice.
//
// Surfaces (src/surfaces/): a free flight ends at the nearest surface. Occluders end the path;
// diffuse surfaces take next-event estimation (shadow rays blocked by every surface, glass
// included) and a cosine-sampled bounce; mirrors and glass turn the path (radiance scaled by
// (η_i/η_t)² through a refraction). Since no shadow ray passes a specular surface, a ray that
// left one adds the light (or environment) it reaches, whatever the light's `visible`: that is
// how the path tracer sees caustics (a small area light focused by glass), without counting
// any light twice.
#pragma once

#include "integrators/integrator.h"

namespace vdbp {

class PathIntegrator : public Integrator {
public:
    using Integrator::Integrator;
    RadianceSample Li(const Ray &ray, Rng &rng, ThreadState &ts) const override;
};

}  // namespace vdbp
