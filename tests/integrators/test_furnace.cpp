// White furnace: a non-absorbing medium (albedo 1) inside a visible environment of radiance 1
// must look exactly like the environment, L = 1 everywhere, whatever its density or phase
// function: every path eventually leaves and sees radiance 1. Checked for both integrators at
// optical depths 1 and 4 across the box, isotropic and strongly forward scattering.
//
// Tolerances: path tracer, image mean within 1% (tests/integrators/
// test_path_furnace.cpp sweeps g and optical depths 1e-3 … 1e3). Photon integrator, every pixel
// within the case's bound: 2%, for every case. Each case names its gather: final
// gather (the default, photon_integrator.h) or the plain estimate.
//
// Photon counts in the measurements below are photons emitted, as they were measured; the tests
// ask for the photons those stored (render.photons counts stored photons: photon_tracer.h).
//
// Measured (Release, seed 0, 8×8 photon image, 4e6 photons, k = 64, 16 shadow rays per step):
//   photon g=0    tau=0.01 final  64 spp: mean 1.000, min 0.997, max 1.003
//   photon g=0    tau=1    final 128 spp: mean 1.000, min 0.986, max 1.015
//   photon g=0    tau=4    plain 128 spp: mean 0.999, min 0.986, max 1.011
//                          (final, 128 spp: 0.971 … 1.025; 256 spp: 0.985 … 1.015)
//   photon g=-0.9 tau=1    final 128 spp: 0.989 … 1.010   (plain 64 spp: 0.966 … 1.028)
//   photon g=0.9  tau=1    final 128 spp: 0.988 … 1.015   (plain 64 spp: 0.953 … 1.041)
//   photon g=0.9  tau=4    final 128 spp: 0.955 … 1.042 (main 5534764; 0.956 … 1.033 before);
//                          256 spp: 0.966 … 1.032
// Every case renders its 8 × 8 image as 32 × 32 at spp / 16, binned 4 × 4
// (binPixels: the same samples per pixel, jittered per sub-pixel, and 4 render tiles instead of
// one, so pass 2 runs on 2 threads), and g = 0.9 at depth 4 takes 4 shadow rays a step instead of
// 16 (pass 2 6.6 → 4.7 CPU s; 16 rays: 0.987 … 1.024, 4 rays: 0.982 … 1.021, 1 ray: 0.980 …
// 1.019 — the direct light is a small part of its noise). Binned (main 82a26bf, seed 0):
//   g=0 tau=0.01 0.998 … 1.003; g=0 tau=1 0.989 … 1.010; g=0 tau=4 plain 0.985 … 1.013;
//   g=-0.9 tau=1 0.988 … 1.006; g=0.9 tau=1 0.985 … 1.012; g=0.9 tau=4 (4 rays) 0.982 … 1.021
// With the final gather continued through vertices while Π|ḡ| > 0.5 (kGlossyMemory), the
// g = ±0.9 cases at 1e6 photons and 512 spp (about the time the 4e6 / 128 spp runs took):
//   photon g=-0.9 tau=1    0.990 … 1.007;  g=0.9 tau=1: 0.991 … 1.009 (per-pixel sd 0.4%)
//   photon g=0.9  tau=4    0.982 … 1.019 (another camera seed 0.972 … 1.018; sd 0.92%, no
//                          photon-map part left): held to 4% before the Sobol photons
//                          (plain 64 spp: 0.923 … 1.107)
// With photons from the Sobol sequence, g = 0.9 at depth 4, seeds 0–5 at 512 spp:
// 0.978 … 1.025 (independent photon streams: 0.978 … 1.021) — camera noise at the extremes of
// 64 pixels; at 2048 spp, seeds 0–3: 0.990 … 1.010, 0.993 … 1.013, 0.990 … 1.010, 0.983 …
// 1.012 (7–10 s each). So the case now runs at 2048 spp and is held to 2%.
// With the sky by the final gather's escaped rays (environment_direct "auto" →
// "final_gather" here; the march and the gather vertices take no shadow ray towards the sky, a
// gather ray that leaves the cube brings it back, so direct and multiply scattered light add up
// to 1 whichever the ray finds). Seed 0: g 0 τ 0.01 0.998 … 1.003; τ 1 0.993 … 1.007 (was
// 0.987 … 1.013); g −0.9 / 0.9 at τ 1 0.9994 … 1.0006 / 0.9997 … 1.0002; g 0.9 at τ 4, 512 spp,
// seeds 0–3: 0.990 … 1.007 (it ran at 2048 spp for 0.983 … 1.013 with shadow rays), so 512.
// With that, the gather paths trace 128 vertices before they read the map (kSkyOnlyGatherBounces,
// a vertex being one free flight): τ 1 and 4 (1e6 photons, 256 spp, seed 0) rms of pixel − 1
// 0.17% → 0.014% and 0.54% → 0.083%. τ 10 and 30 (the gap between these and the dense cases,
// where the map read at the first vertex left 0.981 … 1.031 at τ 10 and 0.967 … 1.059 at τ 30,
// 1e6 photons, 512 spp): 200k photons, 256 spp, seeds 0–3, τ 10 0.9977 … 1.0025, τ 30 0.9966 …
// 1.0063. (The seed-0 figures above for τ ≤ 4 were taken before the 128 vertices.)
// The rest of the g × τ grid (g −0.9, 0, 0.9 from τ 0.001), seed 0,
// with the sky-only count over (1 − |g|)² (12800 at g ±0.9): τ 0.001 (200k photons, 64 spp; no
// photon scatters twice, so the map is empty and the sky comes by shadow rays) 0.9991 …
// 1.0009 for every g; τ 0.01 g ±0.9 0.9980 … 1.0025 (a gather ray that escapes brings exactly
// 1 whatever its direction, so g changes nothing here); g −0.9 at τ 4 (1e6 photons, 512 spp)
// 0.9984 … 1.0015; 200k photons, 256 spp: g −0.9 τ 10 0.9973 … 1.0015, τ 30 0.9992 … 1.0009;
// g 0.9 τ 10 0.9977 … 1.0014, τ 30 0.9991 … 1.0013. The dense end (τ 100, 1000) is below,
// FurnaceDense.* and Dense/FurnaceDenseAnisotropic.*.
// What made g = 0 fit (it was 0.965 … 1.068 at depth 4 with 1e6 photons): per camera sample the
// noise was mostly (1) the camera transmittance behind the cube's one-voxel density ramp, from a
// single jittered σ_t sample per step — now two antithetic samples, unbiased and exact for a
// linear ramp (indirect noise per sample 0.062 → 0.021) — and (2) one phase-sampled shadow ray
// to the sky per step (direct noise per sample 0.10 → 0.025 with 16 rays, at no measurable cost:
// the photon gathers are ~70% of the time). Taking the scattered source per unit of extinction
// keeps the estimate energy-conserving however the step's optical depth is estimated.
// What made g = ±0.9 fit at depth 1: the plain estimate weighs its k photons by p(ω_i → ω),
// whose effective sample size is ~2% of k for nearly isotropic incident light, and all rays
// through a gather ball share its error (pixel-to-pixel spread ±7% at 1e6 photons while the
// noise per camera sample was 0.3%). The final gather samples the direction from p and reads the
// map one scattering further back, spreading that error over many points.
// What is left at depth 4, g = 0.9 is noise, not a bias: measured per pixel with the photon seed
// and the camera seed varied apart (2 × 2 seeds; "map" = the part that changes with the photon
// seed only, "camera" = with the camera seed only):
//   1e6 photons,  64 spp: camera 1.9%, map 2.6%;  4e6 photons, 128 spp: camera 1.4%, map 1.0–1.1%
//   k = 16 / 64 / 256 (1e6, 64 spp): map 2.2 / 2.6 / 2.4%, camera 3.6 / 1.9 / 1.5%
// so the map part falls as 1/√photons and not with k (a pixel averages its gathers' x' over a
// region much larger than a gather ball: what counts is the photons in the region, not per
// ball), and the camera part as 1/√spp. Both are large because at x' the estimate weighs its
// photons by p(ω_i → d), whose effective sample size k·E[p]²/E[p²] is 2% of k at g = 0.9 (1.3
// photons of 64): the band-limited gather (gather_phase_order 1) cuts them to map 0.8%, camera
// 1.1%, but is biased (mean 0.988). The mean of the 4 images is 1.005 (4e6) / 1.006 (1e6).
// Per-pixel sd 1.75% at the test's settings puts the extremes of 64 pixels at ±4%; 2% with
// margin needs an sd of ~0.6%, ~8× the photons and the spp. No systematic part is left: the
// average of the 4 images (1e6) deviates from 1 by 2.06% rms, what its noise alone gives
// (√(1.9²/4 + 2.6²/2) = 2.08%), with no centre/rim pattern. The other candidates do not matter:
// the shadow rays at x' (4 instead of 1: per-sample sd 0.148 → 0.145), the 16 shadow rays per step (direct light is 0.014 of the per-sample sd 0.15),
// photon-path termination (albedo 1: no roulette; max_bounces not reached), the direction
// encoding (6.8e-4 rad) and densityRatio (uniform cube interior) cannot make a 2% pixel
// pattern that moves with the photon seed. (photon_integrator.patch on wip-furnace: the gather
// path continued through vertices while Π|ḡ| > 0.5 removes the map part and 90% of the photon
// queries, but raises the camera part.)
#include "integrators/photon_integrator.h"
#include "io/read_sandbox.h"
#include "scene/scene_hash.h"
#include "support/furnace.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <optional>
#include <sstream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

