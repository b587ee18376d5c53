// The shadow cache (media/shadow_cache.h): a directional light's optical depth tabulated once.
//   (a) against the optical depth integrated in the test, finely, along the ray to the light:
//       a homogeneous cube (exact up to float), the smooth blob and a rough random grid, at
//       oblique light directions;
//   (b) zero where nothing lies between the point and the light; the whole column behind;
//   (c) the same table at 1 and 2 threads; the memory budget coarsens it, a budget too small
//       for any table gives none (shadow rays then);
//   (d) rendered: a photon and a single-scattering image with the cache agree with the ratio-
//       tracked shadow rays; every directional shadow ray reads the cache; the path tracer
//       never builds one.
#include "core/rng.h"
#include "media/shadow_cache.h"
#include "support/shared_vdb.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <iostream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

/// τ from p towards the light (travelling along `travel`) by the midpoint rule in steps of
/// `voxel`/64, out to where the ray leaves the media's box: the test's own integral.
RGB integratedDepth(const Media &media, const Vec3 &p, const Vec3 &travel, double voxel) {
    const Ray ray{p, -travel.unit()};
    double t0, t1;
    if (!media.bounds().intersect(ray, 0.0, kInfinity, t0, t1)) return RGB(0.0);
    Media::Accessor acc = media.accessor();
    const double dt = voxel / 64;
    RGB tau(0.0);
    for (double t = t0 + 0.5 * dt; t < t1; t += dt) tau += media.sigmaT(ray.at(t), acc) * dt;
    return tau;
}

/// @brief The cache against the test's integral over a lattice of points through the media's box.
struct Agreement {
    double worstTau = 0;  ///< largest |τ_cache − τ|
    double worstT = 0;    ///< largest |e^{−τ_cache} − e^{−τ}|
    double maxTau = 0;    ///< largest τ met
};

Agreement agreement(const Media &media, const ShadowCache &cache, const Vec3 &travel, double voxel) {
    const Box3 &b = media.bounds();
    Media::Accessor acc = media.accessor();
    Agreement a;
    constexpr int kM = 9;
    for (int i = 0; i < kM; ++i)
        for (int j = 0; j < kM; ++j)
            for (int k = 0; k < kM; ++k) {
                const Vec3 f((i + 0.37) / kM, (j + 0.61) / kM, (k + 0.29) / kM);
                const Vec3 p = b.lo + Vec3(f.x() * b.extent().x(), f.y() * b.extent().y(), f.z() * b.extent().z());
                const RGB want = integratedDepth(media, p, travel, voxel);
                const RGB got = cache.opticalDepth(p, acc);
                for (int c = 0; c < 3; ++c) {
                    a.worstTau = std::max(a.worstTau, std::abs(got[c] - want[c]));
                    a.worstT = std::max(a.worstT, std::abs(std::exp(-got[c]) - std::exp(-want[c])));
                }
                a.maxTau = std::max(a.maxTau, want.maxComponent());
            }
    return a;
}

/// @brief The cache's bias where it matters: over `n` random points inside the media (σ_t > 0),
/// weighted by σ_t·T (what single scattering adds up), the mean of e^{−τ_cache} − e^{−τ} relative
/// to the mean T, and the mean τ_cache − τ. Red channel.
struct Bias {
    double relT = 0, tau = 0;
};

Bias weightedBias(const Media &media, const ShadowCache &cache, const Vec3 &travel, double voxel, int n) {
    Media::Accessor acc = media.accessor();
    Rng rng(3, 4);
    const Box3 &b = media.bounds();
    double w = 0, dT = 0, dTau = 0;
    for (int found = 0, tries = 0; found < n && tries < 1000 * n; ++tries) {
        const Vec3 p = b.lo + Vec3(rng.uniform() * b.extent().x(), rng.uniform() * b.extent().y(),
                                   rng.uniform() * b.extent().z());
        const double s = media.sigmaT(p, acc).r;
        if (!(s > 0)) continue;
        ++found;
        const double want = integratedDepth(media, p, travel, voxel).r, got = cache.opticalDepth(p, acc).r;
        w += s * std::exp(-want);
        dT += s * (std::exp(-got) - std::exp(-want));
        dTau += s * std::exp(-want) * (got - want);
    }
    return {dT / w, dTau / w};
}

