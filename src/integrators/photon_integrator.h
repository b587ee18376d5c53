// vdb_photon — pass 2 of Jensen & Christensen (1998): the adaptive ray marcher.
//
// | parameter          | type   | default | meaning                                          |
// |--------------------|--------|---------|--------------------------------------------------|
// | step               | double | 1.0     | march step, in voxels of the finest volume       |
// | adaptive_threshold | double | 0.05    | change of a step's optical depth (or relative change of its emission) that halves it |
// | max_subdivisions   | int    | 3       | halvings of one step at most                     |
// | min_transmittance  | double | 1e-4    | stop marching below this camera transmittance    |
// | gather_k           | int    | 32      | photons per radiance estimate                    |
// | max_gather_radius  | double | 0       | world units, 0 = no limit                        |
// | density_normalized_gather | bool | true | estimate × σ_s(x) / mean σ_s over the gather ball |
// | gather_phase_order | int    | -1      | −1 exact HG in the gather; 0..4 band-limited (and the radiance cache's order) |
// | final_gather       | bool / "auto" | "auto" | photon estimates one scattering back; auto: on, except in emitting media where < 60% of the photon pass's scatterings came after a photon's first (unless the sky is the only light, by the gather); never with surfaces |
// | environment_direct | string | auto       | "photons": the sky through the photon map; "final_gather": by the gather rays that escape; "shadow_rays"; "auto": photons with another light and >= 1e5 photons, else final_gather (with the final gather), else shadow rays |
// | shadow_rays        | int    | 1       | shadow rays per light at each step               |
// | radiance_cache     | bool / "auto" | "auto" | photon estimates from a lattice (photons/radiance_cache.h); auto: at the lowest order whose first band left out weighs ≤ 0.08 (|g| ≤ 0.6) |
// | radiance_cache_spacing | double | 0    | its spacing in median gather radii; 0: 2 final gather, 1 plain |
// | final_gather_direct | string | shadow_rays | or "photons": the far end's light all from the map |
// | final_gather_bounces | int / "auto" | "auto" | vertices traced on before the map is read, 0..16384; auto: 128 with the sky the only light (by the gather), more (up to 16384) where the balls span > 2.5 scattering lengths or the phase is anisotropic (÷ (1 − |g|)²), else 8 in dense media, else 2 with the emission the only light, else 0 |
//
// Along each camera ray, inside the media bounds and skipping empty majorant cells, a step of
// length Δ gets its optical depth from two antithetic samples of σ_t (at a + uΔ and a + (1−u)Δ:
// unbiased, and exact where σ_t is linear across the step, so a density edge adds little noise to
// the camera transmittance behind it); the first, x, is also the step's sample of the source term
//     S(x) = σ_s(x)·L_direct(x) + L_photons(x) + σ_a(x)·Le(x)
// (direct: shadow_rays shadow rays per light with residual ratio tracking; photons: the k-nearest
// estimate, which already contains σ_s), and adds T·S·(1 − e^{−σ_t Δ})/σ_t, the exact integral
// of a constant source over the step (σ_t: the mean of the two samples). The scattered terms are
// taken per unit of extinction, ω·L, times that σ_t (ω from both samples), so that what a step
// scatters is exactly what its transmittance removes. The photon term is smooth at the scale of its gather
// radius r, so it is sampled on its own strata along the ray: about r/2 long (between 1/4 and
// 16 steps, and at most 0.1 optical depth), one gather at a uniform point of each, weighted by the
// exact ∫T over the stratum (no noise from where in the stratum the gather fell).
// Final gather (default): a gather does not read the photon map at x but follows one ray back
// from x, in a direction drawn from the phase function there (so p needs no weight), by spectral
// tracking to where that light last scattered, x', collecting emission on the way; at x' it
// takes the direct light (one shadow ray) and the photon estimate towards x. Light that
// scattered once is then exact, and the photon map's errors are spread over the x' of many
// rays instead of being shared by all rays through one gather ball. It matters most for
// anisotropic media, where the plain estimate weighs its k photons by p(ω_i → ω) and only ~2%
// of them count at g = 0.9: an albedo-1 cube at depth 1, g = 0.9, 4e6 photons, 64 spp: every
// pixel 0.953 … 1.041 plain, 0.983 … 1.018 final-gathered; on the g = 0.3 convergence scene
// (tests/integrators/test_convergence.cpp) relMSE against the path reference 0.0043 → 0.0007 at
// 1e4 photons. It costs one spectral-tracking flight per gather; its camera-sample noise is
// higher (isotropic cube at depth 4: 0.971 … 1.025 against 0.986 … 1.011 plain at 128 spp).
// `final_gather: false` is Jensen & Christensen's direct estimate. "auto" is the final gather
// except where the media emit and most of the light scatters only once: the gather's back ray
// gathers the emission along it by spectral tracking's collision estimate, far noisier than
// the emitted photons the plain estimate reads, and pays only where the map carries most of the
// light. The photon pass counts each photon's first scattering and those after it; in emitting
// media the gather is on from 60% after the first (the fire, albedo 0.9: 78–82%), off below
// (the fireball sample, albedo 0.55: 41%) (RenderSettings::finalGatherOn; docs/performance.md,
// "The final gather's rule").
// The gather path goes on past x' (direct light at each vertex) in strongly anisotropic media
// (kGlossyMemory) and, for 8 vertices, in media too dense for the map's balls: when the median
// gather ball spans more than 1.75 scattering lengths, where a ball at the face reads the
// brighter inside (kDenseGatherBounces; `-v` prints the median; final_gather_bounces sets it).
// Shadow rays and gathers are Russian-rouletted by the share w = T·(1 − e^{−σ_t Δ}) of the ray's
// radiance a step can add: taken with probability min(1, w/0.01), weighted by 1/p. Unbiased;
// since Σw ≤ 1 a ray makes about 100 such evaluations at most however fine the steps (measured
// on the cloud sample at 0.02: 2.5× faster, relMSE against the path reference 0.00157 → 0.00163).
// Density-normalised gather (default on): the kernel estimate blurs σ_s·L over the gather ball,
// which brightens thin smoke next to dense smoke; multiplying by σ_s(x)/σ̄_s (σ̄_s: mean over 32
// points spread through the ball) turns it into σ_s(x)·(σ_s-weighted mean of L), exact for uniform L
// whatever the density gradient, and the photons are weighted by the ball's local-linear kernel,
// which removes the first-order error where L changes across the ball (a medium's face, where
// the ball's part inside lies deeper than x: photons/ball_kernel.h). The ratio is capped at 8;
// with σ̄_s = 0 the estimate is kept. A step is halved recursively where σ_t changes (between its
// two samples, or from the previous step) by more than the threshold in optical depth, or the
// emission it adds differs from the previous step's by more than that fraction.
//
// Surfaces (src/surfaces/): each camera-ray segment is marched up to the nearest surface (or
// light). Occluders end the ray; a diffuse surface adds its direct light (shadow rays blocked
// by surfaces, attenuated by the media's transmittance) and ρ/π times the flux of the surface
// caustic map (caustic_gather_k) and global map (surface_gather_k), seen through the
// transmittance of the segment in front of it; mirrors and glass continue the ray (up to 16
// bounces), the light behind them included. Volume caustics (L S+ V) come from the volume map.
#pragma once

