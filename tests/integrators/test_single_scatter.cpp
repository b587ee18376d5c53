// Single scattering in a homogeneous slab lit by a directional light, against a numerical
// integral computed here from the grid's exact trilinear density profile (not by the renderer).
//
// The slab is one unit thick along x (256 voxels of 1/256) and 5 units wide across (40 voxels of
// 1/8), centred on the origin; σ_a, σ_s are chromatic, albedo < 1, HG phase with g ≠ 0. Camera
// rays cross the middle of the slab, one along −x and one 20° off it, and every light path back
// to the slab's face stays inside the lateral plateau, so along x alone the density is
//     ρ(x) = h(i),  i = (x − x₀)/Δx the index coordinate, h the trilinear hat profile
//     (0 outside [−1, n], linear ramps over [−1, 0] and [n−1, n], 1 in between),
// and every optical depth is σ_t·Δx·|H(i₁) − H(i₀)|/|ω_x| with H = ∫h (piecewise quadratic).
// Single scattering towards the camera (dOut = −ω) from a light travelling along ℓ is
//     L = E·p(ℓ·dOut)·σ_s·Δx/|ω_x| ∫ h(u) e^{−a|H(u)−H_cam|} e^{−b|H(u)−H_light|} du,
//     a = σ_t·Δx/|ω_x|, b = σ_t·Δx/|ℓ_x|,
// integrated by adaptive Simpson piece by piece (kinks at −1, 0, n−1, n) to 1e-13. The ideal slab's
// closed form (no fringe) differs from it by < 1% and is checked too, loosely, as a sanity check of
// the integral itself.
//
// What is compared (evalRay: independent estimates of L along one ray; three light geometries
// × two camera rays × RGB):
//   path tracer, max_bounces 1 (one scattering event, NEE there, stop), 80000 samples: within 4
//       standard errors, and the standard error below 1.2% of L so that the check is tight;
//   photon integrator without photons (direct light by shadow rays = single scattering), 1024
//       samples: within 4 standard errors + 0.1% (marcher: one jittered sample per 1/256 step;
//       its σ_t is exact on the plateau, the fringe is 1/256 of the path);
//   photon integrator with a photon map (20000 photons, a fourth geometry): its `direct` AOV is
//       still single scattering, within 4 standard errors (of L) + 0.1%.
// Measured (Release, 2 cores): path within −0.56% … +0.72% (≤ 1.3σ, stderr 0.2–1.1%); photon
// within −0.18% … +1.6% (≤ 2.6σ, stderr 0.3–0.7%: the shadow rays are Russian-rouletted per
// step); with the photon map, direct −0.5% (≤ 1.4σ). With 1e6 path samples / 4096 photon samples
// per ray all of them are within ±0.4% (≤ 1.7σ), so neither integrator has a bias above ~0.2%.
// The numbers are printed as "[ single   ]" lines.
#include "io/read_sandbox.h"
#include "support/stats.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

const openvdb::Coord kDims(256, 40, 40);
const Vec3 kVoxel(1.0 / 256, 1.0 / 8, 1.0 / 8);
constexpr int kNx = 256;
// Slab coefficients per unit density (grid value 1): τ across = σ_t·1 = (0.7, 1.0, 2.0).
const RGB kSigmaA(0.3, 0.1, 0.4);
const RGB kSigmaS(0.4, 0.9, 1.6);
const RGB kIrradiance(2.0, 1.5, 1.0);

/// The trilinear hat profile of a constant box of n voxels along one axis, in index units.
double hatProfile(double i) {
    if (i <= -1.0 || i >= kNx) return 0.0;
    if (i < 0.0) return i + 1.0;
    if (i > kNx - 1) return kNx - i;
    return 1.0;
}
/// H(i) = ∫_{−∞}^{i} h.
double hatIntegral(double i) {
    if (i <= -1.0) return 0.0;
    if (i < 0.0) return 0.5 * (i + 1) * (i + 1);
    if (i <= kNx - 1) return 0.5 + i;
    if (i < kNx) return kNx - 0.5 * (kNx - i) * (kNx - i);
    return kNx;
}
/// World x of index coordinate i along x (the box is centred on the origin).
double indexOfX(double x) { return x / kVoxel.x() + 0.5 * (kNx - 1); }

