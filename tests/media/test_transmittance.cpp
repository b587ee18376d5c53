// Beer–Lambert through homogeneous and heterogeneous boxes:
//   (a) the photon ray marcher (and the path tracer) on a pure absorber in front of a visible
//       environment of radiance 1 give exactly e^{−σ_a·ρ·d};
//   (b) ratio-tracking transmittance() averages to e^{−τ} within 4 standard errors;
//   (c) the majorant grid bounds σ_t everywhere, by points and along the DDA walk of rays;
//   (d) local majorants make a thin region beside a dense one cost what the thin medium does,
//       and the roulette on low transmittance cuts the lookups across a dense slab, unbiased.
#include "media/free_flight.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <array>

#include <cmath>
#include <iostream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 16;
constexpr double kVoxel = 1.0 / 16;  // the cube is one world unit thick: d = 1

// The ray-marcher scenes use a slab one unit thick along x made of 256 voxels of 1/256 (and
// 16 of 1/16 across): the trilinear fringe, where the jittered one-sample-per-step estimate of
// σ_t is noisy (~0.3% per pixel for a 16³ cube at step 0.5), is then 1/256 of the path, and a
// step of 0.1 voxel brings the remaining noise well below 1e-4.
const openvdb::Coord kSlabDims(256, 16, 16);
const Vec3 kSlabVoxel(1.0 / 256, 1.0 / 16, 1.0 / 16);
constexpr double kSlabThickness = 1.0;

/// Camera on +x looking at the slab centre with a narrow field, so every pixel's rays cross the
/// plateau almost parallel to the x axis; the centre pixel (4, 4) holds the axis.
SceneDesc absorberScene(const std::string &vdb, double sigmaA, double densityScale = 1.0) {
    SceneDesc d;
    d.camera = camera(Vec3(3, 0, 0), Vec3(0, 0, 0), 1.0, 9, 9);
    VolumeDesc v = volumeDesc(vdb, RGB(sigmaA), RGB(0.0));
    v.densityScale = densityScale;
    d.volumes.push_back(v);
    d.lights.push_back(environmentLight(RGB(1.0)));
    d.render.spp = 4;
    d.render.step = 0.1;
    return d;
}

const Ray kAxisRay{Vec3(3, 0, 0), Vec3(-1, 0, 0)};

}  // namespace

// ---------------------------------------------------------------------------------------------
// (a) The ray marcher on a pure absorber
// ---------------------------------------------------------------------------------------------

TEST(Transmittance, PhotonMarcherPureAbsorberIsBeerLambert) {
    TempDir dir;
    const std::string vdb = dir.file("slab.vdb");
    writeVdb(vdb, {makeBoxGrid("density", kSlabDims, kSlabVoxel, 1.0f)});
    for (double tau : {0.5, 2.0, 5.0}) {
        TestRenderer r(absorberScene(vdb, tau / kSlabThickness));
        EXPECT_EQ(r.photonMap(), nullptr) << "nothing scatters: no photon pass";
        const double expected = std::exp(-tau);
        const RayEstimate axis = r.evalRay(kAxisRay, 16);
        EXPECT_NEAR(axis.mean.r, expected, 1e-4) << "tau = " << tau;
        EXPECT_NEAR(axis.mean.g, expected, 1e-4) << "tau = " << tau;
        EXPECT_NEAR(axis.background.b, expected, 1e-4) << "tau = " << tau;
        EXPECT_EQ(axis.direct.r, 0.0);
        const Image img = r.render();
        EXPECT_NEAR(pixelValue(img, 4, 4), expected, 1e-4) << "tau = " << tau;
        // Every pixel crosses the plateau within 0.7° of the axis: 1/cos < 1 + 1e-4.
        const ImageStats s = imageStats(img);
        EXPECT_NEAR(s.min, expected, 1e-4 * (1 + tau)) << "tau = " << tau;
        EXPECT_NEAR(s.max, expected, 1e-4 * (1 + tau)) << "tau = " << tau;
    }
}

