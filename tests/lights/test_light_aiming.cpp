// Aimed emission (lights/light.h, "Aiming"): a light prepared with a box emits only towards it,
// and its photons carry into the box the power the light sends there.
//   - the power photons carry into a box is, within noise, the closed form where there is one
//     (a point light, and a spot whose full-intensity cone holds the box: I·Ω of the box) and
//     what the un-aimed light's photons carry otherwise, for every light type and every way a
//     spot's cone and a quad's points can lie against the box;
//   - power() is the photons' mean power (the closed forms, the spot's and the quad's quadrature);
//   - a point light outside a small box sends most of its photons into it (before: Ω/4π);
//   - the cone towards a box holds every direction to it, and is no wider than the cone that
//     holds the box's bounding sphere;
//   - the horizon-clipped cap integral the quad's power uses against a midpoint rule.
#include "io/read_sandbox.h"
#include "lights/directional_light.h"
#include "lights/environment_light.h"
#include "lights/point_light.h"
#include "lights/quad_light.h"
#include "lights/spot_light.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace vdbp;
using namespace vdbp::test;

namespace {

const Box3 kBox{Vec3(-0.3, -0.2, -0.4), Vec3(0.5, 0.4, 0.2)};

std::unique_ptr<Light> prepared(const LightDesc &d, const Box3 &bounds) {
    std::unique_ptr<Light> l = createLight(d);
    l->prepare(bounds);
    return l;
}

/// What `n` photons of a light carry into a box: the mean power per photon (channel r) that
/// enters it, its standard error, and the fraction of photons that enter it at all.
struct IntoBox {
    double mean = 0, stdError = 0, hitFraction = 0;
};
IntoBox powerInto(const Light &l, const Box3 &box, int n, uint64_t seed) {
    double sum = 0, sum2 = 0;
    int hits = 0;
    for (int i = 0; i < n; ++i) {
        Rng rng(seed, uint64_t(i));
        const PhotonEmission e = l.emitPhoton(rng);
        double t0, t1;
        if (!box.intersect(e.ray, 0, kInfinity, t0, t1)) continue;
        sum += e.power.r;
        sum2 += e.power.r * e.power.r;
        hits += e.power.r > 0;
    }
    IntoBox b;
    b.mean = sum / n;
    b.stdError = std::sqrt(std::max(0.0, sum2 / n - b.mean * b.mean) / (n - 1));
    b.hitFraction = double(hits) / n;
    return b;
}

/// Solid angle of the box seen from `p` outside it: its faces turned towards p, each as two
/// triangles (Van Oosterom and Strackee 1983).
double boxSolidAngle(const Box3 &b, const Vec3 &p) {
    auto triangle = [&](const Vec3 &A, const Vec3 &B, const Vec3 &C) {
        const Vec3 a = A - p, c = C - p, bb = B - p;
        const double la = a.length(), lb = bb.length(), lc = c.length();
        const double num = std::abs(a.dot(bb.cross(c)));
        const double den = la * lb * lc + a.dot(bb) * lc + a.dot(c) * lb + bb.dot(c) * la;
        return 2.0 * std::atan2(num, den);
    };
    double omega = 0;
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side) {
            const double x = side ? b.hi[axis] : b.lo[axis];
            if (side ? p[axis] <= x : p[axis] >= x) continue;  // the face turned away
            const int u = (axis + 1) % 3, v = (axis + 2) % 3;
            Vec3 q[4];
            for (int k = 0; k < 4; ++k) {
                q[k][axis] = x;
                q[k][u] = (k == 1 || k == 2) ? b.hi[u] : b.lo[u];
                q[k][v] = (k >= 2) ? b.hi[v] : b.lo[v];
            }
            omega += triangle(q[0], q[1], q[2]) + triangle(q[0], q[2], q[3]);
        }
    return omega;
}

/// Photons for the estimates (fewer under AddressSanitizer, several times slower).
int photons(int n) { return builtWithAddressSanitizer() ? n / 8 : n; }

/// The aimed light's photons carry into kBox what the reference's do (`exact` > 0: that value
/// instead), within 4 combined standard errors.
void expectSamePowerInto(const LightDesc &d, const std::string &what, double exact = 0,
                         const Box3 &referenceBounds = Box3()) {
    const auto aimed = prepared(d, kBox);
    const IntoBox a = powerInto(*aimed, kBox, photons(400000), 3);
    double ref = exact, se = 0;
    if (!(exact > 0)) {
        const auto wide = prepared(d, referenceBounds);
        const IntoBox r = powerInto(*wide, kBox, photons(4000000), 5);
        ref = r.mean, se = r.stdError;
        std::cout << "[ aiming   ] " << what << ": into the box " << a.mean << " (aimed, " << 100 * a.hitFraction
                  << "% of photons) against " << r.mean << " (" << 100 * r.hitFraction << "%)" << std::endl;
    } else {
        std::cout << "[ aiming   ] " << what << ": into the box " << a.mean << " (aimed, " << 100 * a.hitFraction
                  << "% of photons) against " << exact << " exactly" << std::endl;
    }
    ASSERT_GT(ref, 0.0) << what;
    EXPECT_NEAR(a.mean, ref, 4 * std::hypot(a.stdError, se)) << what;
    // And the aimed light's power() is its photons' mean power.
    const IntoBox all = powerInto(*aimed, Box3{Vec3(-1e9, -1e9, -1e9), Vec3(1e9, 1e9, 1e9)}, photons(200000), 7);
    EXPECT_NEAR(aimed->power().r, all.mean, 4 * all.stdError + 1e-3 * all.mean) << what << ": power()";
}

}  // namespace