const Vec3 kOblique = Vec3(0.45, -0.55, -0.70).unit();

}  // namespace

// ---------------------------------------------------------------------------------------------
// (a) against the test's integral
// ---------------------------------------------------------------------------------------------

TEST(ShadowCache, HomogeneousCubeIsExactAlongAnAxisAndCloseObliquely) {
    constexpr int kN = 16;
    constexpr double kVoxel = 1.0 / 16;
    // σ_t 4 a unit: optical depth 4 across the cube.
    Media media = makeMedia({{volumeDesc("cube", RGB(1.0, 1.5, 2.0), RGB(3.0, 2.5, 2.0)),
                              makeCubeGrid("density", kN, kVoxel, 1.0f)}});
    // Along an axis the columns run along voxel rows: the trilinear density is linear between
    // nodes and Simpson's rule is exact, so only the interpolation across columns (exact on a
    // plateau) and float rounding remain.
    {
        const Vec3 travel(0, 0, -1);
        auto cache = ShadowCache::build(media, travel, kVoxel, 64u << 20);
        ASSERT_NE(cache, nullptr);
        EXPECT_DOUBLE_EQ(cache->spacing(), kVoxel);
        Media::Accessor acc = media.accessor();
        for (double z : {-0.3, 0.0, 0.2, 0.45}) {
            const Vec3 p(0.05, -0.1, z);
            const RGB want = integratedDepth(media, p, travel, kVoxel);
            const RGB got = cache->opticalDepth(p, acc);
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(got[c], want[c], 2e-3 * (1 + want[c])) << "z " << z;
        }
    }
    // Obliquely, τ of a sharp-edged cube has a ridge along the shadow of each of its edges
    // (the least of two faces' distances: concave), which the interpolation across columns cuts:
    // by at most ~σ_t·spacing/2 (σ_t = 4, spacing 1/16: 0.125). Measured: |Δτ| ≤ 0.051 there,
    // |ΔT| ≤ 0.029 with the Catmull–Rom interpolant (bilinear: 0.089 and 0.047; 0.099 and 0.051
    // when τ was also interpolated along the light). Bounds about 1.3× that.
    auto cache = ShadowCache::build(media, kOblique, kVoxel, 64u << 20);
    ASSERT_NE(cache, nullptr);
    const Agreement a = agreement(media, *cache, kOblique, kVoxel);
    std::cout << "[ shadow   ] cube, oblique light: worst |dtau| " << a.worstTau << ", |dT| " << a.worstT
              << " (tau up to " << a.maxTau << ")\n";
    EXPECT_GT(a.maxTau, 3.0);
    EXPECT_LT(a.worstTau, 0.07);
    EXPECT_LT(a.worstT, 0.04);
}