struct Geometry {
    Vec3 lightDir;   ///< direction the light travels
    double g;
    const char *name;
};

/// Single-scattered radiance along `ray` (origin outside the slab on the +x side or the −x side,
/// crossing the slab's plateau), channel by channel, by numerical integration.
RGB singleScatterIntegral(const Ray &ray, const Geometry &geo) {
    const Vec3 w = ray.dir, l = geo.lightDir.unit();
    const double cosT = l.dot(-w);
    const double phase = hgPdf(geo.g, cosT);
    const double hCam = hatIntegral(indexOfX(ray.org.x()));  // H where the camera ray starts
    const double hLight = -l.x() > 0 ? double(kNx) : 0.0;   // the face the light enters by
    RGB L;
    for (int c = 0; c < 3; ++c) {
        const double st = kSigmaA[c] + kSigmaS[c];
        const double a = st * kVoxel.x() / std::abs(w.x()), b = st * kVoxel.x() / std::abs(l.x());
        const auto f = [&](double u) {
            const double H = hatIntegral(u);
            return hatProfile(u) * std::exp(-a * std::abs(H - hCam) - b * std::abs(H - hLight));
        };
        double sum = 0;
        const double knots[] = {-1.0, 0.0, double(kNx - 1), double(kNx)};
        for (int k = 0; k < 3; ++k) sum += integrate(f, knots[k], knots[k + 1], 1e-13);
        L[c] = kIrradiance[c] * phase * kSigmaS[c] * kVoxel.x() / std::abs(w.x()) * sum;
    }
    return L;
}

/// The same for an ideal slab of thickness d = n·Δx with sharp faces (no trilinear fringe).
RGB idealSlabClosedForm(const Ray &ray, const Geometry &geo) {
    const Vec3 w = ray.dir, l = geo.lightDir.unit();
    const double phase = hgPdf(geo.g, l.dot(-w));
    const double d = kNx * kVoxel.x(), mu = std::abs(w.x()), muL = std::abs(l.x());
    // Light from the camera's side (reflection) or the far side (transmission).
    const bool reflection = (ray.org.x() > 0) == (l.x() < 0);
    RGB L;
    for (int c = 0; c < 3; ++c) {
        const double st = kSigmaA[c] + kSigmaS[c];
        const double pre = kIrradiance[c] * phase * kSigmaS[c] / mu;
        if (reflection) {
            const double k = st * (1 / mu + 1 / muL);
            L[c] = pre * -std::expm1(-k * d) / k;
        } else {
            const double k = st * (1 / mu - 1 / muL);  // ∫ e^{−σ s/μ} e^{−σ(d−s)/μ_l} ds
            const double e = std::exp(-st * d / muL);
            L[c] = pre * e * (std::abs(k) < 1e-12 ? d : -std::expm1(-k * d) / k);
        }
    }
    return L;
}

class SingleScatter : public testing::Test {
protected:
    static void SetUpTestSuite() {
        dir_ = new TempDir();
        vdb_ = dir_->file("slab.vdb");
        writeVdb(vdb_, {makeBoxGrid("density", kDims, kVoxel, 1.0f)});
    }
    static void TearDownTestSuite() {
        delete dir_;
        dir_ = nullptr;
    }

    static SceneDesc scene(const Geometry &geo, RenderSettings::Integrator integrator) {
        SceneDesc d;
        d.camera = camera(Vec3(3, 0, 0), Vec3(0, 0, 0), 1.0, 5, 5);
        d.volumes.push_back(volumeDesc(vdb_, kSigmaA, kSigmaS, geo.g));
        d.lights.push_back(directionalLight(geo.lightDir, kIrradiance));
        d.render.integrator = integrator;
        return d;
    }

