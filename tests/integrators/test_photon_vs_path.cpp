// The photon integrator against the unbiased path tracer on a small multiple-scattering scene:
// a smooth heterogeneous blob (density 1 − r²/R², optical depth 5 through its centre, albedo
// 0.9, HG g = 0.3) lit by a directional light and a dim visible environment, 24×24 pixels.
//
// Tolerances (image over R, G, B):
//   full transport:  relMSE = mean((x − ref)² / (ref² + 0.01)) < 0.02, image means within 3%;
//   single scatter:  the photon integrator without photons against the path tracer stopped
//                    after one scattering event: relMSE < 0.005, means within 1%.
// Measured (Release, seed 0; path 256 spp, photon 16 spp, 5e5 photons emitted, k 64), final
// gather (the default) and, before it, the plain gather (the tests ask for the photons those
// stored: 168k, 26.6k with the point and quad lights, 475k emissive; render.photons counts
// stored photons):
//                         final gather            plain gather
//   full transport        relMSE 0.0017, 1.003    0.0019, 1.005   (mean ratio photon/path)
//   single scatter        relMSE 0.00049, 0.9998  (no photons: the same)
//   point + quad lights   relMSE 0.0011, 1.004    0.0012, 1.019
//   emissive, no lights   relMSE 0.0016, 0.994    0.0016, 1.001
// (Both sit near the path reference's own noise at 256 spp; test_convergence.cpp shows the gap.)
#include "integrators/photon_integrator.h"
#include "io/read_sandbox.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <iostream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 24;
constexpr double kVoxel = 1.0 / 24;
constexpr double kRadius = 0.5;
constexpr double kTau = 5.0, kAlbedo = 0.9;

class PhotonVsPath : public testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir();
        vdb_ = dir_->file("blob.vdb");
        writeVdb(vdb_, {makeBlobGrid("density", kN, kVoxel, kRadius)});
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
    }

    static SceneDesc scene() {
        // ∫(1 − x²/R²)dx over the diameter is 4R/3, so σ_t = τ·3/(4R).
        const double sigmaT = kTau * 3.0 / (4.0 * kRadius);
        SceneDesc d;
        d.camera = camera(Vec3(0.2, 0.3, 3), Vec3(0, 0, 0), 25.0, 24, 24);
        d.volumes.push_back(volumeDesc(vdb_, RGB(sigmaT * (1 - kAlbedo)), RGB(sigmaT * kAlbedo), 0.3));
        d.lights.push_back(directionalLight(Vec3(-0.5, -1.0, -0.3), RGB(3.0, 2.8, 2.5)));
        d.lights.push_back(environmentLight(RGB(0.1, 0.12, 0.15), /*visible=*/true));
        return d;
    }

    static TempDir *dir_;
    static std::string vdb_;
};
TempDir *PhotonVsPath::dir_ = nullptr;
std::string PhotonVsPath::vdb_;

double meanOf(const Image &img) { return imageStats(img).mean; }

/// The AOVs add up to the beauty: L = direct + indirect + emission + background·transmittance.
void expectAovsAddUp(const Image &img, const char *label) {
    int bad = 0;
    for (size_t i = 0; i < size_t(img.width) * img.height; ++i)
        for (int c = 0; c < 3; ++c) {
            const char *ch[] = {".R", ".G", ".B"};
            auto aov = [&](const char *layer) { return double(img.aovs.at(std::string(layer) + ch[c])[i]); };
            const double sum = aov("direct") + aov("indirect") + aov("emission") +
                               aov("background") * aov("transmittance");
            const double L = img.rgba[i * 4 + size_t(c)];
            if (std::abs(sum - L) > 1e-5 * (1 + std::abs(L)) && ++bad <= 3)
                ADD_FAILURE() << label << ": pixel " << i << " channel " << c << ": beauty " << L
                              << " but the AOVs add up to " << sum;
        }
    EXPECT_EQ(bad, 0) << label;
}