TEST(ShadowCache, SmoothBlobAndRoughGridMatchTheIntegral) {
    constexpr int kN = 24;
    constexpr double kVoxel = 1.0 / 24;
    Media blob = makeMedia({{volumeDesc("blob", RGB(0.5), RGB(9.5)), makeBlobGrid("density", kN, kVoxel, 0.5)}});
    // Voxel values from a hash: neighbouring voxels independent in [0, 1), some empty.
    const auto rough = [](int i, int j, int k) {
        uint32_t h = uint32_t(i) * 73856093u ^ uint32_t(j) * 19349663u ^ uint32_t(k) * 83492791u;
        h ^= h >> 13;
        h *= 0x5bd1e995u;
        h ^= h >> 15;
        const float v = float(h & 0xffff) / 65536.0f;
        return v < 0.2f ? 0.0f : v;
    };
    Media noisy = makeMedia({{volumeDesc("rough", RGB(0.4), RGB(1.6)), makeCubeGrid("density", kN, kVoxel, rough)}});
    struct Case {
        const char *name;
        const Media *media;
        double spacingVoxels, boundTau, boundT;
    };
    // Bounds about 1.3× what was measured (deterministic: the grids and lattice are fixed).
    // Measured (Catmull–Rom across the columns; bilinear in brackets): the blob (σ_t up to 10,
    // 0.42 a voxel) |Δτ| ≤ 0.018, |ΔT| ≤ 0.017 at a spacing of one voxel (0.052, 0.047), 0.097
    // and 0.082 at two (0.19, 0.153; near its rim, where τ is least smooth); the rough grid
    // (independent voxels, σ_t·voxel up to 0.08: τ changes at the scale of a voxel across
    // columns, which no interpolation can follow) 0.094 and 0.049 (0.112, 0.059).
    for (const Case &c : {Case{"blob", &blob, 1.0, 0.025, 0.022}, Case{"blob", &blob, 2.0, 0.13, 0.11},
                          Case{"rough grid", &noisy, 1.0, 0.125, 0.065}}) {
        auto cache = ShadowCache::build(*c.media, kOblique, c.spacingVoxels * kVoxel, 64u << 20);
        ASSERT_NE(cache, nullptr);
        const Agreement a = agreement(*c.media, *cache, kOblique, kVoxel);
        std::cout << "[ shadow   ] " << c.name << ", spacing " << c.spacingVoxels << " voxels: worst |dtau| "
                  << a.worstTau << ", |dT| " << a.worstT << " (tau up to " << a.maxTau << "), "
                  << cache->lookups() << " lookups for " << cache->nodes() << " nodes\n";
        EXPECT_GT(a.maxTau, 1.0) << c.name;
        EXPECT_LT(a.worstTau, c.boundTau) << c.name << ", spacing " << c.spacingVoxels;
        EXPECT_LT(a.worstT, c.boundT) << c.name << ", spacing " << c.spacingVoxels;
    }
}

// The bias, weighted by σ_t·T: the interpolation across the columns is Catmull–Rom, limited to
// the enclosing 2×2 columns. Bilinear interpolation overestimated τ where it is convex across
// the columns (the lit side of a puff): on the Blender smoke, T weighted this way was 2.3% low
// at a spacing of one voxel, 0.6% at half a voxel, and the sun-lit single scattering 2.8% dark
// (tools/bench_single.py). Measured now (seed and points fixed): the smoke −0.32% at one voxel,
// −0.008% at half; the blob as printed.
TEST(ShadowCache, WeightedBiasIsSmallOnTheBlobAndTheBlenderSmoke) {
    constexpr int kN = 24;
    constexpr double kVoxel = 1.0 / 24;
    Media blob = makeMedia({{volumeDesc("blob", RGB(0.5), RGB(9.5)), makeBlobGrid("density", kN, kVoxel, 0.5)}});
    auto cache = ShadowCache::build(blob, kOblique, kVoxel, 64u << 20);
    ASSERT_NE(cache, nullptr);
    const Bias bb = weightedBias(blob, *cache, kOblique, kVoxel, 2000);
    std::cout << "[ shadow   ] blob, spacing 1 voxel: weighted T bias " << bb.relT << ", tau bias " << bb.tau << "\n";
    EXPECT_LT(std::abs(bb.relT), 1e-3);

    REQUIRE_SHARED();
    SceneDesc d;
    d.camera = camera(Vec3(2.0, -4.6, 2.0), Vec3(2.0, 1.975, 2.0), 40, 8, 8, Vec3(0, 0, 1));
    d.volumes.push_back(volumeDesc(sharedVdb("blender_fire_a/fluid_data_0050.vdb"), RGB(2.0), RGB(38.0), 0.3));
    d.lights.push_back(directionalLight(Vec3(0.45, 0.55, -0.70), RGB(3.0)));
    d.render.integrator = RenderSettings::Integrator::Single;
    TestRenderer r(d);
    const Media &smoke = r.scene().media();
    const Vec3 travel = Vec3(0.45, 0.55, -0.70).unit();
    const double voxel = smoke.finestVoxel();
    for (const auto &[spacing, bound] : {std::pair{1.0, 6e-3}, std::pair{0.5, 1e-3}}) {
        auto c = ShadowCache::build(smoke, travel, spacing * voxel, 1u << 30);
        ASSERT_NE(c, nullptr);
        const Bias bs = weightedBias(smoke, *c, travel, voxel, 3000);
        std::cout << "[ shadow   ] Blender smoke, spacing " << spacing << " voxel: weighted T bias " << bs.relT
                  << ", tau bias " << bs.tau << "\n";
        EXPECT_LT(std::abs(bs.relT), bound) << "spacing " << spacing;
    }
}