    static TempDir *dir_;
    static std::string vdb_;
};
TempDir *SingleScatter::dir_ = nullptr;
std::string SingleScatter::vdb_;

Vec3 fromDegrees(double thetaDeg, bool towardsMinusX) {
    // A direction in the x–y plane at thetaDeg from the ∓x axis, tilted a little in z.
    const double t = thetaDeg * kPi / 180.0;
    const Vec3 v(towardsMinusX ? -std::cos(t) : std::cos(t), -std::sin(t), 0.1);
    return v.unit();
}

/// The geometries: light on the camera's side (back-scatter, g < 0 helps) or behind the slab
/// (forward scatter, g > 0), at several angles.
const Geometry kGeometries[] = {
    {fromDegrees(50, true), -0.4, "reflection 50deg g=-0.4"},
    {fromDegrees(60, true), 0.0, "reflection 60deg g=0"},
    {fromDegrees(45, false), 0.9, "transmission 45deg g=0.9"},
};
/// For the run with a photon map.
const Geometry kWithPhotons{fromDegrees(30, false), 0.6, "transmission 30deg g=0.6"};

/// Samples of the one-ray checks below: a quarter under AddressSanitizer (8–13 s a test there at
/// 1024; the bounds are in standard errors).
int oneRaySamples() { return builtWithAddressSanitizer() ? 256 : 1024; }

/// Camera rays through the slab centre: along −x, and 20° off it (in the x–z plane).
std::vector<Ray> cameraRays() {
    const double a = 20 * kPi / 180;
    const Vec3 oblique(-std::cos(a), 0.0, std::sin(a));
    return {{Vec3(3, 0, 0), Vec3(-1, 0, 0)}, {Vec3(0, 0, 0) - oblique * 3.0, oblique}};
}

void report(const char *integrator, const Geometry &geo, int ray, const RGB &expected,
            const RGB &mean, const RGB &se) {
    std::cout << "[ single   ] " << integrator << " " << geo.name << " ray " << ray << ":";
    for (int c = 0; c < 3; ++c)
        std::cout << " " << mean[c] << "/" << expected[c] << " (" << (mean[c] / expected[c] - 1) * 100
                  << "%, " << (mean[c] - expected[c]) / std::max(se[c], 1e-300) << " sigma)";
    std::cout << std::endl;
}

}  // namespace

TEST_F(SingleScatter, NumericalIntegralMatchesIdealSlab) {
    // The fringe changes the optical depths by O(Δx): within 1% of the sharp-faced slab. (A check
    // of the reference itself: a wrong sign or factor in it would show here.)
    for (const Geometry &geo : {kGeometries[0], kGeometries[1], kGeometries[2], kWithPhotons})
        for (const Ray &ray : cameraRays()) {
            const RGB num = singleScatterIntegral(ray, geo), ideal = idealSlabClosedForm(ray, geo);
            for (int c = 0; c < 3; ++c) {
                EXPECT_GT(num[c], 0.0);
                EXPECT_NEAR(num[c] / ideal[c], 1.0, 0.01) << geo.name << " channel " << c;
            }
        }
}

TEST_F(SingleScatter, PathTracerOneBounceMatchesIntegral) {
    for (const Geometry &geo : kGeometries) {
        SceneDesc d = scene(geo, RenderSettings::Integrator::Path);
        d.render.maxBounces = 1;
        TestRenderer r(d);
        const std::vector<Ray> rays = cameraRays();
        for (size_t i = 0; i < rays.size(); ++i) {
            const RGB expected = singleScatterIntegral(rays[i], geo);
            // Under AddressSanitizer (~10× slower: 16–26 s for this test at a quarter) an eighth
            // of the paths.
            const RayEstimate e = r.evalRay(rays[i], builtWithAddressSanitizer() ? 10000 : 80000);
            report("path  ", geo, int(i), expected, e.mean, e.stdError);
            for (int c = 0; c < 3; ++c) {
                EXPECT_NEAR(e.mean[c], expected[c], 4 * e.stdError[c])
                    << geo.name << " ray " << i << " channel " << c << ": stderr " << e.stdError[c];
                EXPECT_LT(e.stdError[c], (builtWithAddressSanitizer() ? 0.034 : 0.012) * expected[c])
                    << "the check should be tight";
                EXPECT_NEAR(e.direct[c], e.mean[c], 1e-12) << "single scattering is all direct";
            }
        }
    }
}

