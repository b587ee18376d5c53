// vdb_photon — the integrator interface shared by the photon ray marcher and the path tracer.
#pragma once

#include "lights/light.h"
#include "media/media.h"
#include "media/shadow_cache.h"
#include "photons/photon_map.h"
#include "photons/surface_photon_map.h"
#include "scene/scene_desc.h"
#include "surfaces/surface_scene.h"

#include <memory>
#include <string>
#include <vector>

namespace vdbp {

/// @brief What an integrator reads: the prepared scene (all const, shared by threads).
struct SceneView {
    const Media &media;
    const std::vector<std::unique_ptr<Light>> &lights;
    const PhotonMap *photons;      ///< null for the path tracer or when pass 1 was skipped
    const RenderSettings &settings;
    const SurfaceScene *surfaces = nullptr;         ///< null: no surfaces
    const SurfacePhotonMap *causticPhotons = nullptr; ///< surface caustic map (photon pass)
    const SurfacePhotonMap *globalPhotons = nullptr;  ///< surface global map (photon pass)
};

/// @brief One camera sample, split into the parts the AOVs report.
/// L = direct + indirect + emission + background, background = (background radiance)·transmittance.
struct RadianceSample {
    RGB L, direct, indirect, emission, background;
    RGB transmittance;     ///< of the camera ray through the media (0 if it ended inside)
    double alpha = 0;      ///< 1 − transmittance of the camera ray
    double depth = kInfinity; ///< distance to the first significant density (see significant())
};

/// @brief Per-thread state: lookup accessors and query scratch (made once per tile).
struct ThreadState {
    Media::Accessor acc;
    PhotonMap::Scratch scratch;
    PhotonMap::Scratch causticScratch{1}, globalScratch{1};  ///< surface photon maps
};

class Integrator {
public:
    explicit Integrator(const SceneView &scene);
    virtual ~Integrator() = default;
    virtual RadianceSample Li(const Ray &ray, Rng &rng, ThreadState &ts) const = 0;
    /// What the integrator built for itself and how it was used, for `-v` ("" when nothing).
    virtual std::string statsLine() const { return shadowCacheLine(); }
    ThreadState makeThreadState() const {
        return {scene_.media.accessor(), PhotonMap::Scratch(scene_.settings.gatherK),
                PhotonMap::Scratch(scene_.settings.causticGatherK),
                PhotonMap::Scratch(scene_.settings.surfaceGatherK)};
    }

protected:
    /// Single-sample direct light at p from every light, with ratio-tracking transmittance:
    /// Σ_l w_l p(−wi → dOut) Li Tr / pdf, where w_l = `phaseSampledWeight` for lights sampled
    /// through the phase function (the environment; the path tracer's MIS weight, see
    /// path_integrator.h) and 1 for the others.
    RGB directLight(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                    Media::Accessor &acc, bool skipEnvironment = false,
                    double phaseSampledWeight = 1.0) const;
    /// directLight from one light chosen at random, divided by its probability: one shadow ray
    /// instead of one per light. The pick follows the light each brings p unshadowed
    /// (Light::fluenceAt; every light that can reach p at least 20%/n of the time), so a lamp
    /// near p is sampled more than a brighter one far away, and a spot whose cone misses p never.
    RGB directLightOne(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                       Media::Accessor &acc, bool skipEnvironment = false) const;
    /// Where a camera ray ends: the nearest visible light surface before tMax (its radiance in
    /// L, its distance returned), or kInfinity with L = environment radiance. `afterSpecular`:
    /// the ray left a mirror or glass, and sees every light (Light::intersectSpecular).
    double backgroundHit(const Ray &ray, RGB &L, bool afterSpecular = false) const;
    /// Direct light reflected by the diffuse surface at `hit` towards a ray that arrived along
    /// `dIn`: Σ_l (ρ/π)·cosθ·Li·Tr / pdf, one sample per light, shadow rays blocked by surfaces.
    RGB surfaceDirect(const SurfaceHit &hit, const Vec3 &dIn, Rng &rng, Media::Accessor &acc) const;
    /// Whether a surface blocks the shadow ray from p along wi over dist.
    bool shadowed(const Vec3 &p, const Vec3 &wi, double dist) const {
        return scene_.surfaces && scene_.surfaces->occluded({p, wi}, dist);
    }
    /// The depth AOV's "significant density": extinction above 1e-3 per voxel of the finest
    /// volume (optical depth 0.001 over one voxel).
    bool significant(const MediumPoint &mp) const {
        return mp.sigmaT().maxComponent() * scene_.media.finestVoxel() > 1e-3;
    }

    /// Transmittance from p towards light `l` (sample `wi`, `dist` away) through the media: its
    /// shadow cache when it has one, else residual ratio tracking. Counts the shadow ray.
    RGB lightTransmittance(size_t l, const Vec3 &p, const Vec3 &wi, double dist, Rng &rng,
                           Media::Accessor &acc) const;
    /// The `-v` line on the shadow caches ("" without any).
    std::string shadowCacheLine() const;

    SceneView scene_;  ///< by value: it only holds references, and callers may pass a temporary
    /// Per light: its shadow cache (render.shadow_cache, directional lights, not the path
    /// tracer), or null.
    std::vector<std::unique_ptr<const ShadowCache>> shadowCaches_;
    std::string shadowCacheNote_;  ///< why a directional light has none ("" when all have one)
};

std::unique_ptr<Integrator> createIntegrator(const SceneView &scene);

}  // namespace vdbp