// ---------------------------------------------------------------------------------------------
// (b) where nothing is between the point and the light
// ---------------------------------------------------------------------------------------------

TEST(ShadowCache, ZeroOnTheLitSideAndBesideTheShadowWholeColumnBehind) {
    constexpr int kN = 16;
    constexpr double kVoxel = 1.0 / 16;
    Media media = makeMedia({{volumeDesc("cube", RGB(0.0), RGB(2.0)), makeCubeGrid("density", kN, kVoxel, 1.0f)}});
    const Vec3 travel(0, -1, 0);  // from +y down
    auto cache = ShadowCache::build(media, travel, kVoxel, 64u << 20);
    ASSERT_NE(cache, nullptr);
    Media::Accessor acc = media.accessor();
    EXPECT_EQ(cache->opticalDepth(Vec3(0, 5, 0), acc).maxComponent(), 0.0) << "between the light and the cube";
    EXPECT_EQ(cache->opticalDepth(Vec3(3, 0, 0), acc).maxComponent(), 0.0) << "beside the cube's shadow";
    EXPECT_EQ(cache->opticalDepth(Vec3(0, 0, -7), acc).maxComponent(), 0.0) << "beside, along z";
    const RGB behind = cache->opticalDepth(Vec3(0.01, -40, 0.02), acc);
    EXPECT_NEAR(behind.r, 2.0 * cubeThickness(kN, kVoxel), 1e-3) << "in the cube's shadow, far behind it";
    EXPECT_NEAR(cache->transmittance(Vec3(0.01, -40, 0.02), acc).g, std::exp(-2.0), 1e-3);
    EXPECT_EQ(cache->opticalDepth(Vec3(0.01, -1e300, 0.02), acc).r, behind.r) << "absurdly far behind";
    const RGB nan = cache->opticalDepth(Vec3(std::nan(""), 0, 0), acc);
    EXPECT_EQ(nan.maxComponent(), 0.0);
}

// ---------------------------------------------------------------------------------------------
// (c) threads and memory
// ---------------------------------------------------------------------------------------------