/// "auto" for the sky alone by the final gather (integrators/gather_depth.cpp): 128 vertices,
/// times (median σ_s·r / 2.5)² above 2.5, over (1 − |g|)², at most 16384.
int skyOnlyAutoBounces(double medianBallScatterings, double g = 0.0) {
    const double wide = std::max(1.0, medianBallScatterings / 2.5);
    const double forward = 1.0 - std::abs(g);
    return int(std::min(16384.0, std::round(128 * wide * wide / (forward * forward))));
}

struct FurnaceCase {
    double g, tau;
    bool finalGather = true;  ///< the photon integrator's gather (the path tracer ignores it)
    int spp = 128;            ///< photon integrator
    double perPixel = 0.02;   ///< photon integrator: every pixel within 1 ± this
    /// Photon integrator: photons stored, what 4M photons emitted stored when the thresholds were
    /// set (4.18M at τ 4); where that was less than one photon in 8 (τ ≤ 1), an eighth of the 4M,
    /// which the budget's cap (kMaxEmittedPerStored) turns back into the same 4M emitted.
    long long photons = 4181000;
    int shadowRays = 16;          ///< photon integrator, per light and march step
    long long asanPhotons = 52300;  ///< under AddressSanitizer: what 50000 emitted stored
};
void PrintTo(const FurnaceCase &c, std::ostream *os) { *os << "g=" << c.g << " tau=" << c.tau; }

std::string caseName(const testing::TestParamInfo<FurnaceCase> &info) {
    return furnaceCaseName(info.param.g, info.param.tau);
}

class Furnace : public testing::TestWithParam<FurnaceCase> {};