TEST(Transmittance, PhotonMarcherCubeAtDefaultStepIsBeerLambertOnAverage) {
    // A 16³ cube at the default step: the fringe makes single pixels noisy, but the mean over
    // many samples is e^{−τ} up to the (tiny, positive) Jensen bias of e^{−τ̂}.
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, 1.0f)});
    const double tau = 2.0, expected = std::exp(-tau);
    SceneDesc d = absorberScene(vdb, tau / cubeThickness(kN, kVoxel));
    d.render.step = 0.5;
    TestRenderer r(d);
    const RayEstimate axis = r.evalRay(kAxisRay, 4096);
    EXPECT_NEAR(axis.mean.r, expected, 4 * axis.stdError.r + 1e-4) << "stderr " << axis.stdError.r;
}

TEST(Transmittance, PathTracerPureAbsorberIsBeerLambert) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, 1.0f)});
    const double tau = 1.5, expected = std::exp(-tau);
    TestRenderer r(withIntegrator(absorberScene(vdb, tau / cubeThickness(kN, kVoxel)),
                                  RenderSettings::Integrator::Path));
    const RayEstimate e = r.evalRay(kAxisRay, 100000);
    EXPECT_NEAR(e.mean.r, expected, 4 * e.stdError.r + 1e-6) << "stderr " << e.stdError.r;
}

TEST(Transmittance, DensityScaleMultipliesTheDensityOnce) {
    // docs/scene-format.md: extinction = density_scale · density · (sigma_a + sigma_s).
    // Grid value 0.5, density_scale 2, σ_a = 1, d = 1: τ = 1.
    TempDir dir;
    const std::string vdb = dir.file("half.vdb");
    writeVdb(vdb, {makeBoxGrid("density", kSlabDims, kSlabVoxel, 0.5f)});
    TestRenderer r(absorberScene(vdb, 1.0, 2.0));
    const RayEstimate axis = r.evalRay(kAxisRay, 16);
    EXPECT_NEAR(axis.mean.r, std::exp(-1.0), 1e-4)
        << "e^-1 = " << std::exp(-1.0) << "; e^-2 (density_scale applied twice) = " << std::exp(-2.0);

    // The same at the level of the medium: σ_a at the centre is sigma_a · scale · grid = 1.
    Media::Accessor acc = r.scene().media().accessor();
    const MediumPoint mp = r.scene().media().sample(Vec3(0, 0, 0), acc);
    EXPECT_NEAR(mp.sigmaA.r, 1.0, 1e-6);
}

TEST(Transmittance, SceneTransformScalesAndMovesTheMedium) {
    // volumes[0].transform = translate(0.5, 0, 0) · scale(2, 1, 1): the slab is 2 units thick.
    TempDir dir;
    const std::string vdb = dir.file("slab.vdb");
    writeVdb(vdb, {makeBoxGrid("density", kSlabDims, kSlabVoxel, 1.0f)});
    SceneDesc d = absorberScene(vdb, 0.75);
    d.volumes[0].transform = std::array<double, 16>{2, 0, 0, 0.5, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1};
    TestRenderer r(d);
    const Box3 &b = r.scene().media().bounds();
    EXPECT_NEAR(b.center().x(), 0.5, 1e-9);
    // Voxel centres 0..255 grown by one voxel on each side: 257 voxels of 2/256.
    EXPECT_NEAR(b.extent().x(), 2.0 * 257 / 256, 1e-9);
    EXPECT_NEAR(r.evalRay(kAxisRay, 16).mean.r, std::exp(-0.75 * 2.0), 1e-4);
    // Across the slab (along y) it is still 1 unit thick.
    EXPECT_NEAR(r.evalRay({Vec3(0.5, 3, 0), Vec3(0, -1, 0)}, 16).mean.r, std::exp(-0.75), 2e-4);
}