/// Renders `desc` with both integrators (path: pathSpp; photon: 16 spp, `photons` photons,
/// k = 64) and returns relMSE and the ratio of the image means.
struct Agreement {
    double relMSE, meanRatio, meanPath;
};
/// Under AddressSanitizer (~10× slower; the emissive case took 32 s there) a quarter of the
/// samples and photons: relMSE then ~4× the Release runs' 0.0012–0.0016, still well inside the
/// bounds of 0.02.
/// (The point and quad lights' case keeps all of them: at a quarter its mean ratio read 1.046.)
int sanitizerShare() { return builtWithAddressSanitizer() ? 4 : 1; }

Agreement compare(const SceneDesc &desc, int pathSpp, long long photons, const char *label,
                  int share = sanitizerShare()) {
    SceneDesc pathDesc = withIntegrator(desc, RenderSettings::Integrator::Path);
    pathDesc.render.spp = pathSpp / share;
    const Image ref = TestRenderer(pathDesc).render();
    SceneDesc photonDesc = withIntegrator(desc, RenderSettings::Integrator::Photon);
    photonDesc.render.spp = 16 / share;
    photonDesc.render.photons = photons / share;
    photonDesc.render.gatherK = 64;
    TestRenderer photon(photonDesc);
    EXPECT_NE(photon.photonMap(), nullptr) << label;
    const Image img = photon.render();
    const Agreement a{relMSE(img, ref), meanOf(img) / meanOf(ref), meanOf(ref)};
    std::cout << "[ p-vs-p   ] " << label << ": relMSE " << a.relMSE << ", mean ratio " << a.meanRatio
              << " (path mean " << a.meanPath << ")" << std::endl;
    return a;
}

}  // namespace

TEST_F(PhotonVsPath, FullTransportAgrees) {
    SceneDesc pathDesc = withIntegrator(scene(), RenderSettings::Integrator::Path);
    pathDesc.render.spp = 256 / sanitizerShare();
    const Image ref = TestRenderer(pathDesc).render();

    SceneDesc photonDesc = withIntegrator(scene(), RenderSettings::Integrator::Photon);
    photonDesc.render.spp = 16 / sanitizerShare();
    photonDesc.render.photons = 168000 / sanitizerShare();  // stored: what 500000 emitted stored
    photonDesc.render.gatherK = 64;
    TestRenderer photon(photonDesc);
    ASSERT_NE(photon.photonMap(), nullptr);
    const Image img = photon.render();

    expectAovsAddUp(ref, "path");
    expectAovsAddUp(img, "photon");
    const double e = relMSE(img, ref), m = meanOf(img), mRef = meanOf(ref);
    std::cout << "[ p-vs-p   ] full transport: relMSE " << e << ", mean photon " << m << " path " << mRef
              << " (ratio " << m / mRef << ")" << std::endl;
    // Sanity: the scene is lit and multiple scattering matters (indirect vs direct AOVs).
    double direct = 0, indirect = 0;
    for (float v : ref.aovs.at("direct.G")) direct += v;
    for (float v : ref.aovs.at("indirect.G")) indirect += v;
    std::cout << "[ p-vs-p   ] path indirect / direct = " << indirect / direct << std::endl;
    EXPECT_GT(indirect, 0.3 * direct);
    EXPECT_LT(e, 0.02);                  // measured 0.0021
    EXPECT_NEAR(m / mRef, 1.0, 0.03);    // measured 1.006
}

TEST_F(PhotonVsPath, SingleScatterAgreesWithoutPhotons) {
    SceneDesc pathDesc = withIntegrator(scene(), RenderSettings::Integrator::Path);
    pathDesc.render.spp = 256;
    pathDesc.render.maxBounces = 1;  // one scattering event: NEE there, then stop
    const Image ref = TestRenderer(pathDesc).render();

    SceneDesc photonDesc = withIntegrator(scene(), RenderSettings::Integrator::Photon);
    photonDesc.render.spp = 16;
    photonDesc.render.photons = 0;  // no pass 1: direct light (single scattering) only
    TestRenderer photon(photonDesc);
    ASSERT_EQ(photon.photonMap(), nullptr);
    const Image img = photon.render();

    const double e = relMSE(img, ref), m = meanOf(img), mRef = meanOf(ref);
    std::cout << "[ p-vs-p   ] single scatter: relMSE " << e << ", mean photon " << m << " path " << mRef
              << " (ratio " << m / mRef << ")" << std::endl;
    EXPECT_LT(e, 0.005);                 // measured 0.00052
    EXPECT_NEAR(m / mRef, 1.0, 0.01);    // measured 0.9996
}