void report(const char *integrator, const FurnaceCase &c, const ImageStats &s) {
    std::cout << "[ furnace  ] " << integrator << " g=" << c.g << " tau=" << c.tau << ": mean " << s.mean
              << " min " << s.min << " max " << s.max << std::endl;
}

}  // namespace

TEST_P(Furnace, PathTracerImageMeanIsOne) {
    const FurnaceCase c = GetParam();
    // The cube fills the middle of a 16×16 image, with the environment around it.
    SceneDesc d = furnaceScene(c.g, c.tau, RenderSettings::Integrator::Path, 30.0, 16);
    d.render.spp = 64;
    TestRenderer r(d);
    const Image img = r.render();
    const ImageStats s = imageStats(img);
    report("path", c, s);
    EXPECT_NEAR(s.mean, 1.0, 0.01);
    // The box must really be seen: the centre pixel's alpha (1 − transmittance) is high.
    EXPECT_GT(img.pixel(8, 8)[3], 1.0 - std::exp(-c.tau) - 0.2);
}

TEST_P(Furnace, PhotonIntegratorEveryPixelIsOne) {
    const FurnaceCase c = GetParam();
    // An 8 × 8 image at c.spp, rendered as 32 × 32 at c.spp / 16 and binned 4 × 4 (binPixels:
    // the same per-pixel statistics, in 4 tiles the render loop runs in parallel, not one).
    constexpr int kBin = 4;
    SceneDesc d = furnaceScene(c.g, c.tau, RenderSettings::Integrator::Photon, 20.0, 8 * kBin);
    // Under AddressSanitizer (several times slower) a smaller run, checked for its mean only.
    const bool full = !builtWithAddressSanitizer();
    d.render.spp = full ? c.spp / (kBin * kBin) : 1;
    d.render.finalGather = c.finalGather;
    d.render.photons = full ? c.photons : c.asanPhotons;
    d.render.gatherK = 64;
    d.render.shadowRays = c.shadowRays;
    TestRenderer r(d);
    if (c.tau >= 1) {
        ASSERT_NE(r.photonMap(), nullptr);
        EXPECT_GT(r.photonMap()->size(), size_t(d.render.photons / 20));
    }
    // The sky is the only light: with the final gather it comes by the gather's escaped rays,
    // and the gather paths trace 128 vertices before they read the map (kSkyOnlyGatherBounces),
    // over (1 − |g|)²: 12800 at g ±0.9, where the paths leave long before (pass 2 as before).
    // At τ 0.001 no photon scatters twice (the map holds no first scatterings here), the map is
    // empty, and the march takes the sky by shadow rays with no gather at all; at τ 0.01 that
    // depends on the photon count (50k emitted under ASan: empty for g ±0.9, seed 0).
    const bool gathers = c.finalGather && r.photonMap() && r.photonMap()->size() > 0;
    if (c.tau >= 1) {
        EXPECT_EQ(gathers, c.finalGather);
    }
    if (const auto *photon = dynamic_cast<const PhotonIntegrator *>(&r.integrator())) {
        EXPECT_EQ(photon->finalGatherBounces(),
                  gathers ? skyOnlyAutoBounces(photon->medianBallScatterings(), c.g) : 0);
        if (gathers && c.tau <= 30) {
            EXPECT_EQ(photon->finalGatherBounces(), c.g == 0 ? 128 : 12800);
        }
        EXPECT_STREQ(photon->environmentDirectName(), gathers ? "final_gather" : "shadow_rays");
    }
    const Image img = binPixels(r.render(), kBin);
    const ImageStats s = imageStats(img);
    report(c.finalGather ? "photon (final gather)" : "photon (plain gather)", c, s);
    EXPECT_NEAR(s.mean, 1.0, full ? 0.015 : 0.05);
    if (!full) return;
    EXPECT_GT(s.min, 1.0 - c.perPixel);
    EXPECT_LT(s.max, 1.0 + c.perPixel);
}

// Jensen & Christensen's plain estimate (density_normalized_gather false) is a per-length source
// σ_s·L blurred over the gather ball; it once went through the per-extinction path, divided by
// σ_t at the gather point, and blew up at density edges (noise per sample 18× the radiance on a
// dense cube). Measured here: mean 1.008, min 0.983, max 1.046 (g = 0, depth 4, 1e6 photons).
TEST(FurnacePlainGather, IsOneWithinFivePercent) {
    SceneDesc d = furnaceScene(0.0, 4.0, RenderSettings::Integrator::Photon, 20.0, 8);
    const bool full = !builtWithAddressSanitizer();
    d.render.spp = full ? 32 : 4;
    d.render.photons = full ? 1045000 : 104500;  // stored: what 1M (100k) emitted stored
    d.render.gatherK = 64;
    d.render.shadowRays = 16;
    d.render.densityNormalizedGather = false;
    d.render.finalGather = false;
    TestRenderer r(d);
    const ImageStats s = imageStats(r.render());
    std::cout << "[ furnace  ] plain gather g=0 tau=4: mean " << s.mean << " min " << s.min << " max "
              << s.max << std::endl;
    EXPECT_NEAR(s.mean, 1.0, full ? 0.02 : 0.1);
    if (!full) return;
    EXPECT_GT(s.min, 0.95);
    EXPECT_LT(s.max, 1.05);
}

