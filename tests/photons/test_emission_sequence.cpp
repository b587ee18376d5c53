// Tests for photons/emission_sequence: the points are uniform and stratified (the first 2^m of
// them are a net in the pairs a light uses), depend only on (seed, index), and photons started
// from them carry the light's power as the random ones do, with less clumping; the photon pass
// keeps its power and its thread-count independence with the sequence.
#include "lights/environment_light.h"
#include "photons/emission_sequence.h"
#include "photons/photon_tracer.h"
#include "render/render_job.h"
#include "support/furnace.h"
#include "support/stats.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <vector>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int D = EmissionSequence::kDims;

/// Cells of a 32 × 32 grid over coordinates (a, b) of points 0 … 1023 that do not hold exactly one.
int cellsNotHoldingOne(EmissionSequence &s, int a, int b) {
    std::vector<int> count(32 * 32, 0);
    for (uint64_t i = 0; i < 1024; ++i) {
        double u[D];
        s.point(i, u);
        ++count[size_t(int(u[a] * 32) * 32 + int(u[b] * 32))];
    }
    int bad = 0;
    for (int c : count) bad += c != 1;
    return bad;
}

}  // namespace

TEST(EmissionSequence, PointsAreInTheUnitCubeAndDependOnSeedAndIndexOnly) {
    EmissionSequence a(7), b(7), c(8);
    double ua[D], ub[D], uc[D];
    for (uint64_t i : {0ULL, 1ULL, 2ULL, 1000ULL, 123456789ULL, 5000000000ULL}) {
        a.point(i, ua);
        b.point(i + 1, ub);  // b out of order: a point depends on its index alone
        b.point(i, ub);
        c.point(i, uc);
        bool differs = false;
        for (int d = 0; d < D; ++d) {
            EXPECT_GE(ua[d], 0.0);
            EXPECT_LT(ua[d], 1.0);
            EXPECT_EQ(ua[d], ub[d]) << "index " << i << " dim " << d;
            differs = differs || ua[d] != uc[d];
        }
        EXPECT_TRUE(differs) << "seeds 7 and 8 give the same point " << i;
    }
}

TEST(EmissionSequence, FirstPowerOfTwoPointsStratifyTheLightsPairs) {
    // The pairs EmissionSample's lights read (dims 1-2: a position or direction, 3-4: the
    // other) and the source choice with the first pair: one point in each of 32 × 32 cells,
    // whatever the seed's shift. A random set of 1024 points leaves ~37% of the cells empty.
    for (uint64_t seed : {0ULL, 1ULL, 99ULL}) {
        EmissionSequence s(seed);
        EXPECT_EQ(cellsNotHoldingOne(s, 1, 2), 0) << "seed " << seed;
        EXPECT_EQ(cellsNotHoldingOne(s, 3, 4), 0) << "seed " << seed;
        EXPECT_EQ(cellsNotHoldingOne(s, 0, 1), 0) << "seed " << seed;
    }
}

TEST(EmissionSequence, EachCoordinateIsUniform) {
    // Chi-square on 64 bins for 100003 points (not a power of two) in each dimension.
    EmissionSequence s(3);
    constexpr int kBins = 64, kN = 100003;
    std::vector<std::vector<double>> hist(D, std::vector<double>(kBins, 0.0));
    for (uint64_t i = 0; i < kN; ++i) {
        double u[D];
        s.point(i, u);
        for (int d = 0; d < D; ++d) hist[size_t(d)][size_t(u[d] * kBins)] += 1;
    }
    const std::vector<double> expected(kBins, double(kN) / kBins);
    for (int d = 0; d < D; ++d) {
        // A low-discrepancy set is far more even than a random one: its statistic is tiny, so
        // the test is that no bin is off by more than a handful (a random set: ~±40).
        for (int b = 0; b < kBins; ++b) EXPECT_NEAR(hist[size_t(d)][size_t(b)], expected[size_t(b)], 3.0) << "dim " << d;
        const Chi2Result r = chiSquare(hist[size_t(d)], expected);
        EXPECT_GT(r.pValue, 0.01) << "dim " << d;
    }
}

