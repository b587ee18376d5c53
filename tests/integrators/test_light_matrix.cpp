// The photon integrator at its defaults against the path tracer, under every kind of light and
// across media: the reduced light × medium matrix that CI runs (tools/bench_matrix.py measures
// the whole matrix, with time to equal error).
//
// Each case renders the medium's own light (the direct + indirect + emission layers: the
// background seen through the medium is the same exact term for both) with the photon
// integrator at the product's defaults (only the resolution, the seed and the samples a pixel
// set) from kSeeds independent photon passes, and with the path tracer from kSeeds independent
// seeds. Every pixel's variance comes from the spread of its kSeeds renders (pooled over its
// 3 × 3 neighbourhood, so that it has enough degrees of freedom), the photon map's frozen noise
// included. The case passes when
//   - the two means over the image agree within 1%, and the test's own standard error on that
//     ratio is below 0.5% (a 1% bias is two of its standard deviations, a 2% one four);
//   - the squared differences add up to what the noise explains: Σ d² / Σ var below 1.6
//     (1 ± 0.1 expected without bias, at 16 × 16 pixels);
//   - no pixel lies more than 5.5 standard deviations from the reference.
// Lights: sun, spot, quad (not seen by the camera), an invisible sky, a point light under a dim
// invisible sky, emission (the sample fireball's flame lighting its own smoke); media: the sample
// cloud (albedo 0.99, 0.9, 0.5 and 1, g 0.6 and −0.6), a hard-edged homogeneous sphere (at g 0
// it reads 1.3% high: docs/accuracy.md, "What is not met"), the fireball (albedo 0.9, g 0.3),
// and the Blender smoke in ../shared/vdb when it is there. The rest of the matrix (g 0.9, whose
// noise here would need several times these samples to resolve 1%, thin media, every light on
// every medium, the time to equal error) is tools/bench_matrix.py's (docs/performance.md).
#include "io/read_sandbox.h"
#include "support/shared_vdb.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kSeeds = 4;
constexpr int kRes = 16;
constexpr int kPathSpp = 2048;   // per seed
constexpr int kPhotonSpp = 64;   // per seed (the default 16 leaves camera noise at 16 × 16 pixels)

enum class Medium { Cloud, Sphere, Fireball, Smoke };
enum class Lights { Sun, Point, Spot, Quad, Sky, SkyHidden, PointSky, SunSky, Emission };

struct MatrixCase {
    const char *name;
    Medium medium;
    Lights lights;
    double albedo = 0.99;
    double g = 0.6;
    bool underSanitizer = false;  ///< also run (reduced) under AddressSanitizer
    /// Camera samples times kPhotonSpp and kPathSpp: the emission case, whose final-gathered
    /// photon image and path reference each carry ~0.45% noise on the mean at 1×, needs 2× for
    /// the test to tell a 2% bias.
    int sampleScale = 1;
};

std::ostream &operator<<(std::ostream &os, const MatrixCase &c) { return os << c.name; }

std::string sample(const char *file) { return std::string(VDBP_SOURCE_DIR) + "/vdb_samples/" + file; }

/// The hard-edged sphere: density 1 inside radius 0.6 (24 voxels of 0.025), written once.
const std::string &spherePath() {
    static TempDir dir;
    static const std::string path = [] {
        const std::string p = dir.file("sphere.vdb");
        constexpr int n = 49;
        writeVdb(p, {makeCubeGrid("density", n, 0.025, [](int i, int j, int k) {
                      const double c = 0.5 * (n - 1);
                      const double r = std::sqrt((i - c) * (i - c) + (j - c) * (j - c) + (k - c) * (k - c));
                      return r <= 24.0 ? 1.0f : 0.0f;
                  })});
        return p;
    }();
    return path;
}