// The march's single scattering in a dense cube (no photon map), along one ray through a face,
// against the path tracer at one bounce: the sky seen from inside the cube's one-voxel density
// ramp at its faces (σ_t·voxel 0.67 at depth 10, 2 at depth 30). The point of a march step that
// takes the shadow rays was one of its two antithetic samples by preference, the first; where
// σ_s rises across the step that over-weighted the thin, brighter part: 32×32 image means at a
// quarter-voxel step 0.20799 (depth 10) and 0.16681 (depth 30) against the path tracer's 0.20734
// and 0.16625 (4096 spp), +0.3%. Chosen in proportion to σ_s (photon_integrator.cpp,
// marchStep): 0.20735 and 0.16626. At the default step of one voxel: +0.14% and +0.58% (the
// step's own discretisation, the transmittance varying across a step of optical depth 2).
// Along the one ray this test renders (a quarter-voxel step, 32768 samples against 2M paths)
// the standard error is ~0.2%, so it guards against errors of ~1% (there was no test of the
// march's single scattering at σ_t·voxel ≥ 0.5); the 0.3% above was measured on image means.
// Measured (Release, seed 0): depth 10 −0.35% (−1.7σ), depth 30 +0.18% (+0.9σ).
TEST(FurnaceDirect, MarchedSingleScatteringMatchesThePathTracerInADenseCube) {
    const bool full = !builtWithAddressSanitizer();
    const Ray ray{Vec3(0.3, 0.2, 3), (Vec3(0.05, -0.03, 0) - Vec3(0.3, 0.2, 3)).unit()};
    for (double tau : {10.0, 30.0}) {
        SceneDesc p = furnaceScene(0.0, tau, RenderSettings::Integrator::Path, 20.0, 4);
        p.render.maxBounces = 1;
        const RayEstimate ref = TestRenderer(p).evalRay(ray, full ? 2000000 : 20000);
        SceneDesc m = furnaceScene(0.0, tau, RenderSettings::Integrator::Photon, 20.0, 4);
        m.render.photons = 0;
        m.render.step = 0.25;
        m.render.shadowRays = 4;
        const RayEstimate got = TestRenderer(m).evalRay(ray, full ? 32768 : 512);
        const double a = got.mean.average(), b = ref.mean.average();
        const double se = std::hypot(got.stdError.average(), ref.stdError.average());
        std::cout << "[ furnace  ] single scattering, depth " << tau << ": march " << a << " path " << b << " ("
                  << (a / b - 1) * 100 << "%, " << (a - b) / se << " sigma)" << std::endl;
        EXPECT_NEAR(a, b, 4 * se + (full ? 1.2e-3 * b : 0.05 * b)) << "depth " << tau;
    }
}

