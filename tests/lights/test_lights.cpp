// Tests for lights/: photons carry the light's power (on average, and in the right directions;
// how aiming at prepare()'s bounds keeps the power they carry there: test_light_aiming.cpp),
// sampleLi gives the right incident light (point and spot: I·falloff/d²; quad: the analytic
// irradiance of a Lambertian polygon), the spot falloff is pbrt-v4's smoothstep in cos θ, and
// environment shadow rays follow the phase function.
#include "lights/directional_light.h"
#include "lights/environment_light.h"
#include "lights/point_light.h"
#include "lights/quad_light.h"
#include "lights/spot_light.h"
#include "support/stats.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbp;
using namespace vdbp::test;

namespace {

const Box3 kBounds{Vec3(-1, -0.5, -0.25), Vec3(1, 1.5, 0.75)};

std::unique_ptr<Light> make(const LightDesc &d, const Box3 &bounds = kBounds) {
    std::unique_ptr<Light> l = createLight(d);
    l->prepare(bounds);
    return l;
}

/// Mean and standard error of the photons' power over `n` emissions.
struct PowerEstimate {
    RGB mean, stdError;
};
PowerEstimate meanPhotonPower(const Light &l, int n, uint64_t seed) {
    RGB sum(0.0), sum2(0.0);
    for (int i = 0; i < n; ++i) {
        Rng rng(seed, uint64_t(i));
        const PhotonEmission e = l.emitPhoton(rng);
        EXPECT_NEAR(e.ray.dir.length(), 1.0, 1e-9);
        sum += e.power;
        sum2 += e.power * e.power;
    }
    PowerEstimate p;
    p.mean = sum / n;
    for (int c = 0; c < 3; ++c)
        p.stdError[c] = std::sqrt(std::max(0.0, sum2[c] / n - p.mean[c] * p.mean[c]) / (n - 1));
    return p;
}

std::vector<LightDesc> everyLight() {
    return {directionalLight(Vec3(-0.3, -1, 0.2), RGB(2, 1.5, 1)),
            pointLight(Vec3(0.5, 3, -1), RGB(10, 20, 30)),
            spotLight(Vec3(0, 4, 0), Vec3(0.1, -1, 0.05), RGB(50, 40, 30), 25.0, 8.0),
            quadLight(Vec3(-0.5, 3, -0.5), Vec3(1, 0, 0), Vec3(0, 0, 2), RGB(4, 5, 6)),
            environmentLight(RGB(0.2, 0.3, 0.4))};
}

/// Irradiance at p (surface normal n) from a uniform Lambertian polygon of radiance L, by
/// Lambert's formula E = L/2 · |Σ_i β_i n·normalize(R_i × R_{i+1})| (polygon above the plane).
double polygonIrradiance(const std::vector<Vec3> &verts, const Vec3 &p, const Vec3 &n, double L) {
    double sum = 0;
    for (size_t i = 0; i < verts.size(); ++i) {
        const Vec3 a = (verts[i] - p).unit(), b = (verts[(i + 1) % verts.size()] - p).unit();
        const double beta = std::acos(std::clamp(a.dot(b), -1.0, 1.0));
        sum += beta * n.dot(a.cross(b).unit());
    }
    return 0.5 * L * std::abs(sum);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Photons carry the power
// ---------------------------------------------------------------------------------------------

TEST(Lights, EmitPhotonAveragePowerEqualsPower) {
    for (const LightDesc &d : everyLight()) {
        const auto l = make(d);
        const RGB power = l->power();
        ASSERT_GT(power.minComponent(), 0.0) << l->typeName();
        const PowerEstimate e = meanPhotonPower(*l, 200000, 17);
        for (int c = 0; c < 3; ++c)
            EXPECT_NEAR(e.mean[c], power[c], 4 * e.stdError[c] + 1e-9 * power[c])
                << l->typeName() << " channel " << c;
    }
}

TEST(Lights, PowerHasTheClosedForms) {
    const double R = 0.5 * kBounds.extent().length();  // bounding sphere of what they light
    EXPECT_NEAR(make(everyLight()[0])->power().r, 2 * kPi * R * R, 1e-6);            // E·πR²
    EXPECT_NEAR(make(everyLight()[4])->power().r, 0.2 * 4 * kPi * kPi * R * R, 1e-6); // L·4π·πR²
    // Lights at a finite distance, prepared with no bounds, emit everywhere (aimed at kBounds:
    // test_light_aiming.cpp).
    EXPECT_NEAR(make(everyLight()[1], Box3())->power().g, 20 * 4 * kPi, 1e-9);       // 4πI
    EXPECT_NEAR(make(everyLight()[3], Box3())->power().b, 6 * 2.0 * kPi, 1e-9);      // L·A·π
    // Spot: I·∫falloff dω, by quadrature in cos θ.
    const auto spot = make(everyLight()[2], Box3());
    const auto *s = dynamic_cast<const SpotLight *>(spot.get());
    ASSERT_NE(s, nullptr);
    const double integral = 2 * kPi * integrate([&](double c) { return s->falloff(c); }, -1, 1, 1e-12);
    EXPECT_NEAR(spot->power().r, 50 * integral, 1e-6 * 50 * integral);
}

TEST(Lights, SpotPhotonsFollowTheRadiantIntensity) {
    // Power per solid angle of the photons, binned in cos θ about the axis, is I·falloff(θ)
    // (over the whole cone: no bounds to aim at).
    const LightDesc d = spotLight(Vec3(1, 2, 3), Vec3(0, -1, 0), RGB(8.0), 30.0, 10.0);
    const auto l = make(d, Box3());
    const auto *spot = dynamic_cast<const SpotLight *>(l.get());
    const double cosEnd = std::cos(30.0 * kPi / 180);
    constexpr int kBins = 20, kN = 400000;
    std::vector<double> power(kBins, 0.0);
    for (int i = 0; i < kN; ++i) {
        Rng rng(23, uint64_t(i));
        const PhotonEmission e = l->emitPhoton(rng);
        EXPECT_EQ(e.ray.org, Vec3(1, 2, 3));
        const double c = e.ray.dir.dot(Vec3(0, -1, 0));
        ASSERT_GE(c, cosEnd - 1e-12) << "a photon left the cone";
        const int b = std::min(kBins - 1, int((c - cosEnd) / (1 - cosEnd) * kBins));
        power[size_t(b)] += e.power.r / kN;
    }
    for (int b = 0; b < kBins; ++b) {
        const double c0 = cosEnd + (1 - cosEnd) * b / kBins, c1 = cosEnd + (1 - cosEnd) * (b + 1) / kBins;
        const double expected = 8.0 * 2 * kPi * integrate([&](double c) { return spot->falloff(c); }, c0, c1, 1e-12);
        // ~20000 photons a bin, power weights in [0, 1]·const: a few percent at most.
        EXPECT_NEAR(power[size_t(b)], expected, 0.03 * 8.0 * 2 * kPi * (c1 - c0) + 1e-12) << "bin " << b;
    }
}

TEST(Lights, DirectionalPhotonsGiveTheIrradiance) {
    const Vec3 dir = Vec3(-0.3, -1, 0.2).unit();
    const auto l = make(directionalLight(dir, RGB(2.0)));
    const Vec3 c = kBounds.center();
    const double R = 0.5 * kBounds.extent().length(), rho = 0.3;
    constexpr int kN = 400000;
    double through = 0;
    for (int i = 0; i < kN; ++i) {
        Rng rng(29, uint64_t(i));
        const PhotonEmission e = l->emitPhoton(rng);
        EXPECT_NEAR(e.ray.dir.dot(dir), 1.0, 1e-12);
        const Vec3 rel = e.ray.org - c;
        EXPECT_LE(rel.dot(dir), -R) << "photons start behind everything they light";
        const Vec3 perp = rel - dir * rel.dot(dir);
        EXPECT_LE(perp.length(), R * (1 + 1e-9));
        if (perp.length() < rho) through += e.power.r / kN;
    }
    // Irradiance through a disk of radius rho across the beam, through the centre.
    const double E = through / (kPi * rho * rho);
    const double expectedFraction = rho * rho / (R * R);  // of the photons
    const double relErr = std::sqrt((1 - expectedFraction) / (kN * expectedFraction));
    EXPECT_NEAR(E, 2.0, 4 * relErr * 2.0);
}

TEST(Lights, EnvironmentPhotonsGiveTheRadianceEverywhere) {
    // A small sphere in a uniform radiance L intercepts Φ = L·4π·πρ², wherever it sits inside
    // the bounds the photons cover.
    const auto l = make(environmentLight(RGB(0.5)));
    const double rho = 0.2;
    constexpr int kN = 1000000;
    for (const Vec3 &c : {kBounds.center(), Vec3(0.7, 1.2, 0.5)}) {
        double hit = 0, hits = 0;
        for (int i = 0; i < kN; ++i) {
            Rng rng(31, uint64_t(i));
            const PhotonEmission e = l->emitPhoton(rng);
            const Vec3 oc = c - e.ray.org;
            const double t = oc.dot(e.ray.dir);
            if (t > 0 && (oc - e.ray.dir * t).length() < rho) {
                hit += e.power.r / kN;
                hits += 1;
            }
        }
        const double expected = 0.5 * 4 * kPi * kPi * rho * rho;
        EXPECT_NEAR(hit, expected, 4 * expected / std::sqrt(hits)) << "sphere at " << c;
    }
}

TEST(Lights, QuadPhotonsLeaveTheFrontFaceCosineWeighted) {
    // No bounds to aim at: the whole front hemisphere.
    const auto l = make(quadLight(Vec3(-0.5, 3, -0.5), Vec3(1, 0, 0), Vec3(0, 0, 2), RGB(1.0)), Box3());
    const Vec3 n(0, -1, 0);  // (1,0,0) × (0,0,1)
    constexpr int kN = 200000;
    double sumCos = 0, sumX = 0;
    for (int i = 0; i < kN; ++i) {
        Rng rng(37, uint64_t(i));
        const PhotonEmission e = l->emitPhoton(rng);
        EXPECT_NEAR(e.ray.org.y(), 3.0, 1e-12);
        EXPECT_GE(e.ray.org.x(), -0.5);
        EXPECT_LE(e.ray.org.z(), 1.5);
        const double c = e.ray.dir.dot(n);
        ASSERT_GT(c, 0.0) << "photon left the back face";
        sumCos += c;
        sumX += e.ray.org.x();
    }
    EXPECT_NEAR(sumCos / kN, 2.0 / 3.0, 4 * std::sqrt(1.0 / 18.0 / kN));  // E[cos] = 2/3, var 1/18
    EXPECT_NEAR(sumX / kN, 0.0, 4 * std::sqrt(1.0 / 12.0 / kN));
}

// ---------------------------------------------------------------------------------------------
// sampleLi
// ---------------------------------------------------------------------------------------------

TEST(Lights, PointSampleLiIsIntensityOverDistanceSquared) {
    const auto l = make(pointLight(Vec3(1, 2, 3), RGB(10, 20, 30)));
    Rng rng(1, 2);
    LiSample s;
    const Vec3 p(0, 0, 1);
    ASSERT_TRUE(l->sampleLi(p, Vec3(0, 0, 1), PhaseMix(), rng, s));
    const double d2 = (Vec3(1, 2, 3) - p).lengthSqr();
    EXPECT_NEAR(s.dist, std::sqrt(d2), 1e-12);
    EXPECT_NEAR((p + s.wi * s.dist - Vec3(1, 2, 3)).length(), 0.0, 1e-12);
    EXPECT_NEAR(s.Li.g, 20 / d2, 1e-12);
    EXPECT_EQ(s.pdf, 1.0);
    EXPECT_FALSE(s.phaseSampled);
    // Irradiance on a surface facing the light: I/d².
    EXPECT_NEAR(s.Li.r * s.wi.dot(s.wi), 10 / d2, 1e-12);
}

TEST(Lights, SpotFalloffIsSmoothstepInCosine) {
    const LightDesc d = spotLight(Vec3(0, 0, 0), Vec3(0, -1, 0), RGB(1.0), 30.0, 10.0);
    SpotLight spot(d);
    const double cosEnd = std::cos(30.0 * kPi / 180), cosStart = std::cos(20.0 * kPi / 180);
    EXPECT_EQ(spot.falloff(1.0), 1.0);
    EXPECT_EQ(spot.falloff(cosStart + 1e-9), 1.0);
    EXPECT_EQ(spot.falloff(cosEnd - 1e-9), 0.0);
    EXPECT_EQ(spot.falloff(-1.0), 0.0);
    for (double t : {0.0, 0.1, 0.25, 0.5, 0.75, 0.9, 1.0}) {
        const double c = cosEnd + t * (cosStart - cosEnd);
        EXPECT_NEAR(spot.falloff(c), t * t * (3 - 2 * t), 1e-9) << "t = " << t;
    }
    // Continuous and monotone across the whole range.
    double prev = 0;
    for (int i = 0; i <= 10000; ++i) {
        const double c = -1 + 2.0 * i / 10000, f = spot.falloff(c);
        EXPECT_GE(f, prev - 1e-12);
        EXPECT_LE(f - prev, 0.01);
        prev = f;
    }
    // A hard-edged spot (falloff 0) is a step at the cone.
    SpotLight hard(spotLight(Vec3(0, 0, 0), Vec3(0, -1, 0), RGB(1.0), 30.0, 0.0));
    EXPECT_EQ(hard.falloff(cosEnd + 1e-9), 1.0);
    EXPECT_EQ(hard.falloff(cosEnd - 1e-9), 0.0);
}

TEST(Lights, SpotSampleLiAppliesTheFalloff) {
    const Vec3 pos(0, 4, 0);
    const auto l = make(spotLight(pos, Vec3(0, -1, 0), RGB(50.0), 30.0, 10.0));
    const auto *spot = dynamic_cast<const SpotLight *>(l.get());
    Rng rng(3, 4);
    for (double deg : {0.0, 10.0, 19.0, 22.0, 25.0, 28.0, 29.9}) {
        const double th = deg * kPi / 180;
        const Vec3 p = pos + Vec3(std::sin(th), -std::cos(th), 0) * 2.5;
        LiSample s;
        ASSERT_TRUE(l->sampleLi(p, Vec3(1, 0, 0), PhaseMix(), rng, s)) << deg;
        EXPECT_NEAR(s.dist, 2.5, 1e-12);
        EXPECT_NEAR(s.Li.r, 50.0 * spot->falloff(std::cos(th)) / 6.25, 1e-9) << deg;
        if (deg <= 20) {
            EXPECT_NEAR(s.Li.r, 50.0 / 6.25, 1e-9) << deg;
        }
    }
    LiSample s;
    EXPECT_FALSE(l->sampleLi(pos + Vec3(std::sin(0.6), -std::cos(0.6), 0), Vec3(1, 0, 0), PhaseMix(), rng, s))
        << "outside the cone";
    EXPECT_FALSE(l->sampleLi(pos + Vec3(0, 1, 0), Vec3(1, 0, 0), PhaseMix(), rng, s)) << "behind the spot";
}

TEST(Lights, QuadSampleLiGivesTheAnalyticIrradiance) {
    const Vec3 corner(-0.5, 2, -0.5), eu(1, 0, 0), ev(0, 0, 1.5);  // faces −y
    const auto l = make(quadLight(corner, eu, ev, RGB(3.0)));
    const std::vector<Vec3> verts = {corner, corner + eu, corner + eu + ev, corner + ev};
    struct Receiver { Vec3 p, n; };
    const Receiver receivers[] = {{Vec3(0, 0, 0.25), Vec3(0, 1, 0)},
                                  {Vec3(0.7, 0.5, 0.2), Vec3(0, 1, 0)},
                                  {Vec3(0, 0, 0), Vec3(0.3, 1, 0.1).unit()},
                                  {Vec3(-0.2, 1.5, 0.4), Vec3(0, 1, 0)}};  // close
    for (const Receiver &r : receivers) {
        const double expected = polygonIrradiance(verts, r.p, r.n, 3.0);
        constexpr int kM = 200000;
        double sum = 0, sum2 = 0;
        Rng rng(41, 43);
        for (int i = 0; i < kM; ++i) {
            LiSample s;
            double v = 0;
            if (l->sampleLi(r.p, r.n, PhaseMix(), rng, s)) {
                EXPECT_GT(s.pdf, 0.0);
                EXPECT_LT(s.dist, kInfinity);
                v = s.Li.r * std::max(0.0, r.n.dot(s.wi)) / s.pdf;
            }
            sum += v;
            sum2 += v * v;
        }
        const double mean = sum / kM, se = std::sqrt(std::max(0.0, sum2 / kM - mean * mean) / (kM - 1));
        EXPECT_NEAR(mean, expected, 4 * se + 1e-9) << "at " << r.p << ": stderr " << se;
        EXPECT_LT(se, 0.01 * expected);
    }
    // Small-quad limit, as a check of the formula itself: E → L·A·cos/d² far away.
    const std::vector<Vec3> tiny = {Vec3(0, 100, 0), Vec3(0.01, 100, 0), Vec3(0.01, 100, 0.01), Vec3(0, 100, 0.01)};
    EXPECT_NEAR(polygonIrradiance(tiny, Vec3(0, 0, 0), Vec3(0, 1, 0), 1.0), 1e-4 / 1e4, 1e-11);

    // One-sided: nothing behind the quad.
    Rng rng(5, 6);
    LiSample s;
    EXPECT_FALSE(l->sampleLi(Vec3(0, 3, 0.25), Vec3(0, 1, 0), PhaseMix(), rng, s));
}

TEST(Lights, QuadIntersectSeesTheFrontFace) {
    const auto l = make(quadLight(Vec3(-0.5, 2, -0.5), Vec3(1, 0, 0), Vec3(0, 0, 1), RGB(7.0)));
    double t;
    RGB L;
    ASSERT_TRUE(l->intersect({Vec3(0.1, 0, 0.2), Vec3(0, 1, 0)}, kInfinity, t, L));
    EXPECT_NEAR(t, 2.0, 1e-12);
    EXPECT_EQ(L.r, 7.0);
    EXPECT_FALSE(l->intersect({Vec3(0.1, 0, 0.2), Vec3(0, 1, 0)}, 1.5, t, L)) << "beyond tMax";
    EXPECT_FALSE(l->intersect({Vec3(0.1, 4, 0.2), Vec3(0, -1, 0)}, kInfinity, t, L)) << "back face";
    EXPECT_FALSE(l->intersect({Vec3(0.7, 0, 0.2), Vec3(0, 1, 0)}, kInfinity, t, L)) << "misses";
    const auto hidden = make(quadLight(Vec3(-0.5, 2, -0.5), Vec3(1, 0, 0), Vec3(0, 0, 1), RGB(7.0), false));
    EXPECT_FALSE(hidden->intersect({Vec3(0.1, 0, 0.2), Vec3(0, 1, 0)}, kInfinity, t, L)) << "invisible";
}

TEST(Lights, DirectionalSampleLi) {
    const Vec3 dir = Vec3(-0.3, -1, 0.2).unit();
    const auto l = make(directionalLight(dir, RGB(2, 3, 4)));
    Rng rng(7, 8);
    LiSample s;
    ASSERT_TRUE(l->sampleLi(Vec3(0.1, 0.2, 0.3), Vec3(1, 0, 0), PhaseMix(), rng, s));
    EXPECT_NEAR((s.wi + dir).length(), 0.0, 1e-12) << "towards the light";
    EXPECT_EQ(s.dist, kInfinity);
    EXPECT_EQ(s.Li.b, 4.0);
    EXPECT_EQ(s.pdf, 1.0);
}

TEST(Lights, EnvironmentShadowRaysFollowThePhaseFunction) {
    // wi is drawn so that the light's travel direction −wi scatters into dOut with the phase
    // density: E[(−wi)·dOut] is the mean cosine g, and the weight Li is the radiance.
    const auto l = make(environmentLight(RGB(0.25), /*visible=*/false));
    EXPECT_TRUE(l->escapedRadiance(Vec3(0, 0, 1)).isBlack()) << "invisible";
    EXPECT_EQ(make(environmentLight(RGB(0.25)))->escapedRadiance(Vec3(0, 0, 1)).r, 0.25);
    const Vec3 dOut = Vec3(0.2, -0.7, 0.4).unit();
    for (double g : {-0.6, 0.0, 0.8}) {
        PhaseMix phase;
        phase.add(g, 1.0);
        Rng rng(9, uint64_t(g * 100 + 100));
        constexpr int kM = 200000;
        double sumCos = 0;
        for (int i = 0; i < kM; ++i) {
            LiSample s;
            ASSERT_TRUE(l->sampleLi(Vec3(0, 0, 0), dOut, phase, rng, s));
            ASSERT_TRUE(s.phaseSampled);
            EXPECT_EQ(s.Li.r, 0.25);
            EXPECT_EQ(s.dist, kInfinity);
            EXPECT_NEAR(s.pdf, phase.eval(-s.wi, dOut), 1e-12);
            sumCos += (-s.wi).dot(dOut);
        }
        // HG: var(cos) ≤ 1, so 4 standard errors ≤ 4/sqrt(kM).
        EXPECT_NEAR(sumCos / kM, g, 4.0 / std::sqrt(double(kM))) << "g = " << g;
    }
}

TEST(Lights, FluenceAtIsTheLightArrivingFromAllDirections) {
    // Light::fluenceAt(p) = ∫ L dω at p, unshadowed, the channels' mean: what directLightOne
    // weighs its pick by. Exact for the delta and distant lights; for the quad an estimate from
    // its centre, checked here against ∫ L dω by sampleLi far from and near to it.
    const Vec3 p(0.2, 0.1, -0.1);
    for (const LightDesc &d : everyLight()) {
        const auto l = make(d);
        const double f = l->fluenceAt(p);
        const std::string type = l->typeName();
        if (type == "environment") {
            EXPECT_NEAR(f, 0.3 * 4 * kPi, 1e-12);
            continue;
        }
        // The mean of Li/pdf over sampleLi's solid-angle samples.
        Rng rng(5, 6);
        constexpr int kM = 100000;
        double sum = 0;
        for (int i = 0; i < kM; ++i) {
            LiSample s;
            if (l->sampleLi(p, Vec3(0, 0, 1), PhaseMix(), rng, s) && s.pdf > 0) sum += s.Li.average() / s.pdf;
        }
        const double exact = sum / kM;
        ASSERT_GT(exact, 0.0) << type;
        if (type == "quad") {
            EXPECT_NEAR(f / exact, 1.0, 0.1) << "quad, 2.9 from a 1 × 2 quad";
        } else {
            EXPECT_NEAR(f, exact, 1e-9 * exact) << type;
        }
    }
    // Zero exactly where sampleLi brings nothing: outside a spot's cone, behind a quad; a quad
    // seen from close by is at most 2π L.
    const auto spot = make(spotLight(Vec3(0, 4, 0), Vec3(0, -1, 0), RGB(50.0), 30.0, 10.0));
    EXPECT_EQ(spot->fluenceAt(Vec3(3, 4, 0)), 0.0) << "beside the spot";
    EXPECT_EQ(spot->fluenceAt(Vec3(0, 5, 0)), 0.0) << "behind the spot";
    EXPECT_NEAR(spot->fluenceAt(Vec3(0, 1.5, 0)), 50.0 / 6.25, 1e-12) << "on the axis";
    const auto quad = make(quadLight(Vec3(-0.5, 3, -0.5), Vec3(1, 0, 0), Vec3(0, 0, 2), RGB(4, 5, 6)));
    EXPECT_GT(quad->fluenceAt(Vec3(0, 2, 0)), 0.0) << "in front (the quad faces -y)";
    EXPECT_EQ(quad->fluenceAt(Vec3(0, 3.5, 0)), 0.0) << "behind";
    EXPECT_EQ(quad->fluenceAt(Vec3(0, 3, 0)), 0.0) << "in its plane";
    EXPECT_LE(quad->fluenceAt(Vec3(0, 3 - 1e-9, 0.5)), 2 * kPi * 5.0 + 1e-9) << "touching it";
    EXPECT_EQ(make(pointLight(Vec3(1, 2, 3), RGB(1.0)))->fluenceAt(Vec3(1, 2, 3)), 0.0) << "at the point light";
}