/// Lights placed around a medium whose box is about `lo`..`hi` (`up` its vertical axis).
std::vector<LightDesc> lightsFor(Lights which, const Vec3 &lo, const Vec3 &hi, const Vec3 &up) {
    const Vec3 c = (lo + hi) * 0.5, ext = hi - lo;
    const double size = ext.length();
    Vec3 side, depth;
    coordinateSystem(up, side, depth);
    const LightDesc sun = directionalLight((side * 0.6 - up * 0.6 - depth * 0.5).unit(), RGB(3.0, 2.9, 2.7));
    // A point light beside a lower corner (far enough that 1/r² near it does not dominate both
    // integrators' noise), a spot from above on the other side whose cone edge crosses the
    // medium, a quad above facing down.
    const Vec3 pointPos = c - side * (0.9 * size) - up * (0.35 * size) + depth * (0.3 * size);
    const LightDesc point = pointLight(pointPos, RGB(1.0, 0.9, 0.8) * (size * size));
    const Vec3 spotPos = c + side * (0.6 * size) + up * (0.7 * size) + depth * (0.5 * size);
    const LightDesc spot = spotLight(spotPos, (c - spotPos).unit(), RGB(1.2, 1.3, 1.5) * (size * size), 22.0, 8.0);
    const double q = 0.6 * size;
    const Vec3 quadCorner = c + up * (0.8 * size) - side * (0.5 * q) - depth * (0.5 * q);
    // edgeU × edgeV points down (−up): the quad faces the medium.
    LightDesc quad = quadLight(quadCorner, depth * q, side * q, RGB(2.0), /*visible=*/false);
    if (quad.edgeU.cross(quad.edgeV).dot(up) > 0) std::swap(quad.edgeU, quad.edgeV);
    switch (which) {
    case Lights::Sun: return {sun};
    case Lights::Point: return {point};
    case Lights::Spot: return {spot};
    case Lights::Quad: return {quad};
    case Lights::Sky: return {environmentLight(RGB(0.8, 0.9, 1.0), true)};
    case Lights::SkyHidden: return {environmentLight(RGB(0.8, 0.9, 1.0), false)};
    case Lights::PointSky: return {point, environmentLight(RGB(0.08, 0.09, 0.1), false)};
    case Lights::SunSky: return {sun, environmentLight(RGB(0.2, 0.3, 0.5), true)};
    case Lights::Emission: return {};
    }
    return {};
}

SceneDesc matrixScene(const MatrixCase &c) {
    SceneDesc d;
    Vec3 lo(0.0), hi(0.0), up(0, 1, 0);
    double sigmaT = 9.0;
    switch (c.medium) {
    case Medium::Cloud:
        d.volumes.push_back(volumeDesc(sample("cloud.vdb"), RGB(0), RGB(0), c.g));
        lo = Vec3(-1.01, -0.49, -0.74), hi = Vec3(0.99, 0.78, 0.68);
        d.camera = camera(Vec3(0.4, 0.35, 3.5), Vec3(0.0, 0.12, 0.0), 34.0, kRes, kRes);
        break;
    case Medium::Sphere:
        d.volumes.push_back(volumeDesc(spherePath(), RGB(0), RGB(0), c.g));
        lo = Vec3(-0.6), hi = Vec3(0.6);
        sigmaT = 10.0;
        d.camera = camera(Vec3(0.3, 0.2, 3.0), Vec3(0.0), 26.0, kRes, kRes);
        break;
    case Medium::Fireball:
        d.volumes.push_back(volumeDesc(sample("fireball.vdb"), RGB(0), RGB(0), c.g));
        setColorEmission(d.volumes.back(), "flame", RGB(4.0, 2.0, 0.6), 1.0);
        lo = Vec3(-0.81, -0.96, -0.84), hi = Vec3(0.86, 1.31, 0.84);
        sigmaT = 6.0;
        d.camera = camera(Vec3(0.0, 0.2, 4.2), Vec3(0.0, 0.17, 0.0), 36.0, kRes, kRes);
        break;
    case Medium::Smoke:
        d.volumes.push_back(volumeDesc(sharedVdb("blender_fire_b/fluid_data_0040.vdb"), RGB(0), RGB(0), c.g));
        lo = Vec3(0.93, 0.88, 0.03), hi = Vec3(3.03, 3.08, 3.93);
        up = Vec3(0, 0, 1);
        sigmaT = 20.0;
        d.camera = camera(Vec3(2.0, -5.0, 2.0), Vec3(2.0, 1.975, 2.0), 44.0, kRes, kRes, up);
        break;
    }
    d.volumes.back().sigmaS = RGB(sigmaT * c.albedo);
    d.volumes.back().sigmaA = RGB(sigmaT * (1.0 - c.albedo));
    d.lights = lightsFor(c.lights, lo, hi, up);
    return d;
}