// Optical depths 100 and 1000 (the densities go to 1e3): photons random-walk in an
// albedo-1 cube, ~37 (τ 100) and ~330 (τ 1000) collisions each, one mean free path apart, and the
// camera sees only the first mean free path (1/6 and 1/60 voxel) below the surface. Every
// collision stored, 20k photons at τ 100 made 0.74M stored photons, and the pixels strayed by
// ±40% (frozen photon-map noise: 14.3% per pixel at 20k, 6.7% at 80k, whatever k, set by the
// photon paths entering through a pixel's patch of the surface, docs/accuracy.md). Both cases now
// run with render.photon_store_probability "auto" (photon_tracer.h): the pilot finds ~37 / ~330
// stores a photon and keeps ~8 (q ≈ 0.22 / 0.025), which makes the emitted counts below
// affordable in memory and kd-tree time (τ 100, 320k photons: 2.6–2.9M stored instead of 12M,
// pass 1 + kd-tree 4–5 CPU s instead of 7.5, the same spread: 0.89 … 1.18 against 0.89 … 1.15).
// Thinning does not remove the frozen noise, which falls only with the emitted photons, and the
// image mean reads high: the kNN ball blurs the multiply-scattered photons' density, which rises
// over the first mean free paths below the surface (the first scatterings are not in the map),
// the more so the larger the ball (thinned maps: larger balls).
// Measured (Release, auto, k = 64, 4 shadow rays; seeds 0–3 with the photon and camera seeds
// together; the test runs seed 0):
//   τ 100,  20k photons, 32 spp, every collision stored: mean 0.986 / 1.079 / 1.039 / 1.037,
//           pixels 0.66 … 1.72 (the old test's bounds held for seed 0 only by luck)
//   τ 100, 240k photons, 32 spp: mean 1.042 … 1.057, pixels 0.884 … 1.263; 128 spp (the test):
//           mean 1.036 … 1.055, pixels 0.930 … 1.224; pass 1 + kd-tree 3.1–3.8 CPU s
//   τ 100, 2.56M photons, 128 spp (one-off, seed 0): mean 1.021, pixels 0.931 … 1.123, rms 4.1%
//           (20.3M stored, 34 CPU s; every collision stored: 94.7M, mean 1.025, pixels
//           0.945 … 1.151, rms 4.7%, pass 1 + kd-tree 145 s wall against 35)
//   τ 100, 320k photons, 64 spp: mean 1.023 … 1.047, pixels 0.894 … 1.180 (every collision
//           stored: 1.026 … 1.036, 0.891 … 1.148)
//   τ 1000, 40k photons, 32 spp (the test): mean 1.073 … 1.187, pixels 0.549 … 2.325, 7.9–11.9
//           kept a photon (q 0.003 fixed, ~1 kept a photon: mean 1.067 … 1.135, pixels
//           0.591 … 2.618); pass 1 3.2–3.5 CPU s (~80 µs a photon), where every collision
//           stored would keep ~13M photons
// Since render.photon_sampler "sobol" (the default: photons start from a Sobol
// sequence, photons/emission_sequence.h), seeds 0–3 (rms is of pixel − 1; independent streams,
// the same runs, in brackets):
//   τ 100, 240k photons, 128 spp (the test): mean 1.022 / 1.036 / 1.039 / 1.026 (1.052 / 1.037 /
//           1.056 / 1.046), pixels 0.902 … 1.179 (0.907 … 1.219), rms 0.051 … 0.067 (0.066 … 0.080)
//   τ 1000, 40k photons, 32 spp (the test): mean 0.959 / 1.040 / 1.115 / 0.993 (1.128 / 1.082 /
//           1.155 / 1.183), pixels 0.486 … 2.372 (0.553 … 2.319), rms 0.22 … 0.33 (0.29 … 0.40)
// Since the final gather traces 8 more vertices before it reads the map when the
// median gather ball spans > 1.75 scattering lengths (gather_depth.cpp, kDenseGatherBounces;
// here 2.03 at τ 100, ~25 at τ 1000), which removes the face bias above and the map's frozen
// noise; what is left is camera noise. Seeds 0–3:
//   τ 100, 240k photons, 128 spp (the test): mean 0.990 / 0.999 / 1.012 / 1.009, pixels
//           0.898 … 1.108, rms 0.035 … 0.048
//   τ 1000, 40k photons, 32 spp (the test): mean 0.996 / 0.999 / 1.082 / 0.996, pixels
//           0.598 … 1.901, rms 0.18 … 0.24
// Since the sky's direct light comes by the final gather's escaped rays
// (environment_direct "auto" → "final_gather" in a sky-only scene): the march and the gather
// vertices take no shadow ray towards the sky, and a gather ray that leaves the cube brings the
// sky's radiance back. In an albedo-1 cube the direct and the multiply scattered light then add
// up to 1 whichever the ray finds, where before an independent shadow ray and a gather ray that
// either escaped (0) or not (~1) did not: noise per camera sample along one ray through a face
// 0.41 → 0.057 (τ 100), 0.81 → 0.23 (τ 1000), in half the time. And with a vertex costing one
// flight, the gather paths go on for 128 vertices (kSkyOnlyGatherBounces), so only
// the ~1/√128 of them still inside read the map. Seeds 0–3:
//   τ 100, 240k photons, 128 spp (the test): mean 0.999 / 0.999 / 1.002 / 1.000, pixels
//           0.986 … 1.012, rms 0.0038 … 0.0054 (pass 2 0.85–1.26 s wall)
//   τ 1000, 40k photons, 32 spp (the test): mean 0.999 / 0.994 / 1.022 / 1.001, pixels
//           0.846 … 1.459, rms 0.068 … 0.091 (one-offs, seed 0 / 1: 128 spp, 512 vertices
//           0.941 … 1.100; 160k photons, 2048 vertices 0.971 … 1.030, rms 1.0%: the map's
//           error at the survivors' x', falling slowly with the vertices and the photons)
// Checked: finite, the dense rule on, the mean within 1% and every pixel within 2%,
// bounds that hold for seeds 0–3 (τ 100) and 0–7 (τ 1000, at 80k photons and
// 256 spp; see its test) with a margin for the seed the test runs.
namespace {

/// The dense furnace (g 0, k 64, 4 shadow rays, thinning "auto"), rendered and reported.
struct DenseRun {
    ImageStats stats;
    size_t stored = 0;
    uint64_t emitted = 0;
    bool finite = true;
    int denseBounces = -1;        ///< PhotonIntegrator::finalGatherBounces (−1: not a photon integrator)
    double ballScatterings = 0;   ///< PhotonIntegrator::medianBallScatterings
};
DenseRun renderDense(double tau, long long photons, int spp, double g = 0.0) {
    SceneDesc d = furnaceScene(g, tau, RenderSettings::Integrator::Photon, 20.0, 8);
    d.render.spp = spp;
    d.render.photons = photons;
    d.render.gatherK = 64;
    d.render.shadowRays = 4;
    TestRenderer r(d);
    DenseRun run;
    run.stored = r.photonMap() ? r.photonMap()->size() : 0;
    run.emitted = r.photonStats().emitted;
    const auto *photon = dynamic_cast<const PhotonIntegrator *>(&r.integrator());
    if (photon) {
        run.denseBounces = photon->finalGatherBounces();
        run.ballScatterings = photon->medianBallScatterings();
    }
    const Image img = r.render();
    run.stats = imageStats(img);
    for (float v : img.rgba) run.finite = run.finite && std::isfinite(v);
    std::cout << "[ furnace  ] photon g=" << g << " tau=" << tau << ": mean " << run.stats.mean << " min " << run.stats.min
              << " max " << run.stats.max << " (" << run.stored << " stored of " << photons << " asked, " << run.emitted
              << " emitted; balls span a median "
              << run.ballScatterings << " scattering lengths, " << run.denseBounces << " final-gather vertices more)"
              << std::endl;
    return run;
}

}  // namespace

TEST(FurnaceDense, PhotonIntegratorAtDepth100) {
    const bool full = !builtWithAddressSanitizer();
    // Stored: what 240k (20k) photons emitted stored, thinned to ~8 a photon.
    const long long photons = full ? 1660000 : 138400;
    const DenseRun run = renderDense(100.0, photons, full ? 128 : 8);
    // Thinned to ~8 stored photons a photon emitted, and the budget met (the pilot's estimate
    // varies by ~±20% in dense media).
    EXPECT_LT(run.stored, size_t(12 * run.emitted));
    EXPECT_GT(run.stored, size_t(5 * run.emitted));
    EXPECT_NEAR(double(run.stored) / double(photons), 1.0, 0.25);
    EXPECT_TRUE(run.finite);
    // The final gather traces on before it reads the map: 128 vertices, the sky being the only
    // light and coming by the gather (kSkyOnlyGatherBounces; the balls span ~2 scattering
    // lengths, so with the sky's shadow rays the dense rule would give 8).
    EXPECT_GT(run.denseBounces, 0);
    EXPECT_NEAR(run.stats.mean, 1.0, full ? 0.01 : 0.15);
    if (!full) return;
    // The bound: every pixel within 2%.
    EXPECT_GT(run.stats.min, 0.98);
    EXPECT_LT(run.stats.max, 1.02);
}