TEST(ShadowCache, SameTableAtAnyThreadCountAndWithinItsBudget) {
    constexpr int kN = 24;
    constexpr double kVoxel = 1.0 / 24;
    Media media = makeMedia({{volumeDesc("blob", RGB(0.5), RGB(9.5)), makeBlobGrid("density", kN, kVoxel, 0.5)}});
    std::unique_ptr<ShadowCache> one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = ShadowCache::build(media, kOblique, kVoxel, 64u << 20);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = ShadowCache::build(media, kOblique, kVoxel, 64u << 20);
    }
    ASSERT_NE(one, nullptr);
    ASSERT_NE(two, nullptr);
    ASSERT_EQ(one->nodes(), two->nodes());
    Media::Accessor acc = media.accessor();
    for (int i = 0; i < 1000; ++i) {
        const Vec3 p(-0.5 + (i % 10) / 9.0, -0.5 + ((i / 10) % 10) / 9.0, -0.5 + (i / 100) / 9.0);
        const RGB a = one->opticalDepth(p, acc), b = two->opticalDepth(p, acc);
        ASSERT_EQ(a.r, b.r);
        ASSERT_EQ(a.b, b.b);
    }
    // A budget of a tenth of the table: coarser, and within it.
    const uint64_t small = one->bytes() / 10;
    auto coarse = ShadowCache::build(media, kOblique, kVoxel, small);
    ASSERT_NE(coarse, nullptr);
    EXPECT_LE(coarse->bytes(), small);
    EXPECT_GT(coarse->spacing(), 1.5 * kVoxel);
    EXPECT_EQ(ShadowCache::build(media, kOblique, kVoxel, 100), nullptr) << "no room for any table";
    EXPECT_EQ(ShadowCache::build(media, Vec3(0, 0, 0), kVoxel, 64u << 20), nullptr) << "no direction";
    EXPECT_EQ(ShadowCache::build(Media(), kOblique, kVoxel, 64u << 20), nullptr) << "no media";
}

// ---------------------------------------------------------------------------------------------
// (d) rendered
// ---------------------------------------------------------------------------------------------

namespace {
SceneDesc sunlitBlob(const std::string &vdb, RenderSettings::Integrator integrator) {
    SceneDesc d;
    d.camera = camera(Vec3(0, 0, 3), Vec3(0, 0, 0), 25.0, 16, 16);
    d.volumes.push_back(volumeDesc(vdb, RGB(0.5), RGB(9.5), 0.3));
    d.lights.push_back(directionalLight(Vec3(-0.5, -1.0, -0.3), RGB(3.0, 2.8, 2.5)));
    d.lights.push_back(pointLight(Vec3(0.8, 0.2, 0.5), RGB(0.1, 0.12, 0.14)));  // keeps its shadow rays
    d.render.integrator = integrator;
    d.render.photons = 39500;  // stored: what 100000 emitted stored
    d.render.spp = 64;
    return d;
}
}  // namespace

TEST(ShadowCache, RenderedImagesAgreeWithShadowRays) {
    TempDir dir;
    const std::string vdb = dir.file("blob.vdb");
    writeVdb(vdb, {makeBlobGrid("density", 24, 1.0 / 24, 0.5)});
    for (auto integrator : {RenderSettings::Integrator::Single, RenderSettings::Integrator::Photon}) {
        SceneDesc rays = sunlitBlob(vdb, integrator);
        rays.render.shadowCache = false;
        SceneDesc cached = rays;
        cached.render.shadowCache = true;
        RenderLoopStats sr, sc;
        const Image a = TestRenderer(rays).render(&sr);
        const Image b = TestRenderer(cached).render(&sc);
        const double e = relMSE(b, a);
        const ImageStats ma = imageStats(a), mb = imageStats(b);
        std::cout << "[ shadow   ] " << integratorName(integrator) << ": relMSE cache vs rays " << e
                  << ", mean " << mb.mean << " vs " << ma.mean << "; density lookups " << sc.work.densityLookups
                  << " vs " << sr.work.densityLookups << "\n";
        EXPECT_EQ(sr.work.shadowCacheLookups, 0u);
        EXPECT_GT(sc.work.shadowCacheLookups, 0u);
        EXPECT_LT(sc.work.shadowCacheLookups, sc.work.shadowRays) << "the point light keeps its shadow rays";
        EXPECT_NEAR(mb.mean, ma.mean, 0.01 * ma.mean);
        EXPECT_LT(e, 1e-3);
    }
    // The reference never uses it.
    SceneDesc path = sunlitBlob(vdb, RenderSettings::Integrator::Path);
    path.render.shadowCache = true;
    path.render.spp = 4;
    RenderLoopStats sp;
    TestRenderer(path).render(&sp);
    EXPECT_EQ(sp.work.shadowCacheLookups, 0u);
    EXPECT_GT(sp.work.shadowRays, 0u);
}
