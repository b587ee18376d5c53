#include "integrators/integrator.h"

#include "integrators/path_integrator.h"
#include "integrators/photon_integrator.h"
#include "media/free_flight.h"

namespace vdbp {

RGB Integrator::directLight(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                            Media::Accessor &acc, bool skipEnvironment) const {
    RGB sum(0.0);
    for (const auto &light : scene_.lights) {
        if (skipEnvironment && light->isEnvironment()) continue;
        LiSample s;
        if (!light->sampleLi(p, dOut, phase, rng, s) || !(s.pdf > 0)) continue;
        const double f = s.phaseSampled ? 1.0 : phase.eval(-s.wi, dOut) / s.pdf;
        if (!(f > 0)) continue;
        ++acc.counts.shadowRays;
        const RGB Tr = transmittance(scene_.media, acc, {p, s.wi}, 0.0, s.dist, rng);
        sum += s.Li * Tr * f;
    }
    return sum;
}

double Integrator::backgroundHit(const Ray &ray, RGB &L) const {
    double tNear = kInfinity;
    L = RGB(0.0);
    for (const auto &light : scene_.lights) {
        double t;
        RGB Le;
        if (light->intersect(ray, tNear, t, Le)) { tNear = t; L = Le; }
    }
    if (tNear == kInfinity)
        for (const auto &light : scene_.lights) L += light->escapedRadiance(ray.dir);
    return tNear;
}

std::unique_ptr<Integrator> createIntegrator(const SceneView &scene) {
    if (scene.settings.integrator == RenderSettings::Integrator::Path)
        return std::make_unique<PathIntegrator>(scene);
    // Photon, and single scattering: the same ray marcher, without a photon map for the latter
    // (Scene::runsPhotonPass is false for it), so it adds direct light and emission only.
    return std::make_unique<PhotonIntegrator>(scene);
}

}  // namespace vdbp