TEST(FurnaceDense, PhotonIntegratorAtDepth1000) {
    const bool full = !builtWithAddressSanitizer();
    const long long photons = full ? 596000 : 29800;  // stored: what 80k (4k) emitted stored
    const DenseRun run = renderDense(1000.0, photons, full ? 256 : 4);
    EXPECT_GT(run.stored, size_t(run.emitted));
    EXPECT_TRUE(run.finite);
    EXPECT_GT(run.denseBounces, 0);
    if (!full) return;
    // The balls span ~25 scattering lengths: ~12400 vertices (integrators/gather_depth.cpp).
    // What is left is the map's reading at the x' of the gather paths still inside after them
    // (seed 2, 128 spp: 411 of the 8192 camera samples had one; mean 0.90 and sd
    // 0.63 over those readings, down to 0.03, and 0.74 … 0.86 more than 100 mean free paths deep;
    // with p = 1 the cube's first gather stratum carries a camera sample's whole light, so one
    // such reading makes the sample 0.17 … 2.1), camera noise with a heavy tail, and a frozen
    // part that falls with the photons. Seeds 0–7, pixels (rms of pixel − 1; pass 1 + kd-tree,
    // pass 2, wall):
    //   40k photons, 128 spp: seeds 0–3 0.972 … 1.019 (0.57 … 0.66%; ~2 s, 3.6–4.1 s)
    //   40k photons, 256 spp: 0.982 … 1.022 (0.44 … 0.66%; ~2 s, 6.8–8.0 s)
    //   40k photons, 512 spp: 0.988 … 1.020 (0.33 … 0.52%; ~2 s, 13.6–15.8 s)
    //   80k photons, 256 spp (the test): mean 0.997 … 1.000, 0.983 … 1.018 (0.36 … 0.63%;
    //   3.5–3.8 s, 6.0–7.5 s); seed 0 0.988 … 1.009.
    // So every pixel is held to 2%. (With 40k photons at 128 spp: 0.95 … 1.05;
    // with 128 vertices at 32 spp: 0.846 … 1.459, rms 6.8 … 9.1%.)
    EXPECT_EQ(run.denseBounces, skyOnlyAutoBounces(run.ballScatterings));
    EXPECT_GT(run.denseBounces, 4096);
    EXPECT_LT(run.stored, size_t(16 * run.emitted));
    EXPECT_NEAR(run.stats.mean, 1.0, 0.01);
    EXPECT_GT(run.stats.min, 0.98);
    EXPECT_LT(run.stats.max, 1.02);
}

// The dense cube with g = ±0.9. The sky-only count grows by 1/(1 − |g|)² (at x'
// the map weighs its photons by the phase function, so the readings of the paths still inside
// are far noisier; and backscattering walks stay inside longer), and a path still inside after
// 128 vertices reads the map band-limited to order 1 (photon_gather.cpp, kDiffusiveVertices).
// Before, at 128 vertices, τ 100 (240k photons): g 0.9 0.949 … 1.072 at 128 spp (0.916 … 1.098
// at 32, 0.980 … 1.023 at 512: camera noise from those readings), g −0.9 0.976 … 1.055; τ 1000
// (40k, 32 spp): 0.956 … 1.063 and 0.948 … 1.139. Now, seeds 0–3 (pixels; rms of pixel − 1;
// pass 1 + kd-tree, pass 2 wall):
//   τ 100,  80k photons, 64 spp:  g 0.9 0.9988 … 1.0017 (0.04%; 0.7 s, 0.7 s, ~15500 vertices),
//                                 g −0.9 0.9988 … 1.0010 (0.04–0.05%; 0.7 s, 1.9 s, 12900–16384)
//   τ 1000, 80k photons, 256 spp: g 0.9 0.9950 … 1.0085 (0.21–0.23%; 4.6 s, 8.9 s, 16384)
//   τ 1000, g −0.9, 16384 vertices (pass 2 ~9.5 s at 256 spp):
//     80k photons, 256 spp: 0.9887 … 1.0376 (0.56–0.82%; pass 1 3.3 s). One camera sample's
//       gather path, still inside, read the map ~10× high and made seed 1's 1.038: there the
//       survivors' readings (959 of the 16384 camera samples) had mean 1.14, median 0.69, sd 1.41,
//       up to 15.8, the highest at a third of the median radius. The deep interior is lit in the
//       map by the few photon walks that went that deep (my reading: a walk of 10⁵ collisions
//       stores ~2500 photons at q ≈ 0.025), so k = 1024 there still read sd 0.77, up to 9.2;
//       order 0 at x' instead of 1 changed nothing)
//     80k photons, 512 spp: seeds 0–2 0.9913 … 1.0253;  1024 spp: 0.9917 … 1.0224 (0.37–0.48%,
//       38 s)
//     160k photons, 256 spp: 0.9899 … 1.0316 (0.43–0.64%; 6–7 s)
//     320k photons, 256 spp (the test): mean 0.998 … 0.999, 0.9890 … 1.0156 (0.33–0.42%; 12 s)
//   so this case needs the photons, not the camera samples.
// (g 0.9 at τ 1000 with the exact HG at x': 0.990 … 1.029, rms 0.66%, seed 0.)
struct AnisotropicCase {
    double tau, g;
    long long photons;  ///< Release, stored: what the 80k (320k) emitted above stored
    int spp;            ///< Release
    long long asanPhotons;  ///< ASan (2 spp, finiteness and the rule only): what 4000 emitted stored
};
class FurnaceDenseAnisotropic : public testing::TestWithParam<AnisotropicCase> {};