TEST_F(SingleScatter, PhotonMarcherDirectLightMatchesIntegral) {
    for (const Geometry &geo : kGeometries) {
        SceneDesc d = scene(geo, RenderSettings::Integrator::Photon);
        d.render.photons = 0;  // no pass 1: the march is single scattering only
        TestRenderer r(d);
        ASSERT_EQ(r.photonMap(), nullptr);
        const std::vector<Ray> rays = cameraRays();
        for (size_t i = 0; i < rays.size(); ++i) {
            const RGB expected = singleScatterIntegral(rays[i], geo);
            // Under AddressSanitizer (16–28 s for this test at a quarter) an eighth of the samples.
            const RayEstimate e = r.evalRay(rays[i], builtWithAddressSanitizer() ? 128 : 1024);
            report("photon", geo, int(i), expected, e.mean, e.stdError);
            for (int c = 0; c < 3; ++c)
                EXPECT_NEAR(e.mean[c], expected[c], 4 * e.stdError[c] + 1e-3 * expected[c])
                    << geo.name << " ray " << i << " channel " << c << ": stderr " << e.stdError[c];
        }
    }
}

TEST_F(SingleScatter, PhotonMarcherDirectAovIsSingleScatteringWithPhotons) {
    // With a photon map the march adds the photons' estimate as `indirect`; `direct` stays the
    // single-scattered light of the shadow rays.
    const Geometry &geo = kWithPhotons;
    SceneDesc d = scene(geo, RenderSettings::Integrator::Photon);
    d.render.photons = 4500;  // stored: what 20000 emitted stored
    TestRenderer r(d);
    ASSERT_NE(r.photonMap(), nullptr);
    ASSERT_GT(r.photonMap()->size(), 1000u);
    const Ray ray = cameraRays()[0];
    const RGB expected = singleScatterIntegral(ray, geo);
    const RayEstimate e = r.evalRay(ray, oneRaySamples());
    report("photon+map direct", geo, 0, expected, e.direct, e.stdError);
    for (int c = 0; c < 3; ++c) {
        // stdError is that of L = direct + indirect, a stand-in for the direct part's own.
        EXPECT_NEAR(e.direct[c], expected[c], 4 * e.stdError[c] + 1e-3 * expected[c]) << "channel " << c;
        EXPECT_GT(e.indirect[c], 0.05 * expected[c]) << "multiple scattering is there too";
    }
}

TEST_F(SingleScatter, SingleIntegratorSkipsThePhotonPassAndMatchesTheIntegral) {
    // `integrator: single` (the quick preview): no photon pass even with photons asked
    // for, no indirect light, and the single-scattering integral.
    const Geometry &geo = kWithPhotons;
    SceneDesc d = scene(geo, RenderSettings::Integrator::Single);
    d.render.photons = 20000;
    TestRenderer r(d);
    EXPECT_EQ(r.photonMap(), nullptr);
    EXPECT_FALSE(r.scene().runsPhotonPass(r.settings()));
    const Ray ray = cameraRays()[0];
    const RGB expected = singleScatterIntegral(ray, geo);
    const RayEstimate e = r.evalRay(ray, oneRaySamples());
    report("single", geo, 0, expected, e.mean, e.stdError);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(e.mean[c], expected[c], 4 * e.stdError[c] + 1e-3 * expected[c]) << "channel " << c;
        EXPECT_EQ(e.indirect[c], 0.0);
    }
}