TEST(LightAiming, PointLightCarriesItsIntensityTimesTheBoxSolidAngle) {
    const Vec3 p(1.6, 1.9, -1.2);
    const double exact = 10.0 * boxSolidAngle(kBox, p);
    expectSamePowerInto(pointLight(p, RGB(10.0)), "point", exact);
    // Beside the box, inside its bounding sphere (no cone holds the sphere from there).
    const Vec3 q(0.6, 0.1, -0.1);
    expectSamePowerInto(pointLight(q, RGB(10.0)), "point beside the box", 10.0 * boxSolidAngle(kBox, q));
    // Its power is I·Ω of the cone towards the box; inside the box, or with no bounds, 4πI.
    EXPECT_NEAR(prepared(pointLight(p, RGB(10.0)), kBox)->power().r, 10.0 * coneTowards(p, kBox).solidAngle(), 1e-12);
    EXPECT_NEAR(prepared(pointLight(kBox.center() + Vec3(0.1, 0, 0), RGB(10.0)), kBox)->power().r, 40 * kPi, 1e-12);
    EXPECT_NEAR(prepared(pointLight(p, RGB(10.0)), Box3())->power().r, 40 * kPi, 1e-12) << "no bounds";
}

TEST(LightAiming, PointLightOutsideASmallBoxSendsMostPhotonsIntoIt) {
    // A box of side 0.2 seen along its diagonal from 3 away: the box takes 0.0029 sr, 0.023% of
    // the sphere, and 74% of the cone that holds its bounding sphere (√3 a² against π·3a²/4).
    const Box3 small{Vec3(-0.1, -0.1, -0.1), Vec3(0.1, 0.1, 0.1)};
    const Vec3 p = Vec3(1, 1, 1).unit() * 3.0;
    const auto aimed = prepared(pointLight(p, RGB(1.0)), small);
    const auto everywhere = prepared(pointLight(p, RGB(1.0)), Box3());
    const IntoBox a = powerInto(*aimed, small, photons(100000), 11);
    const IntoBox e = powerInto(*everywhere, small, photons(100000), 11);
    std::cout << "[ aiming   ] point light 3 from a 0.2 box: " << 100 * a.hitFraction << "% of the photons enter it ("
              << 100 * e.hitFraction << "% un-aimed)" << std::endl;
    EXPECT_GT(a.hitFraction, 0.7);
    EXPECT_LT(e.hitFraction, 0.001);
}

TEST(LightAiming, SpotLightCarriesTheSamePowerHoweverItsConeMeetsTheBox) {
    const Vec3 c = kBox.center(), p = c + Vec3(-0.4, 2.2, 0.9);
    const Vec3 toBox = (c - p).unit();
    const double R = 0.5 * kBox.extent().length();
    const double aim = std::asin(R / (c - p).length()) * 180 / kPi;  // the cone towards the box, ~20°
    // A narrow spot inside the cone towards the box: all of the spot's power.
    expectSamePowerInto(spotLight(p, toBox, RGB(20.0), 0.6 * aim, 3.0), "spot inside the box's cone");
    // A wide spot whose full-intensity cone holds the box: I·Ω of the box.
    expectSamePowerInto(spotLight(p, toBox, RGB(20.0), 3 * aim, 5.0), "spot holding the box",
                        20.0 * boxSolidAngle(kBox, p));
    // A wide spot whose edge crosses the box (the cone towards the box is sampled) ...
    const Vec3 side = toBox.cross(Vec3(1, 0, 0)).unit();
    const Vec3 tilted = (toBox * std::cos(1.8 * aim * kPi / 180) + side * std::sin(1.8 * aim * kPi / 180)).unit();
    expectSamePowerInto(spotLight(p, tilted, RGB(20.0), 2 * aim, 0.8 * aim), "wide spot across the box's edge");
    // ... and a narrow one pointed at the box's edge (its own cone is sampled).
    const Vec3 edge = (toBox * std::cos(aim * kPi / 180) + side * std::sin(aim * kPi / 180)).unit();
    expectSamePowerInto(spotLight(p, edge, RGB(20.0), 0.5 * aim, 4.0), "narrow spot at the box's edge");
    // Pointed away: no power towards the box, and none in it.
    const auto away = prepared(spotLight(p, -toBox, RGB(20.0), 30.0, 5.0), kBox);
    EXPECT_EQ(away->power().r, 0.0);
    EXPECT_EQ(powerInto(*away, kBox, 10000, 13).mean, 0.0);
    // Inside the box's sphere: the whole cone and its closed form.
    const auto inside = prepared(spotLight(c, Vec3(0, -1, 0), RGB(20.0), 25.0, 5.0), kBox);
    EXPECT_NEAR(inside->power().r, dynamic_cast<const SpotLight &>(*inside).fullPower().r, 1e-12);
}