TEST_P(FurnaceDenseAnisotropic, PhotonIntegratorEveryPixelWithin2Percent) {
    const AnisotropicCase c = GetParam();
    const bool full = !builtWithAddressSanitizer();
    const DenseRun run = renderDense(c.tau, full ? c.photons : c.asanPhotons, full ? c.spp : 2, c.g);
    EXPECT_TRUE(run.finite);
    EXPECT_EQ(run.denseBounces, skyOnlyAutoBounces(run.ballScatterings, c.g));
    EXPECT_GT(run.denseBounces, 4096);
    if (!full) return;
    EXPECT_NEAR(run.stats.mean, 1.0, 0.01);
    EXPECT_GT(run.stats.min, 0.98);
    EXPECT_LT(run.stats.max, 1.02);
}

INSTANTIATE_TEST_SUITE_P(Dense, FurnaceDenseAnisotropic,
                         testing::Values(AnisotropicCase{100, 0.9, 663000, 64, 33200},
                                         AnisotropicCase{100, -0.9, 746000, 64, 37300},
                                         AnisotropicCase{1000, 0.9, 591000, 256, 29600},
                                         AnisotropicCase{1000, -0.9, 3019000, 256, 37700}),
                         [](const testing::TestParamInfo<AnisotropicCase> &info) {
                             std::ostringstream os;
                             os << "tau" << int(info.param.tau) << (info.param.g < 0 ? "_gm" : "_g")
                                << int(std::round(std::abs(info.param.g) * 10));
                             return os.str();
                         });

// render.final_gather_bounces: "auto" resolves from how many scattering lengths the map's gather
// balls span (here ~2 at τ 100 with 240k photons, ≤ 0.25 at τ ≤ 10): 128 vertices when the sky is
// the only light and comes by the final gather, up to 4096 where the balls span many scattering
// lengths; else 8 where they are wide and 0 where they are narrow; a number is taken as it is;
// the image hash covers a set value and leaves "auto" as it was.
TEST(FurnaceDense, FinalGatherBouncesResolveFromTheBallsOrAsSet) {
    using Env = RenderSettings::EnvironmentDirect;
    auto resolved = [](double tau, long long photons, std::optional<int> bounces, double *median = nullptr,
                       Env env = Env::Auto) {
        SceneDesc d = furnaceScene(0.0, tau, RenderSettings::Integrator::Photon, 20.0, 8);
        d.render.photons = photons;
        d.render.gatherK = 64;
        d.render.finalGatherBounces = bounces;
        d.render.environmentDirect = env;
        const TestRenderer r(d);
        const auto &photon = dynamic_cast<const PhotonIntegrator &>(r.integrator());
        if (median) *median = photon.medianBallScatterings();
        return photon.finalGatherBounces();
    };
    double thin = 0, dense = 0;
    // The sky alone, by the gather's escaped rays ("auto" here): a vertex is one free flight,
    // and the paths go on for 128, more where the balls span over 2.5 scattering lengths (~16 at
    // τ 300 with 5000 photons: 128 · (16 / 2.5)², ~5400).
    // (Photons stored: what 20000 and 5000 emitted stored.)
    EXPECT_EQ(resolved(4.0, 21200, std::nullopt, &thin), 128);
    const int denseAuto = resolved(300.0, 40600, std::nullopt, &dense);
    EXPECT_EQ(denseAuto, skyOnlyAutoBounces(dense));
    EXPECT_GT(denseAuto, 128);
    // With the sky's shadow rays a vertex also takes a shadow ray: 8 in the dense cube, 0 where
    // the balls are narrow.
    EXPECT_EQ(resolved(4.0, 21200, std::nullopt, nullptr, Env::ShadowRays), 0);
    EXPECT_EQ(resolved(300.0, 40600, std::nullopt, nullptr, Env::ShadowRays), 8);
    std::cout << "[ furnace  ] balls span a median " << thin << " (tau 4) and " << dense << " (tau 300) scattering lengths"
              << std::endl;
    EXPECT_GT(thin, 0.0);
    EXPECT_LT(thin, 1.0);
    EXPECT_GT(dense, 1.75);
    EXPECT_EQ(resolved(4.0, 21200, 3), 3);
    EXPECT_EQ(resolved(300.0, 40600, 0), 0);
    SceneDesc d = furnaceScene(0.0, 4.0, RenderSettings::Integrator::Photon, 20.0, 8);
    const std::string autoHash = imageHash(d, "p", "");
    d.render.finalGatherBounces = 0;
    const std::string zeroHash = imageHash(d, "p", "");
    d.render.finalGatherBounces = 8;
    EXPECT_NE(zeroHash, autoHash);
    EXPECT_NE(imageHash(d, "p", ""), zeroHash);
}