TEST(Transmittance, OverlappingVolumesAddTheirCoefficients) {
    TempDir dir;
    const std::string a = dir.file("a.vdb"), b = dir.file("b.vdb");
    writeVdb(a, {makeBoxGrid("density", kSlabDims, kSlabVoxel, 1.0f)});
    writeVdb(b, {makeBoxGrid("density", kSlabDims, kSlabVoxel, 0.5f)});
    SceneDesc d = absorberScene(a, 0.4);
    d.volumes.push_back(volumeDesc(b, RGB(1.0, 2.0, 3.0), RGB(0.0)));
    d.volumes.back().keyPath = "volumes[1]";
    TestRenderer r(d);
    const RayEstimate e = r.evalRay(kAxisRay, 16);
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(e.mean[c], std::exp(-(0.4 + 0.5 * (c + 1))), 1e-4) << c;
}

TEST(Transmittance, VisibleQuadLightBehindAndInFront) {
    // A quad light facing the camera behind the slab is seen attenuated; one in front of the
    // slab hides it (the march stops at the light). Both integrators.
    TempDir dir;
    const std::string vdb = dir.file("slab.vdb");
    writeVdb(vdb, {makeBoxGrid("density", kSlabDims, kSlabVoxel, 1.0f)});
    for (const double x : {-1.0, 1.0}) {  // behind, in front
        for (const auto integrator : {RenderSettings::Integrator::Photon, RenderSettings::Integrator::Path}) {
            SceneDesc d = absorberScene(vdb, 1.5);
            d.lights.clear();
            // Corner and edges chosen so that edge_u × edge_v = +x: it faces the camera at +x.
            d.lights.push_back(quadLight(Vec3(x, -0.3, -0.3), Vec3(0, 0.6, 0), Vec3(0, 0, 0.6), RGB(2.0)));
            d.render.integrator = integrator;
            TestRenderer r(d);
            const RayEstimate e = r.evalRay(kAxisRay, integrator == RenderSettings::Integrator::Path ? 40000 : 16);
            const double expected = x < 0 ? 2.0 * std::exp(-1.5) : 2.0;
            EXPECT_NEAR(e.mean.r, expected, 4 * e.stdError.r + 2e-4)
                << (x < 0 ? "behind" : "in front") << ", "
                << (integrator == RenderSettings::Integrator::Path ? "path" : "photon");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// (b) Ratio tracking
// ---------------------------------------------------------------------------------------------

namespace {

/// Mean and standard error of `samples` ratio-tracking estimates along a ray.
struct TrEstimate {
    RGB mean, stdError;
};
TrEstimate ratioTracking(const Media &media, const Ray &ray, double tMin, double tMax, int samples,
                         uint64_t seed) {
    Media::Accessor acc = media.accessor();
    RGB sum(0.0), sum2(0.0);
    for (int i = 0; i < samples; ++i) {
        Rng rng(seed, uint64_t(i));
        const RGB T = transmittance(media, acc, ray, tMin, tMax, rng);
        sum += T;
        sum2 += T * T;
    }
    TrEstimate e;
    e.mean = sum / samples;
    for (int c = 0; c < 3; ++c)
        e.stdError[c] = std::sqrt(std::max(0.0, sum2[c] / samples - e.mean[c] * e.mean[c]) / (samples - 1));
    return e;
}

void expectWithin4Sigma(const TrEstimate &e, const RGB &expected, const std::string &what) {
    for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(e.mean[c], expected[c], 4 * e.stdError[c] + 1e-12)
            << what << " channel " << c << ": stderr " << e.stdError[c];
}

}  // namespace

TEST(Transmittance, RatioTrackingHomogeneousBox) {
    const double d = cubeThickness(kN, kVoxel);
    const Ray ray{Vec3(-2, 0.1, -0.2), Vec3(1, 0, 0)};
    for (double tau : {0.1, 1.0, 5.0}) {
        // σ_t split between absorption and scattering: transmittance sees their sum.
        Media media = makeMedia({{volumeDesc("cube", RGB(0.3 * tau / d), RGB(0.7 * tau / d)),
                                  makeCubeGrid("density", kN, kVoxel, 1.0f)}});
        const TrEstimate e = ratioTracking(media, ray, 0.0, kInfinity, 400000, uint64_t(tau * 10));
        expectWithin4Sigma(e, RGB(std::exp(-tau)), "tau = " + std::to_string(tau));
        EXPECT_GT(e.stdError.r, 0.0);
    }
}

TEST(Transmittance, RatioTrackingHeterogeneousAndChromatic) {
    // Density varies along x only, so the line integral is exact: τ = σ_t·v·Σ_i f(i).
    const auto f = [](int i, int, int) { return float(0.25 + 0.75 * ((i * 7) % 5) / 4.0); };
    double sumF = 0;
    for (int i = 0; i < kN; ++i) sumF += f(i, 0, 0);
    const RGB sigmaT(0.5, 1.5, 4.0);  // per unit density; σ_t·v·Σf = (0.5..4)·~0.56
    Media media = makeMedia({{volumeDesc("slabs", sigmaT * 0.5, sigmaT * 0.5),
                              makeCubeGrid("density", kN, kVoxel, f)}});
    const RGB tau = sigmaT * (kVoxel * sumF);
    const Ray ray{Vec3(-2, -0.15, 0.05), Vec3(1, 0, 0)};
    const TrEstimate e = ratioTracking(media, ray, 0.0, kInfinity, 400000, 11);
    expectWithin4Sigma(e, exp(tau * -1.0), "heterogeneous, chromatic");

    // A segment that starts and ends inside the medium (tMin > 0): only the plateau between.
    Media box = makeMedia({{volumeDesc("cube", RGB(0.0), RGB(2.0)), makeCubeGrid("density", kN, kVoxel, 1.0f)}});
    const TrEstimate inside = ratioTracking(box, ray, 1.7, 2.2, 400000, 12);
    expectWithin4Sigma(inside, RGB(std::exp(-2.0 * 0.5)), "segment inside the box");
    // From the centre outwards: half the thickness.
    const TrEstimate half = ratioTracking(box, {Vec3(0.05, 0.05, 0), Vec3(0, 0, -1)}, 0.0, kInfinity, 400000, 13);
    expectWithin4Sigma(half, RGB(std::exp(-2.0 * 0.5 * cubeThickness(kN, kVoxel))), "from the centre");
}

// ---------------------------------------------------------------------------------------------
// (c) The majorant grid is conservative
// ---------------------------------------------------------------------------------------------

namespace {

/// Two overlapping heterogeneous volumes: a sparse noisy cube with an active tile region, and a
/// rotated, scaled, coarser cube with chromatic coefficients.
Media heterogeneousMedia() {
    // Volume 0: 40³ voxels of 0.025, values in [0, 2] with empty regions, plus a dense tile.
    auto noisy = makeCubeGrid("density", 40, 0.025, [](int i, int j, int k) {
        const uint64_t h = mix64(uint64_t(i) * 73856093ULL ^ uint64_t(j) * 19349663ULL ^ uint64_t(k) * 83492791ULL);
        if ((i / 8 + j / 8 + k / 8) % 3 == 0) return 0.0f;  // empty leaves
        return float(double(h % 10000) / 5000.0);
    });
    noisy->tree().fill(openvdb::CoordBBox(openvdb::Coord(16, 16, 16), openvdb::Coord(23, 23, 23)), 3.0f, true);
    VolumeDesc a = volumeDesc("noisy", RGB(0.5, 1.0, 0.2), RGB(2.0, 1.0, 3.0), 0.3);

    // Volume 1: 12³ voxels of 0.08, rotated 30° about z and 20° about x, moved off-centre.
    auto coarse = makeCubeGrid("density", 12, 0.08, [](int i, int j, int k) {
        return float(0.2 + 0.1 * ((i + 2 * j + 3 * k) % 7));
    });
    VolumeDesc b = volumeDesc("coarse", RGB(1.0, 0.0, 4.0), RGB(0.5), -0.5);
    const double cz = std::cos(kPi / 6), sz = std::sin(kPi / 6), cx = std::cos(kPi / 9), sx = std::sin(kPi / 9);
    // M = T · Rx · Rz, row-major.
    b.transform = std::array<double, 16>{cz, -sz, 0, 0.2,
                                         cx * sz, cx * cz, -sx, -0.1,
                                         sx * sz, sx * cz, cx, 0.05,
                                         0, 0, 0, 1};
    b.keyPath = "volumes[1]";
    return makeMedia({{a, noisy}, {b, coarse}});
}

/// The cell of `g` holding p.
std::array<int, 3> cellOf(const MajorantGrid &g, const Vec3 &p) {
    std::array<int, 3> c{};
    for (int a = 0; a < 3; ++a) {
        const double size = (g.bounds().hi[a] - g.bounds().lo[a]) / g.res(a);
        c[a] = std::clamp(int(std::floor((p[a] - g.bounds().lo[a]) / size)), 0, g.res(a) - 1);
    }
    return c;
}

double cellMajorant(const MajorantGrid &g, const Vec3 &p) {
    const auto c = cellOf(g, p);
    return g.cell(c[0], c[1], c[2]);
}

/// A uniform point of the box.
Vec3 uniformIn(const Box3 &b, Rng &rng) {
    return {b.lo.x() + rng.uniform() * (b.hi.x() - b.lo.x()),
            b.lo.y() + rng.uniform() * (b.hi.y() - b.lo.y()),
            b.lo.z() + rng.uniform() * (b.hi.z() - b.lo.z())};
}

}  // namespace

TEST(MajorantGrid, BoundsSigmaTAtRandomPoints) {
    const Media media = heterogeneousMedia();
    ASSERT_FALSE(media.empty());
    ASSERT_GT(media.majorants().cellCount(), 1000u);
    Media::Accessor acc = media.accessor();
    const Box3 &b = media.bounds();
    Rng rng(5, 6);
    int violations = 0, inside = 0;
    for (int i = 0; i < 300000; ++i) {
        const Vec3 p = uniformIn(b, rng);
        const double st = media.sample(p, acc, false).sigmaT().maxComponent();
        if (st > 0) ++inside;
        const double maj = cellMajorant(media.majorants(), p);
        if (st > maj) {
            if (++violations <= 5)
                ADD_FAILURE() << "sigma_t " << st << " > majorant " << maj << " at " << p;
        }
    }
    EXPECT_EQ(violations, 0);
    EXPECT_GT(inside, 30000) << "the points should mostly see density";
}

TEST(MajorantGrid, MinorantsBoundSigmaTFromBelow) {
    // Residual ratio tracking (free_flight.h) needs σ_t ≥ the cell's minorant everywhere in the
    // cell (its weights stay in [0, 1]); and the minorants must be worth having: positive over
    // the dense tile and the coarse volume, whose voxels are all ≥ 0.2.
    const Media media = heterogeneousMedia();
    const MajorantGrid &g = media.majorants();
    Media::Accessor acc = media.accessor();
    const Box3 &b = media.bounds();
    Rng rng(9, 10);
    int violations = 0, positive = 0;
    for (int i = 0; i < 300000; ++i) {
        const Vec3 p = uniformIn(b, rng);
        const auto c = cellOf(g, p);
        const double minorant = g.minorant(c[0], c[1], c[2]);
        EXPECT_LE(minorant, g.cell(c[0], c[1], c[2]));
        positive += minorant > 0;
        const double st = media.sample(p, acc, false).sigmaT().minComponent();
        if (st < minorant && ++violations <= 5)
            ADD_FAILURE() << "sigma_t " << st << " < minorant " << minorant << " at " << p;
    }
    EXPECT_EQ(violations, 0);
    EXPECT_GT(positive, 3000) << "the minorants should be positive in the dense parts";
}

TEST(MajorantGrid, BoundsSigmaTAlongTheRayWalk) {
    // What the free-flight routine relies on: every segment the DDA iterator reports bounds
    // σ_t on that segment. Rays from outside and from inside the grid, in all directions.
    const Media media = heterogeneousMedia();
    Media::Accessor acc = media.accessor();
    const Box3 &b = media.bounds();
    const Vec3 c = b.center();
    const double radius = 0.5 * b.extent().length();
    Rng rng(7, 8);
    int violations = 0, segments = 0;
    double covered = 0, expectedLength = 0;
    for (int i = 0; i < 3000; ++i) {
        const double u = rng.uniform(), v = rng.uniform();
        const double z = 1 - 2 * u, r = std::sqrt(std::max(0.0, 1 - z * z));
        const Vec3 dir(r * std::cos(2 * kPi * v), r * std::sin(2 * kPi * v), z);
        Vec3 org = i % 2 ? c + Vec3(rng.uniform() - 0.5, rng.uniform() - 0.5, rng.uniform() - 0.5) * 0.5
                         : c - dir * (2 * radius) + Vec3(rng.uniform() - 0.5, rng.uniform() - 0.5, 0) * radius;
        if (i % 7 == 0) org = Vec3(org.x(), c.y(), org.z());  // some rays with a zero component
        const Ray ray{org, i % 7 == 0 ? Vec3(dir.x(), 0, dir.z()).unit() : dir};
        double t0, t1;
        if (b.intersect(ray, 0, kInfinity, t0, t1)) expectedLength += t1 - t0;
        MajorantGrid::Iterator it(media.majorants(), ray, 0.0, kInfinity);
        double a, e, maj, last = -1;
        while (it.next(a, e, maj)) {
            ++segments;
            EXPECT_GE(a, last - 1e-12);
            last = e;
            covered += e - a;
            for (int k = 0; k < 8; ++k) {
                const double t = a + (k + rng.uniform()) / 8 * (e - a);
                const double st = media.sample(ray.at(t), acc, false).sigmaT().maxComponent();
                if (st > maj && ++violations <= 5)
                    ADD_FAILURE() << "ray " << i << " t " << t << ": sigma_t " << st << " > majorant " << maj;
            }
        }
    }
    EXPECT_EQ(violations, 0);
    EXPECT_GT(segments, 10000);
    // The walk covers the whole chord of the bounds (nothing skipped).
    EXPECT_NEAR(covered, expectedLength, 1e-6 * expectedLength);
}

// ---------------------------------------------------------------------------------------------
// (d) The work local majorants and the roulette save (docs/performance.md, "Skip what the scene
//     does not need")
// ---------------------------------------------------------------------------------------------

namespace {

/// Tentative collisions sampleFreeFlight proposes over [tMin, tMax] of the ray, a mean over
/// `flights` (each one a null collision, so every flight walks the whole segment).
double meanTentativeCollisions(const Media &media, const Ray &ray, double tMin, double tMax, int flights) {
    Media::Accessor acc = media.accessor();
    uint64_t n = 0;
    for (int i = 0; i < flights; ++i) {
        Rng rng(91, uint64_t(i));
        sampleFreeFlight(media, acc, ray, tMin, tMax, rng, false, [&](double, const MediumPoint &, double) {
            ++n;
            return true;
        });
    }
    return double(n) / flights;
}

/// Density lookups transmittance() makes over [tMin, tMax] of the ray, a mean over `rays`.
double meanTransmittanceLookups(const Media &media, const Ray &ray, double tMin, double tMax, int rays) {
    Media::Accessor acc = media.accessor();
    for (int i = 0; i < rays; ++i) {
        Rng rng(92, uint64_t(i));
        transmittance(media, acc, ray, tMin, tMax, rng);
    }
    return double(acc.counts.densityLookups) / rays;
}

}  // namespace

TEST(SkipWorkMedia, LocalMajorantsMakeAThinRegionCheapBesideADenseOne) {
    // 64³ voxels of 1/16 (x from −2 to 2): density 0.01, and 1000 in the last 8 voxels along x.
    // σ_t = 100 a unit density: the thin part's σ_t is 1, the dense block's 1e5. A ray along x
    // through the thin part only, from x = −2.5 to 0.5 (1 unit short of the block).
    Media media = makeMedia({{volumeDesc("thin_and_dense", RGB(100.0), RGB(0.0)),
                              makeCubeGrid("density", 64, 1.0 / 16, [](int i, int, int) {
                                  return i >= 56 ? 1000.0f : 0.01f;
                              })}});
    const Ray ray{Vec3(-2.5, 0.1, -0.05), Vec3(1, 0, 0)};
    const double tMax = 3.0, tau = 2.5;  // the thin part spans x −2 … 0.5
    // One majorant for the whole grid (1e5 a unit) would propose 2.5e5 tentative collisions along
    // the segment; the local majorants propose what the thin medium itself does, ~τ = 2.5
    // (a majorant never falls below σ_t, so never fewer).
    const double tentative = meanTentativeCollisions(media, ray, 0.0, tMax, 4000);
    const double lookups = meanTransmittanceLookups(media, ray, 0.0, tMax, 4000);
    std::cout << "tentative collisions " << tentative << " a ray (tau " << tau << "), ratio-tracking lookups "
              << lookups << "\n";
    EXPECT_GT(tentative, 0.9 * tau);
    EXPECT_LT(tentative, 2.0 * tau);
    // The thin part is homogeneous: its cells' minorants equal their majorants, so ratio tracking
    // takes e^{−τ} in closed form there and looks up only in the cells at the grid's face, where
    // the minorant is 0; and the estimate is still exact.
    EXPECT_LT(lookups, 0.25 * tau);
    const TrEstimate e = ratioTracking(media, ray, 0.0, tMax, 20000, 93);
    expectWithin4Sigma(e, RGB(std::exp(-tau)), "thin part beside a dense block");
    EXPECT_NEAR(e.mean.r, std::exp(-tau), 1e-3);
}

TEST(SkipWorkMedia, RouletteOnLowTransmittanceSavesLookupsAndStaysUnbiased) {
    // A heterogeneous slab (density varies along x only, so τ is exact), τ ≈ 6 across. Ratio
    // tracking without roulette would look the density up all the way across (work ∝ τ); with
    // roulette below T = 0.1 (τ ≈ 2.3) most rays stop there and the survivors restart at T = 1.
    const auto f = [](int i, int, int) { return float(0.5 + ((i * 7) % 5) / 4.0); };
    double sumF = 0;
    for (int i = 0; i < 64; ++i) sumF += f(i, 0, 0);
    const double voxel = 1.0 / 16, sigma = 6.0 / (voxel * sumF);
    Media media = makeMedia({{volumeDesc("slab", RGB(sigma), RGB(0.0)), makeCubeGrid("density", 64, voxel, f)}});
    const Ray ray{Vec3(-3, 0.1, -0.05), Vec3(1, 0, 0)};
    // A sixth of the slab (from its face, 1 in τ: roulette has not started) against all of it.
    double sumPart = 0;
    for (int i = 0; i < 11; ++i) sumPart += f(i, 0, 0);
    const double tauPart = sigma * voxel * sumPart;  // ~1.0
    const double part = meanTransmittanceLookups(media, ray, 0.0, 1.0 + 11 * voxel, 20000);
    const double whole = meanTransmittanceLookups(media, ray, 0.0, kInfinity, 20000);
    std::cout << "lookups: " << part << " a ray across tau " << tauPart << ", " << whole << " across tau 6\n";
    ASSERT_GT(part, 1.0);
    // Without roulette: whole / part ≈ 6 / tauPart. With it: ~2.3 × (1 + 0.1 + …) / tauPart.
    EXPECT_LT(whole / part, 0.65 * 6.0 / tauPart) << "part " << part << ", whole " << whole;
    const TrEstimate e = ratioTracking(media, ray, 0.0, kInfinity, 400000, 94);
    expectWithin4Sigma(e, RGB(std::exp(-6.0)), "roulette across tau 6");
    EXPECT_GT(e.stdError.r, 0.0);
}
