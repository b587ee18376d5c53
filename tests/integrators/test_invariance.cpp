// Invariance of the image under a change of units and a change of origin.
//
// Scaling: every length × s (camera position and target, the volume's transform, i.e. its voxel
// size, a point light's position) and every coefficient × 1/s (sigma_a, sigma_s) leaves optical
// depths, and so the image, unchanged; a point light's intensity × s² keeps its irradiance
// I/r² (directional and environment lights need nothing). Translating: every position + o.
//
// Both integrators draw the same random numbers for the same seed (streams keyed by pixel and
// sample, photon index), and every distance the free-flight routine draws scales with s, so the
// transformed render follows the same paths up to rounding. Rounding differs except for s a
// power of two, where every product is exact; a comparison that flips (t ≥ t1 at a cell boundary,
// a roulette) makes that one sample diverge. So each comparison is against the noise of the
// image itself: relMSE(transformed, original) must stay below a small fraction of
// relMSE(seed 1, seed 0) (two independent renders of the original); measured values are printed
// as "[ invariance ]" lines and quoted by each test.
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 24;
constexpr double kVoxel = 1.0 / 24;
constexpr double kRadius = 0.5;
constexpr int kRes = 16;

/// The blob of test_photon_vs_path.cpp (optical depth 4 through the centre, albedo 0.85, g 0.3)
/// lit by a directional light, a point light beside it and a dim sky; every length × s, every
/// position + offset.
SceneDesc blobScene(const std::string &vdb, RenderSettings::Integrator integrator, double s,
                    const Vec3 &offset) {
    const double sigmaT = 4.0 * 3.0 / (4.0 * kRadius) / s;
    SceneDesc d;
    d.camera = camera(Vec3(0.2, 0.3, 3) * s + offset, Vec3(0, 0, 0) * s + offset, 25.0, kRes, kRes);
    VolumeDesc v = volumeDesc(vdb, RGB(sigmaT * 0.15), RGB(sigmaT * 0.85), 0.3);
    v.transform = std::array<double, 16>{s, 0, 0, offset.x(), 0, s, 0, offset.y(),
                                         0, 0, s, offset.z(), 0, 0, 0, 1};
    d.volumes.push_back(v);
    d.lights.push_back(directionalLight(Vec3(-0.5, -1.0, -0.3), RGB(2.0, 1.8, 1.6)));
    d.lights.push_back(pointLight(Vec3(0.9, 0.4, 0.5) * s + offset, RGB(0.6, 0.5, 0.4) * (s * s)));
    d.lights.push_back(environmentLight(RGB(0.1, 0.12, 0.15), /*visible=*/true));
    d.render.integrator = integrator;
    if (integrator == RenderSettings::Integrator::Path) {
        d.render.spp = 16;
    } else {
        d.render.spp = 4;
        d.render.photons = 5440;  // stored: what 50000 emitted stored
    }
    return d;
}

class Invariance : public testing::Test {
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

    static Image render(RenderSettings::Integrator integrator, double s, const Vec3 &offset,
                        uint64_t seed = 0) {
        SceneDesc d = blobScene(vdb_, integrator, s, offset);
        d.render.seed = seed;
        return TestRenderer(d).render();
    }

    static TempDir *dir_;
    static std::string vdb_;
};
TempDir *Invariance::dir_ = nullptr;
std::string Invariance::vdb_;

/// Largest |a − b| / (|b| + 0.01) over pixels and channels.
double maxRelDiff(const Image &a, const Image &b) {
    double m = 0;
    for (size_t i = 0; i < a.rgba.size(); ++i)
        if (i % 4 != 3) m = std::max(m, std::abs(double(a.rgba[i]) - b.rgba[i]) / (std::abs(b.rgba[i]) + 0.01));
    return m;
}

struct Comparison {
    double relMSE, noise, maxRel, meanRatio;
};
Comparison compare(const char *label, const Image &img, const Image &ref, const Image &otherSeed) {
    Comparison c{relMSE(img, ref), relMSE(otherSeed, ref), maxRelDiff(img, ref),
                 imageStats(img).mean / imageStats(ref).mean};
    std::cout << "[ invariance ] " << label << ": relMSE to the original " << c.relMSE
              << " (noise: another seed " << c.noise << "), max relative difference " << c.maxRel
              << ", mean ratio " << c.meanRatio << std::endl;
    return c;
}

const Vec3 kNoOffset(0, 0, 0);

}  // namespace

TEST_F(Invariance, PathTracerScale) {
    // Measured: the renders are float-identical to the original for s = 8, 0.3 and 1000.
    const auto path = RenderSettings::Integrator::Path;
    const Image ref = render(path, 1.0, kNoOffset), other = render(path, 1.0, kNoOffset, 1);
    EXPECT_GT(imageStats(ref).mean, 0.02) << "the scene is lit";
    for (double s : {8.0, 0.3, 1000.0}) {
        const std::string label = "path, s = " + std::to_string(s);
        const Comparison c = compare(label.c_str(), render(path, s, kNoOffset), ref, other);
        EXPECT_LT(c.maxRel, 1e-4) << label;
    }
}