TEST(EmissionSequence, EnvironmentPhotonsCarryTheRadianceWithLessError) {
    // Photons from a uniform environment through a small sphere (as in test_lights), whose
    // power is L·4π·πρ² exactly: over 64 disjoint batches of 1024 photons (each a block of the
    // sequence) the batch estimates' rms error against it, from the sequence and from random
    // streams. A ball's indicator is a discontinuous integrand in 4-D, for which Sobol points
    // gain least; the photon map's frozen noise is of that kind (dense furnace, docs/accuracy.md:
    // rms per pixel 0.073 → 0.058 over 4 seeds). Measured here: 0.168 against 0.211, 0.80 of the
    // random error.
    auto l = std::make_unique<EnvironmentLight>(environmentLight(RGB(0.5)));
    l->prepare(Box3{Vec3(-1, -1, -1), Vec3(1, 1, 1)});
    const double rho = 0.25, expected = 0.5 * 4 * kPi * kPi * rho * rho;
    constexpr int kBatch = 1024, kBatches = 64;
    auto rmsError = [&](bool sobol, double &mean) {
        EmissionSequence seq(5);
        double sq = 0;
        mean = 0;
        for (int b = 0; b < kBatches; ++b) {
            double hit = 0;
            for (int i = 0; i < kBatch; ++i) {
                const uint64_t index = uint64_t(b) * kBatch + uint64_t(i);
                EmissionSample es;
                if (sobol) {
                    double u[D];
                    seq.point(index, u);
                    for (int k = 0; k < 4; ++k) es.u[k] = u[k + 1];
                } else {
                    Rng rng(5, index);
                    for (double &v : es.u) v = rng.uniform();
                }
                const PhotonEmission e = l->emitPhotonAt(es);
                const Vec3 oc = Vec3(0.1, -0.2, 0.3) - e.ray.org;
                const double t = oc.dot(e.ray.dir);
                if (t > 0 && (oc - e.ray.dir * t).length() < rho) hit += e.power.r / kBatch;
            }
            sq += (hit - expected) * (hit - expected) / kBatches;
            mean += hit / kBatches;
        }
        return std::sqrt(sq) / expected;
    };
    double meanRandom = 0, meanSobol = 0;
    const double errRandom = rmsError(false, meanRandom), errSobol = rmsError(true, meanSobol);
    std::cout << "[ sequence ] environment photons through a sphere, batches of " << kBatch
              << ": rms error random " << errRandom << ", sobol " << errSobol << " (relative)" << std::endl;
    EXPECT_NEAR(meanRandom, expected, 4 * errRandom * expected / std::sqrt(double(kBatches)));
    EXPECT_NEAR(meanSobol, expected, 4 * errSobol * expected / std::sqrt(double(kBatches)));
    EXPECT_LT(errSobol, 0.9 * errRandom);
}

TEST(EmissionSequence, PhotonPassKeepsThePowerAndTheThreadCountIndependence) {
    // The photon pass of a sun-and-sky cube with either sampler: the same stored power within
    // a few percent (both are unbiased), and with the sequence the same map with 1 and 2 threads
    // (three blocks of the pass).
    SceneDesc d = furnaceScene(0.3, 4.0, RenderSettings::Integrator::Photon, 20.0, 8);
    d.volumes[0].sigmaA = RGB(0.4);
    d.lights.push_back(directionalLight(Vec3(-0.5, -1.0, -0.3), RGB(3.0)));
    d.render.photons = 7700;  // stored: what 10000 emitted stored (three blocks of the pass)
    auto trace = [&](bool sobol, int threads) {
        d.render.photonSobol = sobol;
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, size_t(threads));
        PhotonPassStats stats;
        return tracePhotons(*Scene::load(d), d.render, stats, nullptr);
    };
    auto power = [](const std::vector<Photon> &v) {
        double sum = 0;
        for (const Photon &p : v) sum += p.flux().average();
        return sum;
    };
    const std::vector<Photon> random = trace(false, 2), one = trace(true, 1), two = trace(true, 2);
    ASSERT_GT(one.size(), size_t(1000));
    EXPECT_NEAR(power(one), power(random), 0.05 * power(random));
    ASSERT_EQ(one.size(), two.size());
    EXPECT_EQ(std::memcmp(one.data(), two.data(), one.size() * sizeof(Photon)), 0);
}