/// The medium's light per pixel (the mean of R, G, B of direct + indirect + emission).
std::vector<double> mediumLight(const Image &img) {
    std::vector<double> v(size_t(img.width) * img.height, 0.0);
    for (const char *layer : {"direct", "indirect", "emission"})
        for (const char *ch : {".R", ".G", ".B"}) {
            const std::vector<float> &a = img.aovs.at(std::string(layer) + ch);
            for (size_t i = 0; i < v.size(); ++i) v[i] += a[i] / 3.0;
        }
    return v;
}

/// Per pixel mean and variance of the mean over the renders of one integrator.
struct PixelStats {
    std::vector<double> mean, varOfMean;
};

PixelStats renderSeeds(const SceneDesc &base, RenderSettings::Integrator integrator, int seeds,
                       uint64_t firstSeed, int spp) {
    const size_t n = size_t(kRes) * kRes;
    std::vector<double> sum(n, 0.0), sum2(n, 0.0);
    for (int s = 0; s < seeds; ++s) {
        SceneDesc d = base;
        d.render.integrator = integrator;
        d.render.seed = firstSeed + uint64_t(s);
        if (spp > 0) d.render.spp = spp;
        const std::vector<double> v = mediumLight(TestRenderer(d).render());
        for (size_t i = 0; i < n; ++i) {
            EXPECT_TRUE(std::isfinite(v[i])) << "pixel " << i;
            sum[i] += v[i];
            sum2[i] += v[i] * v[i];
        }
    }
    PixelStats out;
    out.mean.resize(n);
    out.varOfMean.resize(n);
    for (size_t i = 0; i < n; ++i) {
        out.mean[i] = sum[i] / seeds;
        const double var = seeds > 1 ? std::max(0.0, (sum2[i] - seeds * out.mean[i] * out.mean[i]) / (seeds - 1)) : 0.0;
        out.varOfMean[i] = var / seeds;
    }
    return out;
}

/// Each pixel's variance replaced by the mean over its 3 × 3 neighbourhood (inside the image).
std::vector<double> pooled(const std::vector<double> &var) {
    std::vector<double> out(var.size(), 0.0);
    for (int y = 0; y < kRes; ++y)
        for (int x = 0; x < kRes; ++x) {
            double s = 0;
            int m = 0;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= kRes || yy >= kRes) continue;
                    s += var[size_t(yy) * kRes + xx];
                    ++m;
                }
            out[size_t(y) * kRes + x] = s / m;
        }
    return out;
}

class LightMatrix : public testing::TestWithParam<MatrixCase> {};

}  // namespace

