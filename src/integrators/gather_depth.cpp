// vdb_photon — how deep the final gather traces before it reads the photon map
// (render.final_gather_bounces "auto"; gather_depth.h).
#include "integrators/gather_depth.h"

#include "media/media.h"
#include "photons/photon_map.h"
#include "scene/scene_desc.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

namespace vdbp {

namespace {

/// Final gather in media too dense for the map. Where a gather ball spans a few scattering
/// lengths or more, the estimate at a point near the medium's face (where the camera looks, and
/// where the first gather vertices x' fall) averages the light over the part of the ball inside
/// the medium, which lies deeper than x', where more of the light is multiply scattered: biased
/// high, the more so the sharper the face. White furnace cube (albedo 1, g 0), optical depth 100
/// (240k photons, 128 spp, 8 × 8, seed 0): mean 1.029 with the one-voxel face ramp, 1.068 with a
/// ramp 4× sharper; a finer quadrature of σ̄_s over the ball (8³, 16³ points) moves it < 0.1%.
/// The map's frozen noise there is set by the few photon paths entering through a pixel's patch
/// of the face (rms of pixel − 1: 5.4%; 5.2% at 4× the spp). So when the median σ_s·r over the
/// map's photons exceeds kDenseBallScatterings, every final-gather path goes on for
/// kDenseGatherBounces more phase-sampled vertices (direct light at each, as the glossy rule
/// above) before it reads the map, or escapes on the way (then it is exact). Every path, not
/// just those whose x' has a wide ball: reading the map only where σ_s·r is small reads it
/// preferentially in the thin face ramp, where it is biased (that rule, threshold 1: mean 1.077).
/// Measured, τ 100 as above, seeds 0–3 (mean; rms of pixel − 1; pass 2 wall s, seed 0):
///   0 vertices more: 1.029 … 1.052; 5.4 … 7.2%; 0.27
///   4:  1.001 … 1.019; 3.8 … 4.9%; 0.36      8: 0.990 … 1.012; 3.5 … 4.8%; 0.44
///   16: 0.991 … 1.013; 4.1 … 4.6%; 0.69      64 (seed 0): 0.993; 4.5% (2.6% at 512 spp, the
///   camera's noise by then); 1.1
/// τ 1000 (40k photons, 32 spp): 0 more: mean 0.998 … 1.04, rms 27 … 31%; 8: 0.996 … 1.082,
/// 18 … 24%. The threshold: the median σ_s·r is 2.03 in that τ-100 test, ~25 at τ 1000, ≤ 0.25 at
/// τ ≤ 10, 0.15 / 0.45 on the cloud sample (500k / 20k photons, k 16); on the Blender smoke
/// (k 32) 1.55 at 20k photons, 1.09 at 50k, 0.66 at 200k. There (320×240, 2 spp, against the
/// path reference) 16 vertices more took the mean from 1.036 to 0.998 (20k) and 1.019 to 0.995
/// (50k), but doubled the CPU time and raised the relMSE (6.9e-3 → 7.5e-3; 4.4e-3 → 7.3e-3):
/// relMSE × CPU time 2.3–3.3× worse at those few samples. So 1.75: on for the dense furnaces,
/// off for the benchmark scenes at the photon counts they run. render.final_gather_bounces
/// sets the count for any scene (at many samples a bias matters more than noise).
constexpr double kDenseBallScatterings = 1.75;
constexpr int kDenseGatherBounces = 8;
/// When the sky is the only light and its direct light comes by the final gather (render.
/// environment_direct "final_gather", the "auto" of sky-only scenes), a vertex
/// costs one free flight and no shadow ray, and a path that escapes brings back exactly the
/// sky's radiance, so in any medium the paths go on for this many vertices (or until absorbed):
/// the map's error then weighs in only by the share of paths still inside, ~1/√N in an albedo-1
/// medium. White furnace at τ 100 (240k photons, 128 spp, seeds 0, 1; rms of pixel − 1; pass 2
/// wall s): 8: 2.0 / 2.4%, 0.34 s; 32: 1.0 / 1.2%, 0.58 s; 64: 0.58 / 0.79%, 0.88 s; 128: 0.38 /
/// 0.54% (pixels 0.986 … 1.012), 1.3 s; 960k photons at 32 vertices: 0.83 / 0.87% (the share
/// inside, not the map's photon count, is what counts). τ 1 and 4 (1e6 photons, 256 spp): rms
/// 0.17% → 0.014% and 0.54% → 0.083% against reading the map at the first vertex, in half the
/// pass-2 time (fewer photon queries); τ 10 and 30 (200k photons): every pixel within 0.3 / 0.6%
/// where the first vertex left 0.98 … 1.03 / 0.97 … 1.06 (1e6 photons, 512 spp). Sky-only
/// variants of the cloud sample and the Blender smoke at 160×120, 200k photons, against a
/// 2048-spp path reference (one thread; relMSE, CPU s; first vertex → 128): cloud 4 spp 3.8e-4,
/// 1.75 → 1.8e-4, 1.88; 16 spp 2.0e-4, 4.4 → 6.6e-5, 6.4; 50k photons, 4 spp 6.2e-4, 1.07 →
/// 1.8e-4, 2.0; smoke (albedo 0.95) 16 spp 7.3e-4, 4.3 → 3.4e-4, 5.7, but at 4 spp 1.19e-3, 1.26 →
/// 1.26e-3, 1.89 (the map's bias, mean +0.3 … +1.6%, is what the vertices remove; where noise
/// dominates they cost more than they bring).
constexpr int kSkyOnlyGatherBounces = 128;
/// ... and more in media so dense that the balls span many scattering lengths: the share of
/// paths still inside after N vertices falls as ~1/√N (a diffusing walk from the face), the
/// map's error at their x' grows about linearly with σ_s·r (rms of pixel − 1 at 128 vertices,
/// 40k–240k photons: 0.4–0.5% at τ 100, median σ_s·r 2.0; 7–9% at τ 1000, ~25), so N grows as
/// (σ_s·r)² above kSkyOnlyScatteringsPer128, up to kSkyOnlyMaxGatherBounces. White furnace at
/// τ 1000 (40k photons, 64 spp, seed 0; rms of pixel − 1, pixels, pass 2 wall s): 128 vertices
/// 9.1%, 0.85 … 1.46 (32 spp), 0.13 s; 1024: 2.7%, 0.94 … 1.07, 0.56 s; 4096: 1.5%, 0.97 …
/// 1.05, 1.2 s (pass 1 takes ~2 s); the rule's ~12400 at 128 spp, seeds 0–3: 0.972 … 1.019, rms
/// 0.57 … 0.66%, 3.6–4.1 s. A vertex is cheap there (one free flight in a homogeneous cell), and
/// in a medium that absorbs the paths end long before the cap (final_gather_bounces' range).
constexpr double kSkyOnlyScatteringsPer128 = 2.5;
/// ... and more where the phase function is anisotropic, N / (1 − |g|)² (|g| the largest of the
/// volumes'). At x' the map's estimate weighs its photons by p(ω_i → d), whose effective sample
/// size falls steeply with |g| (the radiance cache, which would smooth it, is off above 0.5), so
/// the readings of the paths still inside are far noisier; and a backscattering walk (g < 0)
/// diffuses more slowly, so more of them are still inside. White furnace at τ 100 (240k photons,
/// 128 spp, seed 0; pixels, rms of pixel − 1, pass 2 wall s):
///   g  0.9, 128 vertices: 0.949 … 1.072, 2.0%, 1.18 (4.5% at 32 spp, 1.0% at 512: camera
///           noise from those readings); 1024: 0.9975 … 1.0011, 0.05%, 1.32; the rule's 12800:
///           0.9993 … 1.0007, 0.03%, 1.32 (the paths have all left by 4096)
///   g −0.9, 128: 0.976 … 1.055, 1.6%, 0.98; 1024: 0.78%, 2.3; 4096: 0.18%, 3.4; 12800:
///           0.9989 … 1.0007, 0.03%, 3.7
///   g  0.5, 128: 0.992 … 1.009, 0.37%, 0.93; the rule's 512: 0.9978 … 1.0058, 0.16%, 1.55
///   g −0.5, 128: 0.975 … 1.010, 0.63%, 0.87; 512: 0.9955 … 1.0029, 0.20%, 1.71
/// A forward-scattering walk leaves early, so its extra vertices cost almost nothing; a
/// backscattering one pays about √N for them, as the isotropic rule does. At τ 1000 the count is
/// at the cap for |g| above ~0.13 (tests/integrators/test_furnace.cpp has those figures).
constexpr double kSkyOnlyMinOneMinusG = 1e-3;
constexpr int kSkyOnlyMaxGatherBounces = RenderSettings::kMaxFinalGatherBounces;
constexpr size_t kDenseProbePhotons = 256;
/// Media lit by their own emission alone (no light, no sky): a vertex takes no shadow ray and
/// gathers only the emission its flight meets, and the map at a vertex holds the emission's
/// first scattering too, sharp around the flame, which its gather balls blur. So the paths go
/// on for this many vertices (more in dense media, as above) before they read it.
/// bench_matrix's fire lit by its flame (albedo 0.9, 64×64, 6 photon maps; photon over path at
/// equal relMSE, mean ratio): 0 vertices 1.6×, 1.0070 ± 0.0021; 2: 1.1×, 1.0024 ± 0.0017;
/// 8: 0.5×, 1.0001 ± 0.0010; the sky's rule (800 at g 0.6) 0.6×, 1.0005 ± 0.0004.
/// LightMatrix's fireball lit by its flame (albedo 0.9, g 0.3; Σd²/Σvar, which must stay
/// below 1.6): 0 vertices 1.75, 2: 1.16, 8: 1.15, the sky's rule (261) 1.29.
constexpr int kEmissionOnlyGatherBounces = 2;


}  // namespace

double probeBallScatterings(const PhotonMap &map, const Media &media, int k, double maxRadius) {
    if (k < 1 || map.size() <= size_t(k)) return 0;
    Media::Accessor acc = media.accessor();
    std::vector<double> v;
    map.forSpreadPhotons(kDenseProbePhotons, k, maxRadius, [&](const Vec3 &x, double r) {
        v.push_back(media.sample(x, acc, false).sigmaS.average() * r);
    });
    if (v.empty()) return 0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

int autoGatherBounces(double medianBallScatterings, bool skyOnlyByGather, bool emissionOnly, double maxAbsPhaseG) {
    if (skyOnlyByGather) {
        const double wide = std::max(1.0, medianBallScatterings / kSkyOnlyScatteringsPer128);
        const double forward = std::max(kSkyOnlyMinOneMinusG, 1.0 - std::abs(maxAbsPhaseG));
        const double n = kSkyOnlyGatherBounces * wide * wide / (forward * forward);
        return int(std::min(double(kSkyOnlyMaxGatherBounces), std::round(n)));
    }
    const int dense = medianBallScatterings > kDenseBallScatterings ? kDenseGatherBounces : 0;
    return emissionOnly ? std::max(dense, kEmissionOnlyGatherBounces) : dense;
}

std::string autoGatherBouncesRule(bool skyOnlyByGather, bool emissionOnly) {
    std::ostringstream os;
    if (skyOnlyByGather)
        os << kSkyOnlyGatherBounces << " with the sky the only light, by the final gather, times (median / "
           << kSkyOnlyScatteringsPer128 << ")² above " << kSkyOnlyScatteringsPer128 << ", over (1 - |g|)², up to "
           << kSkyOnlyMaxGatherBounces;
    else if (emissionOnly)
        os << kEmissionOnlyGatherBounces << " with the media's emission the only light, " << kDenseGatherBounces
           << " above " << kDenseBallScatterings;
    else
        os << kDenseGatherBounces << " above " << kDenseBallScatterings;
    return os.str();
}

}  // namespace vdbp
