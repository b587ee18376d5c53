#include "integrators/integrator.h"

#include "integrators/path_integrator.h"
#include "integrators/photon_integrator.h"
#include "core/memory.h"
#include "media/free_flight.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace vdbp {

Integrator::Integrator(const SceneView &scene) : scene_(scene) {
    shadowCaches_.resize(scene_.lights.size());
    const RenderSettings &st = scene_.settings;
    if (st.shadowCacheInEffect() && !scene_.media.empty()) {
        // 1/16 of the memory the render may use, for all of them; a table coarser than twice
        // the spacing asked for is not made (its shadows would blur more than the setting says).
        const uint64_t limit = memoryLimitBytes();
        uint64_t budget = limit == UINT64_MAX ? uint64_t(1) << 30 : limit / 16;  // (max: unknown machine)
        const double spacing = st.shadowCacheSpacing * scene_.media.finestVoxel();
        for (size_t i = 0; i < scene_.lights.size(); ++i) {
            Vec3 travel;
            if (!scene_.lights[i]->parallelDirection(travel)) continue;
            shadowCaches_[i] = ShadowCache::build(scene_.media, travel, spacing, budget, 2.0 * spacing);
            if (shadowCaches_[i]) {
                budget -= std::min(budget, shadowCaches_[i]->bytes());
            } else {
                shadowCacheNote_ += (shadowCacheNote_.empty() ? "" : "; ") + std::string("light ") +
                                    std::to_string(i) + " has no shadow cache: it would need " +
                                    formatBytes(uint64_t(std::min(1e18, ShadowCache::bytesAt(scene_.media, travel,
                                                                                            2.0 * spacing)))) +
                                    " at twice the spacing, more than the " + formatBytes(budget) +
                                    " left of its budget (1/16 of " + memoryLimitText() + "); shadow rays";
            }
        }
    }
}

RGB Integrator::lightTransmittance(size_t l, const Vec3 &p, const Vec3 &wi, double dist, Rng &rng,
                                   Media::Accessor &acc) const {
    ++acc.counts.shadowRays;
    if (const ShadowCache *c = shadowCaches_[l].get()) {
        ++acc.counts.shadowCacheLookups;
        return c->transmittance(p, acc);
    }
    return transmittance(scene_.media, acc, {p, wi}, 0.0, dist, rng);
}

std::string Integrator::shadowCacheLine() const {
    std::ostringstream os;
    for (size_t i = 0; i < shadowCaches_.size(); ++i) {
        const ShadowCache *c = shadowCaches_[i].get();
        if (!c) continue;
        if (os.tellp() > 0) os << "; ";
        os << "shadow cache of light " << i << " (" << scene_.lights[i]->typeName() << "): " << c->nodes()
           << " nodes " << c->spacing() << " apart (" << c->spacing() / scene_.media.finestVoxel()
           << " voxels), " << formatBytes(c->bytes()) << ", " << c->lookups() << " density lookups, built in "
           << c->seconds() << " s";
    }
    if (!shadowCacheNote_.empty()) os << (os.tellp() > 0 ? "; " : "") << shadowCacheNote_;
    return os.str();
}

namespace {

/// Light::fluenceAt, 0 unless finite and positive.
double pickWeight(const Light &l, const Vec3 &p) {
    const double w = l.fluenceAt(p);
    return std::isfinite(w) && w > 0 ? w : 0.0;
}

}  // namespace

RGB Integrator::directLightOne(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                               Media::Accessor &acc, bool skipEnvironment) const {
    // The lights that take part and can reach p, their summed weight and the last of them (the
    // rounding fallback). A light is picked with probability 0.8·w/W + 0.2/n: in proportion to
    // the light it brings p unshadowed, and each of the n at least 20%/n of the time, since
    // what lies between is not known. (The weights are computed again in the second loop: a
    // few flops a light, and no allocation on this path.)
    double W = 0;
    size_t n = 0, last = 0;
    for (size_t i = 0; i < scene_.lights.size(); ++i) {
        if (skipEnvironment && scene_.lights[i]->isEnvironment()) continue;
        const double w = pickWeight(*scene_.lights[i], p);
        if (!(w > 0)) continue;
        W += w;
        ++n;
        last = i;
    }
    if (n == 0 || !std::isfinite(W)) return RGB(0.0);
    const double uniformPart = 0.2 / double(n);
    double u = rng.uniform();
    for (size_t i = 0; i <= last; ++i) {
        const Light &light = *scene_.lights[i];
        if (skipEnvironment && light.isEnvironment()) continue;
        const double w = pickWeight(light, p);
        if (!(w > 0)) continue;
        const double pick = 0.8 * w / W + uniformPart;
        if (u >= pick && i != last) {
            u -= pick;
            continue;
        }
        LiSample s;
        if (!light.sampleLi(p, dOut, phase, rng, s) || !(s.pdf > 0)) return RGB(0.0);
        const double f = s.phaseSampled ? 1.0 : phase.eval(-s.wi, dOut) / s.pdf;
        if (!(f > 0) || shadowed(p, s.wi, s.dist)) return RGB(0.0);
        const RGB Tr = lightTransmittance(i, p, s.wi, s.dist, rng, acc);
        return s.Li * Tr * (f / pick);
    }
    return RGB(0.0);
}

RGB Integrator::directLight(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                            Media::Accessor &acc, bool skipEnvironment, double phaseSampledWeight) const {
    RGB sum(0.0);
    for (size_t i = 0; i < scene_.lights.size(); ++i) {
        const Light &light = *scene_.lights[i];
        if (skipEnvironment && light.isEnvironment()) continue;
        LiSample s;
        if (!light.sampleLi(p, dOut, phase, rng, s) || !(s.pdf > 0)) continue;
        const double f = s.phaseSampled ? phaseSampledWeight : phase.eval(-s.wi, dOut) / s.pdf;
        if (!(f > 0) || shadowed(p, s.wi, s.dist)) continue;
        const RGB Tr = lightTransmittance(i, p, s.wi, s.dist, rng, acc);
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
    for (size_t i = 0; i < scene_.lights.size(); ++i) {
        LiSample s;
        if (!scene_.lights[i]->sampleLi(p, side, isotropic, rng, s) || !(s.pdf > 0)) continue;
        const double cosT = s.wi.dot(side);
        if (!(cosT > 0) || shadowed(p, s.wi, s.dist)) continue;
        const RGB Tr = lightTransmittance(i, p, s.wi, s.dist, rng, acc);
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