TEST_F(Invariance, PhotonIntegratorScale) {
    // Measured: float-identical for s = 8. For s = 0.3 / 1000 the max relative pixel difference
    // is 1.1e-4 / 9.0e-5 (relMSE 3e-10 against a seed-to-seed noise of 3.0e-3); with the plain
    // gather 3.3e-4 / 2.5e-4. It was 1.1e-7 / 1.3e-7 before the 20-byte, Morton-sorted photons
    // (photon.h, photon_map.cpp): not yet pinned down; the likely cause is the Morton order of
    // the float positions, which differs between scales and with it the order in which FLANN
    // meets, and ties, photons at equal distance. With the 18-byte photons (5-bit power
    // mantissas, 1/32 rather than 1/256 of the largest channel) a power scaled by a factor other
    // than a power of two is dithered onto another grid: s = 0.3 / 1000 give 1.8e-3 / 7.6e-4
    // (relMSE 3.2e-8 / 1.0e-8 against the noise's 3.0e-3), s = 8 stays float-identical.
    // Bound: 5e-3, still 10^-5 of the noise in MSE.
    const auto photon = RenderSettings::Integrator::Photon;
    const Image ref = render(photon, 1.0, kNoOffset), other = render(photon, 1.0, kNoOffset, 1);
    for (double s : {8.0, 0.3, 1000.0}) {
        const std::string label = "photon, s = " + std::to_string(s);
        const Comparison c = compare(label.c_str(), render(photon, s, kNoOffset), ref, other);
        EXPECT_LT(c.maxRel, 5e-3) << label;
    }
}

TEST_F(Invariance, PathTracerFarFromOrigin) {
    // Everything is double: measured float-identical to the original.
    const auto path = RenderSettings::Integrator::Path;
    const Image ref = render(path, 1.0, kNoOffset), other = render(path, 1.0, kNoOffset, 1);
    for (const Vec3 &o : {Vec3(1e5, -1e5, 1e5), Vec3(1e5, 0, 0)}) {
        const Comparison c = compare("path, offset 1e5", render(path, 1.0, o), ref, other);
        EXPECT_LT(c.maxRel, 1e-4);
    }
}

TEST_F(Invariance, PhotonIntegratorFarFromOrigin) {
    // Photons are stored relative to the media's centre (photonOrigin()), so moving the scene
    // changes only rounding. Tolerance: relMSE to the original below 5% of the seed-to-seed
    // noise, mean within 0.2%. Measured: relMSE 7e-18 (max relative pixel difference 8e-8); it was
    // 5.2e-5 with float world positions (pixels up to 5% off).
    const auto photon = RenderSettings::Integrator::Photon;
    const Image ref = render(photon, 1.0, kNoOffset), other = render(photon, 1.0, kNoOffset, 1);
    for (const Vec3 &o : {Vec3(1e5, -1e5, 1e5), Vec3(1e5, 0, 0)}) {
        const Comparison c = compare("photon, offset 1e5", render(photon, 1.0, o), ref, other);
        EXPECT_LT(c.relMSE, 0.05 * c.noise);
        EXPECT_NEAR(c.meanRatio, 1.0, 2e-3);
    }
}

TEST_F(Invariance, PhotonMarcherWithoutPhotonsFarFromOriginSmallScene) {
    // The same scene 5 cm across (s = 0.05) at 1e5, without a photon map: pass 2 alone (march,
    // shadow rays, sky) is double throughout and float-identical to the scene at the origin.
    // Together with the test below this puts the far-from-origin error in the photon map.
    const auto photon = RenderSettings::Integrator::Photon;
    auto noPhotons = [&](const Vec3 &o) {
        SceneDesc d = blobScene(vdb_, photon, 0.05, o);
        d.render.photons = 0;
        return TestRenderer(d).render();
    };
    const Image ref = noPhotons(kNoOffset);
    const Comparison c = compare("photon, no photon map, s = 0.05, offset 1e5",
                                 noPhotons(Vec3(1e5, -1e5, 1e5)), ref, ref);
    EXPECT_LT(c.maxRel, 1e-4);
}

TEST_F(Invariance, PhotonIntegratorFarFromOriginSmallScene) {
    // Was a bug: photon positions were float world coordinates, and at |x| ≈ 1e5 floats are
    // 2^-7 ≈ 0.0078 apart, so every photon and every gather point snapped to a 7.8 mm lattice:
    // this blob 5 cm across (s = 0.05: voxels of 2 mm) rendered 19% too dark at 1e5, pixels off
    // by up to 65% (relMSE 0.054, 20× the seed-to-seed noise). Photons are now stored relative
    // to the centre of the media bounds (photonOrigin(), src/photons/photon.h), and query points
    // are made relative in double before the conversion to float.
    const auto photon = RenderSettings::Integrator::Photon;
    const double s = 0.05;
    const Image ref = render(photon, s, kNoOffset), other = render(photon, s, kNoOffset, 1);
    const Comparison c = compare("photon, s = 0.05, offset 1e5", render(photon, s, Vec3(1e5, -1e5, 1e5)),
                                 ref, other);
    EXPECT_LT(c.relMSE, 0.05 * c.noise);
    EXPECT_NEAR(c.meanRatio, 1.0, 2e-3);
}