TEST_F(PhotonVsPath, PointAndQuadLightsAgree) {
    // The same blob lit by a point light beside it and a quad light above it (no environment):
    // exercises those lights' photon emission and shadow rays of finite length.
    SceneDesc d = scene();
    d.lights.clear();
    d.lights.push_back(pointLight(Vec3(0.8, 0.7, 0.6), RGB(1.5, 1.2, 1.0)));
    d.lights.push_back(quadLight(Vec3(-0.5, 1.2, -0.5), Vec3(1, 0, 0), Vec3(0, 0, 1), RGB(1.0), false));
    const Agreement a = compare(d, 256, 26600, "point + quad", 1);  // stored: what 500000 emitted stored
    EXPECT_GT(a.meanPath, 0.01);
    EXPECT_LT(a.relMSE, 0.02);
    EXPECT_NEAR(a.meanRatio, 1.0, 0.03);
}

TEST_F(PhotonVsPath, EmissiveScatteringMediumAgrees) {
    // Fire lighting its own smoke: the blob emits Le ∝ density and scatters (albedo 0.75),
    // no lights at all, so every photon comes from the volume emitter.
    SceneDesc d = scene();
    d.lights.clear();
    VolumeDesc &v = d.volumes[0];
    const double sigmaT = 4.0 * 3.0 / (4.0 * kRadius);  // τ = 4 through the centre
    v.sigmaA = RGB(0.25 * sigmaT);
    v.sigmaS = RGB(0.75 * sigmaT);
    setColorEmission(v, "density", RGB(1.0, 0.5, 0.2), 2.0);
    const Agreement a = compare(d, 256, 475000, "emissive");  // stored: what 500000 emitted stored
    EXPECT_GT(a.meanPath, 0.01);
    EXPECT_LT(a.relMSE, 0.02);
    EXPECT_NEAR(a.meanRatio, 1.0, 0.03);
}

TEST_F(PhotonVsPath, FinalGatherWithDirectLightFromPhotonsAgrees) {
    // render.final_gather_direct "photons": the far end of each final-gather ray reads all of its
    // light, first scatterings included, from the map (through the radiance cache, auto-on at
    // g = 0.3) instead of a shadow ray per light plus the map's indirect part.
    SceneDesc d = scene();
    d.render.finalGatherDirectByPhotons = true;
    // Stored: what 500000 emitted stored.
    const Agreement a = compare(d, 256, 229000, "final gather, direct from photons");
    EXPECT_LT(a.relMSE, 0.02);
    EXPECT_NEAR(a.meanRatio, 1.0, 0.03);
    // The map holds the first scatterings: more photons stored a photon emitted than with
    // shadow rays there, so the same budget emits fewer (what 20000 emitted stored either way).
    SceneDesc p = withIntegrator(d, RenderSettings::Integrator::Photon);
    p.render.photons = 8930;
    SceneDesc q = p;
    q.render.finalGatherDirectByPhotons = false;
    q.render.photons = 5100;
    const TestRenderer withFirst(p), without(q);
    ASSERT_NE(withFirst.photonMap(), nullptr);
    ASSERT_NE(without.photonMap(), nullptr);
    const PhotonPassStats &a1 = withFirst.photonStats(), &a0 = without.photonStats();
    EXPECT_GT(double(a1.stored) / double(a1.emitted), 1.3 * double(a0.stored) / double(a0.emitted));
    const auto *pi = dynamic_cast<const PhotonIntegrator *>(&withFirst.integrator());
    ASSERT_NE(pi, nullptr);
    EXPECT_NE(pi->radianceCache(), nullptr);
}
