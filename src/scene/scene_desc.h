// vdb_photon — the parsed scene file, before anything is loaded.
//
// Plain descriptions filled by scene/scene_loader.cpp from the JSON scene file (or built by the
// quick-look path for a bare .vdb): each stage's own (film/camera_desc.h, media/volume_desc.h,
// lights/light_desc.h, surfaces/surface_desc.h) and the render settings. Every field's key, default and units are documented in
// docs/scene-format.md; keep the two in step.
#pragma once

#include "core/math.h"
#include "film/camera_desc.h"
#include "lights/light_desc.h"
#include "media/volume_desc.h"
#include "surfaces/surface_desc.h"

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace vdbp {

struct RenderSettings {
    /// photon: Jensen & Christensen; path: the unbiased reference; single: single scattering
    /// only (the ray marcher's shadow rays and emission, no photon pass), the quick preview.
    enum class Integrator { Photon, Path, Single };
    Integrator integrator = Integrator::Photon;
    long long photons = 500000;  ///< photons stored in pass 1 (photons/photon_tracer.h: the budget)
    int gatherK = 32;            ///< k nearest photons in the radiance estimate
    double maxGatherRadius = 0;  ///< world units; 0 = unlimited
    bool densityNormalizedGather = true; ///< scale estimates by σ_s(x)/mean σ_s over the ball
    /// Photon integrator: how the environment light's direct light is taken.
    /// render.environment_direct: "auto", "shadow_rays" (a phase-sampled shadow ray per step
    /// and per final-gather vertex), "photons" (through the photon map, its photons stored from
    /// the first scattering), "final_gather" (by the final-gather rays that escape: the march's
    /// and the gather vertices' shadow rays leave the sky out, and a gather ray that leaves the
    /// medium brings the sky's radiance back; only with the final gather in use, else shadow
    /// rays).
    enum class EnvironmentDirect { Auto, ShadowRays, Photons, FinalGather };
    EnvironmentDirect environmentDirect = EnvironmentDirect::Auto;
    /// "auto" takes the environment through the map when another light is there (the sky is
    /// fill light) and at least this many photons are stored; measured 2-3x less relMSE x
    /// time on the sun-and-sky lit cloud and Blender smoke at 2e5-2e6 photons emitted (docs/
    /// performance.md), where an emitted photon stores 1.2-1.3: 1e5 stored is where
    /// those measurements put the rule. Otherwise "auto" is "final_gather" wherever
    /// the final gather is in use (environmentByFinalGatherOn).
    static constexpr long long kEnvironmentByPhotonsMinPhotons = 100000;
    bool environmentByPhotonsOn(bool hasOtherLight) const {
        if (environmentDirect == EnvironmentDirect::Auto)
            return hasOtherLight && photons >= kEnvironmentByPhotonsMinPhotons;
        return environmentDirect == EnvironmentDirect::Photons;
    }
    /// The sky's direct light from the final gather's escaped rays: "final_gather", or "auto"
    /// where it does not resolve to "photons", and only with the final gather in use. Measured
    /// (docs/accuracy.md): the white-furnace cube's noise per camera sample at
    /// optical depth 1 / 4 / 100, 0.080 / 0.128 / 0.41 with shadow rays, 0.033 / 0.070 / 0.057,
    /// in less time (the gather's one flight stands for both the direct and the indirect light,
    /// and in an albedo-1 medium the two add up to the sky's radiance whichever it finds); on
    /// the sun-and-sky lit Blender smoke and cloud below 1e5 photons 7–33% less relMSE at 5–30%
    /// less CPU time.
    bool environmentByFinalGatherOn(bool hasOtherLight, bool finalGatherInUse) const {
        if (!finalGatherInUse || environmentByPhotonsOn(hasOtherLight)) return false;
        return environmentDirect == EnvironmentDirect::Auto || environmentDirect == EnvironmentDirect::FinalGather;
    }
    int surfaceGatherK = 64;     ///< photons per estimate of the surface global photon map
    int causticGatherK = 32;     ///< photons per estimate of the surface caustic photon map
    int gatherPhaseOrder = -1;   ///< −1 exact HG in the gather; 0..4 band-limited (less noise)
    /// Photon integrator: photon estimates one scattering further back. nullopt ("auto"):
    /// finalGatherOn.
    std::optional<bool> finalGather;
    /// Final gather: the light at the gather ray's far end x' entirely from the photon map (which
    /// then also holds every light's first scattering) instead of a shadow ray per light plus
    /// the map's indirect part. render.final_gather_direct: "shadow_rays" (default) or "photons".
    bool finalGatherDirectByPhotons = false;
    /// Final gather: phase-sampled vertices each gather ray traces on (a shadow ray at each)
    /// before it reads the map. nullopt ("auto"): 128 when the sky is the only light and comes by
    /// the final gather (a vertex then costs one free flight), more where the balls span many
    /// scattering lengths, up to kMaxFinalGatherBounces; else 8 where the map's gather balls
    /// span a median of more than 1.75 scattering lengths (a dense medium, whose faces the balls
    /// would blur); else 2 where the media's emission is the only light; else 0
    /// (integrators/gather_depth.cpp). render.final_gather_bounces,
    /// 0..kMaxFinalGatherBounces.
    static constexpr int kMaxFinalGatherBounces = 16384;
    std::optional<int> finalGatherBounces;
    /// In emitting media "auto" takes the final gather where at least this share of the photon
    /// pass's scatterings came after a photon's first. Measured on bench_matrix's star (64×64,
    /// docs/performance.md "The final gather's rule"): the fire (albedo 0.9, share 0.78–0.82)
    /// gains from it under the sun and under its own flame, the fireball sample (albedo 0.55,
    /// 0.41) loses. Non-emitting media keep it whatever the share: at shares 0.32–0.45
    /// (albedo 0.5, optical depth 1) the plain gather is faster under the sun, point and quad
    /// lights, but its phase function band-limited to the radiance cache's order 4 reads
    /// 0.8–1.5% low under a spot, where the map's light is as anisotropic as the phase, and
    /// its sky through the map is slower under a sun and a visible sky.
    static constexpr double kFinalGatherMinMultipleShare = 0.6;
    /// render.final_gather with "auto" resolved. Never with surfaces (its rays do not follow
    /// mirrors and glass). "auto": on, except in emitting media (`mediaEmit`), where the gather's
    /// back rays take the emission along them by spectral tracking's collision estimate, noisier
    /// than the emitted photons the plain estimate reads: there it is on where `multipleShare`
    /// (the photon pass's PhotonPassStats::multipleScatteringShare; < 0 when not measured,
    /// which takes the gather) is at least kFinalGatherMinMultipleShare, where the sky is the
    /// only light and comes by the gather's escaped rays (`skyOnly`, environment_direct "auto"
    /// or "final_gather"), and with final_gather_direct "photons".
    bool finalGatherOn(double multipleShare, bool mediaEmit, bool skyOnly, bool hasSurfaces) const {
        if (hasSurfaces) return false;
        if (finalGather) return *finalGather;
        if (!mediaEmit || finalGatherDirectByPhotons) return true;
        const bool skyByGather = environmentDirect == EnvironmentDirect::Auto ||
                                 environmentDirect == EnvironmentDirect::FinalGather;
        if (skyOnly && skyByGather) return true;
        return multipleShare < 0 || multipleShare >= kFinalGatherMinMultipleShare;
    }
    /// Photon integrator: photon estimates from a lazily filled lattice (photons/radiance_cache.h).
    /// nullopt ("auto"): on where a low spherical-harmonic order suffices for the volumes' phase
    /// functions (RadianceCache::autoOrder: |g| ≤ 0.6).
    std::optional<bool> radianceCache;
    /// The cache's lattice spacing, in median gather radii; 0 ("auto"): 2 with the final gather
    /// (whose far-end estimates tolerate the blur), 1 with the plain gather.
    double radianceCacheSpacing = 0;
    int shadowRays = 1;          ///< photon integrator: shadow rays per light at each march step
    /// Photon and single integrators: directional lights' shadow rays read a table of optical
    /// depth (media/shadow_cache.h; slightly biased: −0.5% on the sun-lit Blender smoke's single
    /// scattering; false gives ratio-tracked shadow rays), its nodes this many voxels apart.
    bool shadowCache = true;
    double shadowCacheSpacing = 1.0;
    /// The shadow cache takes effect: on, and not the path tracer (which never reads it).
    bool shadowCacheInEffect() const { return shadowCache && integrator != Integrator::Path; }
    int spp = 16;                ///< camera samples per pixel
    uint64_t seed = 0;
    double step = 1.0;           ///< ray-march step, in voxels of the finest volume
    double adaptiveThreshold = 0.05; ///< relative radiance change that halves a step
    int maxSubdivisions = 3;     ///< halvings per step at most
    /// The march's defaults (render.step, render.max_subdivisions): 1 voxel and 3 halvings, and
    /// for `--integrator single`, the quick preview, 2 voxels and 1 halving (docs/performance.md,
    /// "Single against vdb_render at the single integrator's defaults": 1.40× vdb_render's time
    /// on the dense Blender smoke where the finer march takes 1.6×, its sun-and-sky image 0.995
    /// of the path tracer's at one bounce, the sun alone 0.985; the cloud 0.999).
    static constexpr double kDefaultStep = 1.0, kSingleDefaultStep = 2.0;
    static constexpr int kDefaultSubdivisions = 3, kSingleDefaultSubdivisions = 1;
    /// Whether the scene (or --set) gave render.step / render.max_subdivisions; if not, the
    /// integrator's defaults apply (applyIntegratorDefaults).
    bool stepGiven = false, subdivisionsGiven = false;
    /// Sets step and maxSubdivisions to the integrator's defaults where the scene gave none:
    /// after the integrator is known (the scene file, then --integrator).
    void applyIntegratorDefaults() {
        const bool single = integrator == Integrator::Single;
        if (!stepGiven) step = single ? kSingleDefaultStep : kDefaultStep;
        if (!subdivisionsGiven) maxSubdivisions = single ? kSingleDefaultSubdivisions : kDefaultSubdivisions;
    }
    double minTransmittance = 1e-4; ///< stop marching below this
    int maxBounces = 100000;     ///< path/photon scattering events at most (RR ends paths first)
    /// Pass 1: each volume photon stored with this probability in (0, 1], its power divided by
    /// it (thinning in dense media, photons/photon_tracer.h); nullopt ("auto"): 1 unless a pilot
    /// of the first photons stores more than 8 a photon. render.photon_store_probability.
    std::optional<double> photonStoreProbability;
    /// Pass 1: where photons start, from a Sobol sequence (true, the default) or from each
    /// photon's random stream (photons/emission_sequence.h). render.photon_sampler.
    bool photonSobol = true;
    int threads = 0;             ///< 0 = all the process may use
    std::vector<std::string> aovs;
};

/// "photon", "path", "single" (scene files, --integrator, EXR metadata).
inline const char *integratorName(RenderSettings::Integrator i) {
    switch (i) {
    case RenderSettings::Integrator::Path: return "path";
    case RenderSettings::Integrator::Single: return "single";
    default: return "photon";
    }
}
/// The inverse of integratorName(); false for any other name.
inline bool integratorFromName(const std::string &name, RenderSettings::Integrator &out) {
    for (auto i : {RenderSettings::Integrator::Photon, RenderSettings::Integrator::Path,
                   RenderSettings::Integrator::Single})
        if (name == integratorName(i)) { out = i; return true; }
    return false;
}

struct ColorDesc {
    std::string renderingSpace = "ACEScg";  ///< scene RGB values and the EXR are in this space
};

struct SceneDesc {
    std::string path;            ///< the scene file ("" for a quick look)
    ColorDesc color;
    CameraDesc camera;
    std::vector<VolumeDesc> volumes;
    std::vector<LightDesc> lights;
    std::vector<SurfaceDesc> surfaces;
    RenderSettings render;
};

}  // namespace vdbp
