// Tests for media/phase_hg.h: the Henyey–Greenstein pdf is normalised, its sampler draws
// directions with exactly that density (chi-square over cosθ × azimuth bins, 1e6 samples,
// Šidák-corrected), and PhaseMix samples and evaluates the same mixture.
#include "media/phase_hg.h"

#include "core/rng.h"
#include "support/stats.h"

#include <gtest/gtest.h>

#include <vector>

using namespace vdbp;
using namespace vdbp::test;

namespace {

const std::vector<double> kGs = {-0.999, -0.9, -0.5, 0.0, 0.3, 0.9, 0.999};

// Every chi-square test in this file shares one family-wise level of 0.01.
constexpr int kChi2Tests = 7 /*g: cosθ×φ*/ + 7 /*g: φ alone*/ + 2 /*mixtures*/;
const double kAlpha = sidak(0.01, kChi2Tests);

constexpr int kSamples = 1000000;
constexpr int kCosBins = 40, kPhiBins = 16;

/// cosθ bin edges, graded towards the peak of the lobe (μ = 1 for g > 0, −1 for g < 0) so
/// that even g = ±0.999 spreads over many bins: μ_k = 1 − 2(1 − k/B)³ for g > 0.
std::vector<double> cosEdges(double g) {
    std::vector<double> e(kCosBins + 1);
    for (int k = 0; k <= kCosBins; ++k) {
        const double x = double(k) / kCosBins;
        if (g > 0.05) e[size_t(k)] = 1.0 - 2.0 * std::pow(1.0 - x, 3.0);
        else if (g < -0.05) e[size_t(k)] = -1.0 + 2.0 * std::pow(x, 3.0);
        else e[size_t(k)] = -1.0 + 2.0 * x;
    }
    e.front() = -1.0;
    e.back() = 1.0;
    return e;
}

int findBin(const std::vector<double> &edges, double v) {
    const auto it = std::upper_bound(edges.begin(), edges.end(), v);
    const int i = int(it - edges.begin()) - 1;
    return std::clamp(i, 0, int(edges.size()) - 2);
}

/// An orthonormal frame of our own around `axis` (not coordinateSystem, to test it too).
void frame(const Vec3 &axis, Vec3 &s, Vec3 &t) {
    const Vec3 helper = std::abs(axis.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    s = axis.cross(helper).unit();
    t = axis.cross(s);
}

struct Histograms {
    std::vector<double> joint, phi;  // (cos bin, φ bin) and φ alone (64 bins)
};

/// Draws kSamples directions with `sample(dIn, u1, u2)` and bins (dIn·dOut, azimuth).
template <class Sampler>
Histograms sampleHistograms(const Vec3 &dIn, const std::vector<double> &edges, Sampler &&sample,
                            uint64_t seed) {
    Histograms h;
    h.joint.assign(size_t(kCosBins) * kPhiBins, 0.0);
    h.phi.assign(64, 0.0);
    Vec3 s, t;
    frame(dIn, s, t);
    Rng rng(seed, 0x9a5e);
    for (int i = 0; i < kSamples; ++i) {
        const double u1 = rng.uniform(), u2 = rng.uniform();
        const Vec3 d = sample(dIn, u1, u2);
        EXPECT_NEAR(d.length(), 1.0, 1e-9);
        const double mu = std::clamp(d.dot(dIn), -1.0, 1.0);
        double phi = std::atan2(d.dot(t), d.dot(s));
        if (phi < 0) phi += 2.0 * kPi;
        const int pb = std::min(kPhiBins - 1, int(phi / (2.0 * kPi) * kPhiBins));
        h.joint[size_t(findBin(edges, mu)) * kPhiBins + size_t(pb)] += 1;
        h.phi[size_t(std::min(63, int(phi / (2.0 * kPi) * 64)))] += 1;
    }
    return h;
}

/// Expected joint counts from a pdf over the sphere that depends on cosθ only.
std::vector<double> expectedJoint(const std::vector<double> &edges,
                                  const std::function<double(double)> &pdfOfCos) {
    std::vector<double> e(size_t(kCosBins) * kPhiBins);
    for (int b = 0; b < kCosBins; ++b) {
        // P(bin) = ∫ pdf dω = 2π ∫ pdf dμ; each azimuth bin gets 1/kPhiBins of it.
        const double p = 2.0 * kPi * integrate(pdfOfCos, edges[size_t(b)], edges[size_t(b) + 1], 1e-12);
        for (int q = 0; q < kPhiBins; ++q) e[size_t(b) * kPhiBins + size_t(q)] = kSamples * p / kPhiBins;
    }
    return e;
}

const Vec3 kDirections[] = {Vec3(0.3, -0.5, 0.8).unit(), Vec3(0, 0, -1), Vec3(0, 0, 1),
                            Vec3(-1, 0, 0), Vec3(0.6, 0.64, -0.48).unit(), Vec3(0, 1, 0),
                            Vec3(-0.2, -0.9, 0.1).unit()};

}  // namespace

TEST(PhaseHG, PdfIntegratesToOne) {
    for (double g : kGs) {
        const double total = 2.0 * kPi * integrate([&](double mu) { return hgPdf(g, mu); }, -1, 1, 1e-10);
        EXPECT_NEAR(total, 1.0, 1e-3) << "g = " << g;
    }
}

TEST(PhaseHG, PdfMatchesClosedForm) {
    // p(μ) = (1 − g²) / (4π (1 + g² − 2gμ)^{3/2}); forward lobe for g > 0.
    for (double g : kGs)
        for (double mu : {-1.0, -0.5, 0.0, 0.25, 0.9, 1.0}) {
            const double expected = (1 - g * g) / (4 * kPi * std::pow(1 + g * g - 2 * g * mu, 1.5));
            EXPECT_NEAR(hgPdf(g, mu), expected, 1e-9 * expected) << "g = " << g << " mu = " << mu;
        }
    EXPECT_GT(hgPdf(0.5, 1.0), hgPdf(0.5, -1.0));  // g > 0 scatters forward
    EXPECT_NEAR(hgPdf(0.0, 0.3), kInv4Pi, 1e-15);
}

TEST(PhaseHG, SampledCosineIsInRangeAndMonotone) {
    // An inverse CDF: monotone in u. (Its direction is not the same for every g: the
    // isotropic branch |g| < 1e-3 returns 1 − 2u, the HG branch increases with u.)
    for (double g : kGs) {
        const double first = hgSampleCos(g, 0.0), last = hgSampleCos(g, 0x1.fffffffffffffp-1);
        EXPECT_NEAR(std::abs(last - first), 2.0, 1e-6) << "g = " << g << ": covers [-1, 1]";
        const double sign = last > first ? 1.0 : -1.0;
        double prev = first;
        for (int i = 1; i <= 1000; ++i) {
            const double u = std::min(double(i) / 1000, 0x1.fffffffffffffp-1);
            const double c = hgSampleCos(g, u);
            ASSERT_GE(c, -1.0);
            ASSERT_LE(c, 1.0);
            EXPECT_GE(sign * (c - prev), -1e-12) << "g = " << g << " u = " << u;
            prev = c;
        }
    }
}

TEST(PhaseHG, SampledDirectionsMatchPdfChiSquare) {
    for (size_t gi = 0; gi < kGs.size(); ++gi) {
        const double g = kGs[gi];
        const Vec3 dIn = kDirections[gi];
        const std::vector<double> edges = cosEdges(g);
        PhaseMix phase;
        phase.add(g, 1.0);
        const Histograms h = sampleHistograms(
            dIn, edges, [&](const Vec3 &d, double u1, double u2) { return phase.sample(d, u1, u2); },
            100 + gi);

        const Chi2Result joint =
            chiSquare(h.joint, expectedJoint(edges, [&](double mu) { return hgPdf(g, mu); }));
        EXPECT_GT(joint.pValue, kAlpha) << "g = " << g << ": cosθ × φ: " << joint.describe();
        EXPECT_GT(joint.dof, 100) << "g = " << g << ": too few populated bins to mean anything";

        const std::vector<double> uniform(64, double(kSamples) / 64);
        const Chi2Result phi = chiSquare(h.phi, uniform);
        EXPECT_GT(phi.pValue, kAlpha) << "g = " << g << ": azimuth: " << phi.describe();
    }
}

TEST(PhaseHG, Chi2DetectsAWrongSampler) {
    // Sanity check of the test itself: samples from g = 0.3 against the pdf of g = 0.33 fail.
    const double g = 0.3;
    const std::vector<double> edges = cosEdges(g);
    const Histograms h = sampleHistograms(
        Vec3(0, 0, 1), edges,
        [&](const Vec3 &d, double u1, double u2) { return directionAround(d, hgSampleCos(g, u1), u2); }, 7);
    const Chi2Result r = chiSquare(h.joint, expectedJoint(edges, [&](double mu) { return hgPdf(0.33, mu); }));
    EXPECT_LT(r.pValue, 1e-6) << r.describe();
}

TEST(PhaseMix, TwoLobeEvalIsTheWeightedMixture) {
    PhaseMix m;
    m.add(0.8, 2.0);   // weights need not sum to 1
    m.add(-0.4, 6.0);
    ASSERT_EQ(m.n, 2);
    EXPECT_DOUBLE_EQ(m.total(), 8.0);
    const Vec3 dIn = Vec3(0.2, 0.3, -0.9).unit();
    Rng rng(3, 4);
    for (int i = 0; i < 100; ++i) {
        const Vec3 dOut = directionAround(dIn, 2 * rng.uniform() - 1, rng.uniform());
        const double mu = dIn.dot(dOut);
        EXPECT_NEAR(m.eval(dIn, dOut), 0.25 * hgPdf(0.8, mu) + 0.75 * hgPdf(-0.4, mu), 1e-12);
        // Reciprocity: light reversed along the same two directions.
        EXPECT_NEAR(m.eval(dIn, dOut), m.eval(-dOut, -dIn), 1e-12);
    }
    const double total = 2.0 * kPi * integrate([&](double mu) {
        return m.eval(Vec3(0, 0, 1), directionAround(Vec3(0, 0, 1), mu, 0.0));
    }, -1, 1, 1e-10);
    EXPECT_NEAR(total, 1.0, 1e-6);

    // No lobe at all (no scattering there): isotropic.
    EXPECT_NEAR(PhaseMix().eval(dIn, dIn), kInv4Pi, 1e-15);
    PhaseMix zero;
    zero.add(0.9, 0.0);  // zero-weight lobes are ignored
    EXPECT_EQ(zero.n, 0);
}

TEST(PhaseMix, TwoLobeSamplesMatchEvalChiSquare) {
    struct Case { double g0, w0, g1, w1; };
    const Case cases[] = {{0.8, 0.3, -0.4, 0.7}, {0.95, 5.0, 0.2, 1.0}};
    int ci = 0;
    for (const Case &c : cases) {
        PhaseMix m;
        m.add(c.g0, c.w0);
        m.add(c.g1, c.w1);
        const Vec3 dIn = kDirections[size_t(ci)];
        const Vec3 ref = Vec3(0, 0, 1);
        std::vector<double> edges(kCosBins + 1);
        for (int k = 0; k <= kCosBins; ++k) edges[size_t(k)] = -1.0 + 2.0 * k / kCosBins;
        // Two peaks (one per lobe): graded edges would favour one, so use uniform ones.
        const Histograms h = sampleHistograms(
            dIn, edges, [&](const Vec3 &d, double u1, double u2) { return m.sample(d, u1, u2); }, 900 + ci);
        const auto pdf = [&](double mu) { return m.eval(ref, directionAround(ref, mu, 0.0)); };
        const Chi2Result r = chiSquare(h.joint, expectedJoint(edges, pdf));
        EXPECT_GT(r.pValue, kAlpha) << "mixture " << ci << ": " << r.describe();
        ++ci;
    }
}