#include "integrators/integrator.h"
#include "photons/radiance_cache.h"

#include <memory>

namespace vdbp {

class PhotonIntegrator : public Integrator {
public:
    /// Builds the radiance cache's lattice (not its values) when the scene has photons and
    /// render.radiance_cache resolves to on.
    explicit PhotonIntegrator(const SceneView &scene);
    RadianceSample Li(const Ray &ray, Rng &rng, ThreadState &ts) const override;
    /// The radiance cache's spacing and fill.
    std::string statsLine() const override;
    /// The radiance cache in use, or null.
    const RadianceCache *radianceCache() const { return cache_.get(); }
    /// render.radiance_cache resolved against the media: the spherical-harmonic order of its
    /// lattice, or −1 for no cache. "auto": RadianceCache::autoOrder of the volumes' largest |g|
    /// (the lowest order whose first band left out weighs ≤ 0.08; none above |g| 0.6); on by
    /// setting, RadianceCache::kMaxOrder where auto has none; gather_phase_order sets the order.
    static int radianceCacheOrder(const RenderSettings &st, const Media &media);
    /// Final gather: phase-sampled vertices traced on before the map is read, as resolved for
    /// this scene: render.final_gather_bounces, or for "auto" 128 where the sky is the only
    /// light and comes by the final gather (up to 16384 where the balls span many scattering
    /// lengths, integrators/gather_depth.h), else 8 where the map's gather balls are wide, else 0.
    int finalGatherBounces() const { return gatherBounces_; }
    /// The median over the map's photons of σ_s·r (r their gather radius): how many scattering
    /// lengths a gather ball spans. 0 when not measured (no map, or no final gather).
    double medianBallScatterings() const { return medianBallScatterings_; }
    /// The sky's direct light from the final gather's escaped rays, the march and the gather
    /// vertices taking no shadow ray towards it: environment_direct "photons" or "final_gather"
    /// as resolved (RenderSettings::environmentByFinalGatherOn).
    bool environmentByGather() const { return envByGather_; }
    /// environment_direct as resolved for this scene: "photons", "final_gather" or "shadow_rays".
    const char *environmentDirectName() const;
    /// render.final_gather as resolved for this scene (RenderSettings::finalGatherOn, "auto" by
    /// the photon map's multipleScatteringShare()).
    bool useFinalGather() const { return finalGather_; }

private:
    /// Mirror and glass bounces a camera ray follows at most.
    static constexpr int kMaxSpecularBounces = 16;
    struct March;
    /// Marches m.ray over [0, tEnd] through the non-empty majorant cells.
    void march(March &m, double tEnd) const;
    /// Li when the scene has surfaces: one march per segment between surfaces.
    RadianceSample liWithSurfaces(const Ray &ray, Rng &rng, ThreadState &ts) const;
    /// Light the surface photon maps put on the diffuse surface at `hit`, seen along dIn.
    RGB surfacePhotons(const SurfaceHit &hit, const Vec3 &dIn, ThreadState &ts) const;
    void marchStep(March &m, double a, double len, int depth) const;
    /// Photon estimates at the gather strata that fall inside the step [a, a+len).
    void gatherInStep(March &m, double a, double len, const RGB &tStart, const RGB &sigmaT) const;
    double gatherSpacing(const March &m, const RGB &sigmaT) const;
    /// One photon estimate at a point of the stratum [a, a + h) where the medium scatters
    /// (Russian-rouletted by the stratum's weight): ω·L_in, or σ_s·L_in without density
    /// normalisation.
    RGB gatherAt(March &m, double a, double h, double weight, double sigma) const;
    /// render.final_gather: ∫p(dIn → dOut)·L_in(x, dIn) dIn from one phase-sampled ray back to the
    /// next scattering x', where the direct light and the photon estimate are taken.
    RGB finalGather(March &m, const Vec3 &x, const PhaseMix &phase) const;
    /// Environment light left to the photon map (no shadow rays towards it): render.
    /// environment_direct resolved, and a photon map to leave it to.
    bool environmentByPhotons() const { return envByPhotons_; }
    /// The photon estimate at x towards dOut (σ_s·∫p·L_in; × the density ratio when
    /// density-normalised): from the radiance cache where it covers x, else the k-NN estimate.
    /// Writes the gather radius to r (0: no estimate). diffusive: at the end of a long gather
    /// path, where the k-NN estimate weighs its photons by the band-limited phase function
    /// (kDiffusiveVertices in photon_gather.cpp).
    RGB photonEstimate(const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase, const RGB &sigmaS,
                       ThreadState &ts, double &r, bool diffusive = false) const;

    std::unique_ptr<RadianceCache> cache_;
    bool envByPhotons_ = false;
    bool envByGather_ = false;  ///< environmentByGather()
    bool finalGather_ = false;  ///< useFinalGather()
    bool hasSky_ = false;       ///< an environment light is among the lights
    double multipleShare_ = -1; ///< the map's multiple-scattering share (−1: no map, or not measured)
    /// Phase-sampled vertices the final gather traces on before it reads the map in a medium
    /// too dense for the map's gather balls (kDenseGatherBounces in the .cpp), or as set; else 0.
    /// autoGatherBounces: that count for "auto"; skyOnlyByGather: no light but the sky, which
    /// comes by the gather's escaped rays: a vertex then costs only a flight, and "auto" is 128
    /// or more; emissionOnly: no light at all, the media's emission lighting them (2 vertices,
    /// or 8 in dense media: kEmissionOnlyGatherBounces in gather_depth.cpp).
    int autoGatherBounces() const;
    bool skyOnlyByGather() const;
    bool emissionOnly() const;
    int gatherBounces_ = 0;
    double medianBallScatterings_ = 0;  ///< median σ_s·r at the map's photons (0: not measured)
};

}  // namespace vdbp
