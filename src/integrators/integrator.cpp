#include "integrators/integrator.h"

#include "integrators/path_integrator.h"
#include "integrators/photon_integrator.h"
#include "media/free_flight.h"

#include <algorithm>

namespace vdbp {

Integrator::Integrator(const SceneView &scene) : scene_(scene) {
    double total = 0;
    for (const auto &l : scene_.lights) total += std::max(0.0, l->power().average());
    const double n = double(scene_.lights.size());
    for (const auto &l : scene_.lights)
        lightPick_.push_back(total > 0 ? 0.8 * std::max(0.0, l->power().average()) / total + 0.2 / n : 1.0 / n);
}

RGB Integrator::directLightOne(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                               Media::Accessor &acc, bool skipEnvironment) const {
    // The probabilities of the lights that take part, renormalised.
    double total = 0;
    for (size_t i = 0; i < scene_.lights.size(); ++i)
        if (!(skipEnvironment && scene_.lights[i]->isEnvironment())) total += lightPick_[i];
    if (!(total > 0)) return RGB(0.0);
    double u = rng.uniform() * total;
    for (size_t i = 0; i < scene_.lights.size(); ++i) {
        const Light &light = *scene_.lights[i];
        if (skipEnvironment && light.isEnvironment()) continue;
        if (u >= lightPick_[i] && i + 1 < scene_.lights.size()) {
            u -= lightPick_[i];
            continue;
        }
        const double pick = lightPick_[i] / total;
        LiSample s;
        if (!light.sampleLi(p, dOut, phase, rng, s) || !(s.pdf > 0)) return RGB(0.0);
        const double f = s.phaseSampled ? 1.0 : phase.eval(-s.wi, dOut) / s.pdf;
        if (!(f > 0) || shadowed(p, s.wi, s.dist)) return RGB(0.0);
        ++acc.counts.shadowRays;
        const RGB Tr = transmittance(scene_.media, acc, {p, s.wi}, 0.0, s.dist, rng);
        return s.Li * Tr * (f / pick);
    }
    return RGB(0.0);
}

RGB Integrator::directLight(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                            Media::Accessor &acc, bool skipEnvironment, double phaseSampledWeight) const {
    RGB sum(0.0);
    for (const auto &light : scene_.lights) {
        if (skipEnvironment && light->isEnvironment()) continue;
        LiSample s;
        if (!light->sampleLi(p, dOut, phase, rng, s) || !(s.pdf > 0)) continue;
        const double f = s.phaseSampled ? phaseSampledWeight : phase.eval(-s.wi, dOut) / s.pdf;
        if (!(f > 0) || shadowed(p, s.wi, s.dist)) continue;
        ++acc.counts.shadowRays;
        const RGB Tr = transmittance(scene_.media, acc, {p, s.wi}, 0.0, s.dist, rng);
        sum += s.Li * Tr * f;
    }
    return sum;
}

double Integrator::backgroundHit(const Ray &ray, RGB &L, bool afterSpecular) const {
    double tNear = kInfinity;
    L = RGB(0.0);
    for (const auto &light : scene_.lights) {
        double t;
        RGB Le;
        if (afterSpecular ? light->intersectSpecular(ray, tNear, t, Le)
                          : light->intersect(ray, tNear, t, Le)) {
            tNear = t;
            L = Le;
        }
    }
    if (tNear == kInfinity)
        for (const auto &light : scene_.lights)
            L += afterSpecular ? light->escapedSpecular(ray.dir) : light->escapedRadiance(ray.dir);
    return tNear;
}

RGB Integrator::surfaceDirect(const SurfaceHit &hit, const Vec3 &dIn, Rng &rng,
                              Media::Accessor &acc) const {
    const Vec3 side = dIn.dot(hit.n) < 0 ? hit.n : -hit.n;  // the face the ray arrived at
    const Vec3 p = spawnRay(hit, side).org;
    const PhaseMix isotropic;  // lights that sample a phase function sample the sphere
    RGB sum(0.0);
    for (const auto &light : scene_.lights) {
        LiSample s;
        if (!light->sampleLi(p, side, isotropic, rng, s) || !(s.pdf > 0)) continue;
        const double cosT = s.wi.dot(side);
        if (!(cosT > 0) || shadowed(p, s.wi, s.dist)) continue;
        const RGB Tr = transmittance(scene_.media, acc, {p, s.wi}, 0.0, s.dist, rng);
        sum += s.Li * Tr * (cosT * kInvPi / s.pdf);
    }
    return sum * hit.material->albedo();
}

std::unique_ptr<Integrator> createIntegrator(const SceneView &scene) {
    if (scene.settings.integrator == RenderSettings::Integrator::Path)
        return std::make_unique<PathIntegrator>(scene);
    // Photon, and single scattering: the same ray marcher, without a photon map for the latter
    // (Scene::runsPhotonPass is false for it), so it adds direct light and emission only.
    return std::make_unique<PhotonIntegrator>(scene);
}

}  // namespace vdbp