// The one-off measurements above and in docs/accuracy.md (not run by CI): the dense furnace with
// its settings from the environment, e.g.
//   VDBP_FURNACE_PHOTONS=2560000 VDBP_FURNACE_SPP=128 build/tests/vdb_photon_tests
//       --gtest_also_run_disabled_tests --gtest_filter=FurnaceDense.DISABLED_Measure
// VDBP_FURNACE_{TAU 100, G 0, PHOTONS 20000 (stored), Q auto (a number in (0, 1] fixes it), SEED 0,
// SPP 32, RES 8, BIN 1 (render RES·BIN at SPP and bin), K 64, SHADOW_RAYS 4, CACHE (0 or 1:
// radiance_cache; unset: "auto"), SPACING (radiance_cache_spacing; unset: auto), SOBOL (1: photon_sampler
// "sobol", the default; 0: "independent"), BOUNCES (final_gather_bounces; unset: "auto"), ENV (environment_direct: 0
// "auto", 1 "shadow_rays", 2 "photons", 3 "final_gather"), PRINT (1: print the pixels)}.
TEST(FurnaceDense, DISABLED_Measure) {
    auto env = [](const char *name, double def) {
        const char *v = std::getenv((std::string("VDBP_FURNACE_") + name).c_str());
        return v ? std::atof(v) : def;
    };
    const int bin = std::max(1, int(env("BIN", 1)));
    SceneDesc d = furnaceScene(env("G", 0), env("TAU", 100), RenderSettings::Integrator::Photon, 20.0,
                               int(env("RES", 8)) * bin);
    d.render.photons = (long long)env("PHOTONS", 20000);
    d.render.spp = int(env("SPP", 32));
    d.render.seed = uint64_t(env("SEED", 0));
    d.render.gatherK = int(env("K", 64));
    d.render.shadowRays = int(env("SHADOW_RAYS", 4));
    if (env("Q", 0) > 0) d.render.photonStoreProbability = env("Q", 0);
    if (env("CACHE", -1) >= 0) d.render.radianceCache = env("CACHE", -1) > 0;
    if (env("SPACING", 0) > 0) d.render.radianceCacheSpacing = env("SPACING", 0);
    d.render.photonSobol = env("SOBOL", 1) > 0;
    if (env("BOUNCES", -1) >= 0) d.render.finalGatherBounces = int(env("BOUNCES", -1));
    d.render.environmentDirect = RenderSettings::EnvironmentDirect(int(env("ENV", 0)));
    const auto t0 = std::chrono::steady_clock::now();
    TestRenderer r(d);
    const auto t1 = std::chrono::steady_clock::now();
    const Image img = binPixels(r.render(), bin);
    const auto t2 = std::chrono::steady_clock::now();
    const ImageStats s = imageStats(img);
    double sq = 0;
    bool finite = true;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const double v = pixelValue(img, x, y);
            sq += (v - 1) * (v - 1);
            finite = finite && std::isfinite(v);
        }
    if (env("PRINT", 0) > 0)
        for (int y = 0; y < img.height; ++y) {
            std::cout << "[ pixels   ]";
            for (int x = 0; x < img.width; ++x) std::printf(" %6.3f", pixelValue(img, x, y));
            std::cout << std::endl;
        }
    std::cout << "[ furnace  ] tau " << env("TAU", 100) << " g " << env("G", 0) << " photons " << d.render.photons
              << " stored " << (r.photonMap() ? r.photonMap()->size() : 0) << " spp " << d.render.spp
              << ": mean " << s.mean << " min " << s.min << " max " << s.max << " rms(pixel - 1) "
              << std::sqrt(sq / (img.width * img.height)) << (finite ? "" : " NOT FINITE") << "; pass 1 + kd-tree "
              << std::chrono::duration<double>(t1 - t0).count() << " s, pass 2 "
              << std::chrono::duration<double>(t2 - t1).count() << " s (wall)";
    if (const auto *photon = dynamic_cast<const PhotonIntegrator *>(&r.integrator()))
        std::cout << "; " << photon->finalGatherBounces() << " final-gather vertices, balls span a median "
                  << photon->medianBallScatterings() << " scattering lengths";
    std::cout << std::endl;
    EXPECT_TRUE(finite);
}

// Photons stored (and under ASan), each what the photons emitted when the thresholds were set
// stored (200k emitted at τ 10 and 30, 1M at g ±0.9 and τ 1 or 4, 4M otherwise; 50k under ASan):
// 3.2 a photon at τ 10, 8.1–8.4 at τ 30 (thinned), 1.04 at τ 4; below τ 1.5 fewer than one in
// 8, so an eighth of the emitted count, which the budget's cap turns back into the same photons.
INSTANTIATE_TEST_SUITE_P(AlbedoOne, Furnace,
                         testing::Values(FurnaceCase{0.0, 0.001, true, 64, 0.02, 25000, 16, 6250},
                                         FurnaceCase{-0.9, 0.001, true, 64, 0.02, 25000, 16, 6250},
                                         FurnaceCase{0.9, 0.001, true, 64, 0.02, 25000, 16, 6250},
                                         FurnaceCase{-0.9, 0.01, true, 64, 0.02, 25000, 16, 6250},
                                         FurnaceCase{0.9, 0.01, true, 64, 0.02, 25000, 16, 6250},
                                         FurnaceCase{-0.9, 4.0, true, 512, 0.02, 1044000, 4, 52200},
                                         FurnaceCase{-0.9, 10.0, true, 256, 0.02, 646000, 4, 161600},
                                         FurnaceCase{0.9, 10.0, true, 256, 0.02, 646000, 4, 161600},
                                         FurnaceCase{-0.9, 30.0, true, 256, 0.02, 1670000, 4, 417600},
                                         FurnaceCase{0.9, 30.0, true, 256, 0.02, 1626000, 4, 406600},
                                         FurnaceCase{0.0, 0.01, true, 64, 0.02, 500000, 16, 6250},
                                         FurnaceCase{0.0, 1.0, true, 128, 0.02, 500000, 16, 6250},
                                         FurnaceCase{0.0, 4.0, false},
                                         FurnaceCase{-0.9, 1.0, true, 512, 0.02, 125000, 16, 6250},
                                         FurnaceCase{0.9, 1.0, true, 512, 0.02, 125000, 16, 6250},
                                         FurnaceCase{0.9, 4.0, true, 512, 0.02, 1045000, 4, 52300},
                                         FurnaceCase{0.0, 10.0, true, 256, 0.02, 648000, 4, 162000},
                                         FurnaceCase{0.0, 30.0, true, 256, 0.02, 1670000, 4, 417500}),
                         caseName);