TEST(LightAiming, QuadLightCarriesTheSamePowerFromEveryPoint) {
    // Far from the box: every point of the quad aims at the bounding sphere.
    expectSamePowerInto(quadLight(Vec3(-0.6, 2.5, -0.8), Vec3(1.2, 0, 0), Vec3(0, 0.3, 1.1), RGB(3.0)),
                        "quad far from the box");
    // Through the bounding sphere: points inside it emit over the hemisphere, points outside into
    // the cone, and part of the sphere lies behind the quad's plane.
    expectSamePowerInto(quadLight(Vec3(-1.5, 0.45, -1.5), Vec3(3, 0, 0), Vec3(0, 0.2, 3), RGB(3.0)),
                        "quad through the box's sphere");
    // Beside the box in the plane through its middle, facing up: the quad's plane cuts every
    // point's cone towards the box in two.
    expectSamePowerInto(quadLight(Vec3(0.8, 0.1, -0.6), Vec3(0, 0, 1.0), Vec3(1.2, 0, 0), RGB(3.0)),
                        "quad edge-on to the box");
    // Facing away: nothing.
    const auto away = prepared(quadLight(Vec3(-0.5, 2, -0.5), Vec3(0, 0, 1), Vec3(1, 0, 0), RGB(3.0)), kBox);
    EXPECT_EQ(away->power().r, 0.0);
}

TEST(LightAiming, DistantLightsCarryTheSamePowerWhateverDiskTheyStartOn) {
    const Box3 wide{Vec3(-3, -2, -3), Vec3(2, 3, 2)};
    expectSamePowerInto(directionalLight(Vec3(-0.3, -1, 0.2), RGB(2.0)), "directional", 0, wide);
    expectSamePowerInto(environmentLight(RGB(0.5)), "environment", 0, wide);
}

TEST(LightAiming, TheConeTowardsABoxHoldsIt) {
    const Vec3 c = kBox.center();
    const double R = 0.5 * kBox.extent().length();
    Rng rng(17, 19);
    int aimed = 0;
    for (int i = 0; i < 2000; ++i) {
        // From anywhere within 4 radii of the box's centre, to anywhere in the box (corners too).
        const Vec3 from = c + uniformSphere(rng.uniform(), rng.uniform()) * (4 * R * std::cbrt(rng.uniform()));
        const DirectionCone cone = coneTowards(from, kBox);
        if (kBox.contains(from)) {
            EXPECT_TRUE(cone.everywhere());
            continue;
        }
        aimed += !cone.everywhere();
        for (int k = 0; k < 64; ++k) {
            const Vec3 u(k < 8 ? (k & 1) : rng.uniform(), k < 8 ? (k >> 1 & 1) : rng.uniform(),
                         k < 8 ? (k >> 2 & 1) : rng.uniform());
            const Vec3 to = kBox.lo + kBox.extent() * u;
            ASSERT_TRUE(cone.contains((to - from).unit())) << "from " << from << " to " << to;
        }
        const double d = (from - c).length();
        if (d > R) {
            EXPECT_LE(cone.solidAngle(), 2 * kPi * (1 - std::sqrt(1 - R * R / (d * d))) + 1e-8);
        }
    }
    EXPECT_GT(aimed, 1500);
    EXPECT_TRUE(coneTowards(c, Box3()).everywhere()) << "no bounds";
}

TEST(LightAiming, HorizonClippedCapIntegralMatchesAMidpointRule) {
    // ∫ max(0, cos θ) dω over the cap, by 400 × 400 midpoints of its (cos, φ) square.
    for (double alpha : {0.1, 0.5, 1.0, 1.4, kPi / 2})
        for (double beta : {0.0, 0.5, 1.2, 1.5, 1.7, 2.2, 2.8}) {
            const Vec3 n(0, 0, 1), axis(std::sin(beta), 0, std::cos(beta));
            const DirectionCone cone{axis, std::cos(alpha)};
            constexpr int kN = 400;
            double sum = 0;
            for (int i = 0; i < kN; ++i)
                for (int j = 0; j < kN; ++j)
                    sum += std::max(0.0, cone.sample((i + 0.5) / kN, (j + 0.5) / kN).dot(n));
            const double quadrature = sum / (kN * kN) * cone.solidAngle();
            const double s = std::sin(alpha);
            EXPECT_NEAR(sphereCapCosineIntegral(std::cos(beta), s * s), quadrature, 2e-4 * cone.solidAngle())
                << "alpha " << alpha << " beta " << beta;
        }
}