TEST_P(LightMatrix, PhotonAtItsDefaultsAgreesWithThePathTracer) {
    const MatrixCase c = GetParam();
    if (c.medium == Medium::Smoke) REQUIRE_SHARED();
    const SceneDesc d = matrixScene(c);
    // Under AddressSanitizer (several times slower) the memory checks are the point: the cases
    // with a light or medium of their own (spot, quad, invisible sky, emission, a real cache),
    // one seed each, 100k photons, 8 and 256 spp, and the mean within 8% (three of its standard
    // deviations there: 2,048 camera samples).
    const bool full = !builtWithAddressSanitizer();
    if (!full && !c.underSanitizer) GTEST_SKIP() << "the Release build runs it; its light paths run under ASan in the other cases";
    SceneDesc photonScene = d;
    if (!full) photonScene.render.photons = 100000;
    const PixelStats photon =
        renderSeeds(photonScene, RenderSettings::Integrator::Photon, full ? kSeeds : 1, 0,
                    full ? kPhotonSpp * c.sampleScale : 8);
    const PixelStats path =
        renderSeeds(d, RenderSettings::Integrator::Path, full ? kSeeds : 1, 1000, full ? kPathSpp * c.sampleScale : 256);

    const size_t n = photon.mean.size();
    double sumPhoton = 0, sumPath = 0, varPhotonSum = 0, varPathSum = 0;
    for (size_t i = 0; i < n; ++i) {
        sumPhoton += photon.mean[i];
        sumPath += path.mean[i];
        varPhotonSum += photon.varOfMean[i];
        varPathSum += path.varOfMean[i];
    }
    const double varSum = varPhotonSum + varPathSum;
    ASSERT_GT(sumPath, 0.0) << c.name << ": the medium is lit";
    const double ratio = sumPhoton / sumPath;
    const double ratioError = std::sqrt(varSum) / sumPath;
    std::cout << "[ matrix ] " << c.name << ": photon / path " << ratio << " +- " << ratioError << " (photon "
              << std::sqrt(varPhotonSum) / sumPath << ", path " << std::sqrt(varPathSum) / sumPath << ")";
    if (!full) {
        std::cout << " (reduced run)\n";
        EXPECT_NEAR(ratio, 1.0, 0.08) << c.name;
        return;
    }
    const std::vector<double> varPhoton = pooled(photon.varOfMean), varPath = pooled(path.varOfMean);
    double d2 = 0, v2 = 0, worst = 0;
    int worstPixel = -1;
    for (size_t i = 0; i < n; ++i) {
        const double diff = photon.mean[i] - path.mean[i];
        const double var = varPhoton[i] + varPath[i];
        d2 += diff * diff;
        v2 += var;
        if (var > 0) {
            const double z = std::abs(diff) / std::sqrt(var);
            if (z > worst) worst = z, worstPixel = int(i);
        } else if (diff != 0) {
            ADD_FAILURE() << c.name << ": pixel " << i << " differs by " << diff << " where neither has noise";
        }
    }
    const double chi = v2 > 0 ? d2 / v2 : 0.0;
    std::cout << ", sum d^2 / sum var " << chi << ", worst pixel " << worstPixel << " at " << worst << " sd\n";
    EXPECT_LT(ratioError, 0.005) << c.name << ": too noisy to tell a 2% bias";
    EXPECT_NEAR(ratio, 1.0, 0.01) << c.name << ": means";
    EXPECT_LT(chi, 1.6) << c.name << ": the pixels' errors are more than their noise explains";
    EXPECT_LT(worst, 5.5) << c.name << ": pixel " << worstPixel;
}

INSTANTIATE_TEST_SUITE_P(
    Lights, LightMatrix,
    testing::Values(MatrixCase{"cloud_sun", Medium::Cloud, Lights::Sun},
                    MatrixCase{"cloud_spot_albedo_0_9", Medium::Cloud, Lights::Spot, 0.9, 0.6, true},
                    MatrixCase{"cloud_quad_albedo_1", Medium::Cloud, Lights::Quad, 1.0, 0.6, true},
                    MatrixCase{"cloud_sky_hidden", Medium::Cloud, Lights::SkyHidden, 0.99, 0.6, true},
                    MatrixCase{"cloud_point_sky", Medium::Cloud, Lights::PointSky},
                    MatrixCase{"fireball_emission", Medium::Fireball, Lights::Emission, 0.9, 0.3, true, 2},
                    MatrixCase{"smoke_point_sky", Medium::Smoke, Lights::PointSky, 0.99, 0.6, true}),
    [](const testing::TestParamInfo<MatrixCase> &i) { return std::string(i.param.name); });

INSTANTIATE_TEST_SUITE_P(
    Media, LightMatrix,
    testing::Values(MatrixCase{"cloud_albedo_0_5_sky_hidden", Medium::Cloud, Lights::SkyHidden, 0.5, 0.6},
                    MatrixCase{"cloud_g_minus_0_6_sun", Medium::Cloud, Lights::Sun, 0.99, -0.6},
                    MatrixCase{"sphere_sun", Medium::Sphere, Lights::Sun}),
    [](const testing::TestParamInfo<MatrixCase> &i) { return std::string(i.param.name); });
