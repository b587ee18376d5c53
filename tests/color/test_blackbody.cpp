// Tests for color/blackbody: the emitted colour follows the Planckian locus (colour-science's
// values, tests/color/planckian_locus_table.h), both intensity modes, the cutoff, the table.
#include "color/blackbody.h"
#include "color/planckian_locus_table.h"
#include "core/error.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbp;
using vdbp_test::kPlanckianLocus;

namespace {

/// xy of an emitted RGB, taken back to CIE XYZ through the inverse of the table's matrix.
Xy xyOfEmitted(const BlackbodyTable &table, const RGB &rgb) {
    return xyOf(table.options().xyzToRgb.inverse() * rgb);
}

BlackbodyTable tableFor(const Mat3 &m, BlackbodyIntensity mode = BlackbodyIntensity::Normalized) {
    BlackbodyTable::Options o;
    o.xyzToRgb = m;
    o.intensity = mode;
    return BlackbodyTable(o);
}

}  // namespace

// The spectral integration itself against colour-science, far tighter than the 0.002 asked of
// the emitted colour below.
TEST(Blackbody, XyzMatchesColourScience) {
    for (const auto &p : kPlanckianLocus) {
        const Xy c = blackbodyChromaticity(p.kelvin);
        EXPECT_NEAR(c.x, p.x, 2e-6) << p.kelvin;
        EXPECT_NEAR(c.y, p.y, 2e-6) << p.kelvin;
        // Physical units: Y in W·sr⁻¹·m⁻² (ȳ-weighted radiance), to the table's 7 digits.
        EXPECT_NEAR(blackbodyXyz(p.kelvin).g / p.Y, 1.0, 1e-6) << p.kelvin;
    }
}

// ACEScg holds the whole locus from 1000 K to 12000 K: the looked-up colour, taken back to XYZ,
// lies on the Planckian locus within 0.002 in xy.
TEST(Blackbody, EmittedColourFollowsThePlanckianLocusInAcescg) {
    const BlackbodyTable table = tableFor(kXyzToAcescg);
    for (const auto &p : kPlanckianLocus) {
        const Xy c = xyOfEmitted(table, table(p.kelvin));
        EXPECT_NEAR(c.x, p.x, 0.002) << p.kelvin;
        EXPECT_NEAR(c.y, p.y, 0.002) << p.kelvin;
    }
}

// Rec.709 clips the locus below ~1900 K (negative blue); from 2000 K up the colour is exact.
TEST(Blackbody, EmittedColourFollowsThePlanckianLocusInRec709) {
    const BlackbodyTable table;  // the default: Rec.709, normalised
    for (const auto &p : kPlanckianLocus) {
        const RGB rgb = table(p.kelvin);
        EXPECT_GE(rgb.minComponent(), 0.0) << p.kelvin;
        if (p.kelvin < 2000) continue;
        const Xy c = xyOfEmitted(table, rgb);
        EXPECT_NEAR(c.x, p.x, 0.002) << p.kelvin;
        EXPECT_NEAR(c.y, p.y, 0.002) << p.kelvin;
    }
}

// D65 is a daylight, not a blackbody: it sits 0.0054 in xy (Duv +0.0032) above the locus at its
// correlated colour temperature 6504 K; the ACES white, ~6000 K, likewise. Each space's white is
// its RGB (1, 1, 1) (no adaptation between them), so a blackbody near a space's white is within
// 0.006 in xy of it and within 5 % of grey there, and the 6504 K blackbody is bluer than grey
// in ACEScg.
TEST(Blackbody, NearEachSpacesWhiteIsNearGrey) {
    struct Case {
        Mat3 m;
        double kelvin;
        Xy white;
    };
    for (const Case &c : {Case{kXyzToRec709, 6504.0, kWhiteD65}, Case{kXyzToAcescg, 6000.0, kWhiteAces}}) {
        const Xy xy = blackbodyChromaticity(c.kelvin);
        EXPECT_LT(std::hypot(xy.x - c.white.x, xy.y - c.white.y), 0.006) << c.kelvin;
        const RGB rgb = tableFor(c.m)(c.kelvin);
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(rgb[i], 1.0, 0.05) << c.kelvin << " K, channel " << i;
    }
    const RGB d65InAcescg = tableFor(kXyzToAcescg)(6504.0);
    EXPECT_GT(d65InAcescg.b, 1.08);
    EXPECT_LT(d65InAcescg.r, 1.01);
}

TEST(Blackbody, NormalizedModeHasLuminanceOne) {
    const BlackbodyTable table = tableFor(kXyzToAcescg);
    for (double k = 1000; k <= 20000; k += 250) {
        const RGB xyz = table.options().xyzToRgb.inverse() * table(k);
        EXPECT_NEAR(xyz.g, 1.0, 1e-3) << k;
    }
}

TEST(Blackbody, PhysicalModeIsSpectralRadianceInWattsPerSteradianPerSquareMetre) {
    const BlackbodyTable table = tableFor(kXyzToAcescg, BlackbodyIntensity::Physical);
    for (const auto &p : kPlanckianLocus) {
        const RGB xyz = table.options().xyzToRgb.inverse() * table(p.kelvin);
        EXPECT_NEAR(xyz.g / p.Y, 1.0, 2e-3) << p.kelvin;
    }
    // Hotter is brighter, strictly.
    double last = 0;
    for (double k = 500; k <= 40000; k += 137) {
        const double y = (table.options().xyzToRgb.inverse() * table(k)).g;
        EXPECT_GT(y, last) << k;
        last = y;
    }
}

TEST(Blackbody, TableAgreesWithExactEvaluation) {
    for (auto mode : {BlackbodyIntensity::Normalized, BlackbodyIntensity::Physical}) {
        const BlackbodyTable table = tableFor(kXyzToAcescg, mode);
        for (double k = 500; k <= 40000; k += 97.3) {
            const RGB a = table(k), b = table.evaluate(k);
            const double scale = b.maxComponent();
            for (int i = 0; i < 3; ++i)
                EXPECT_NEAR(a[i], b[i], 2e-3 * scale) << toString(mode) << " " << k << " K";
        }
    }
}

TEST(Blackbody, CutoffAndBadTemperaturesEmitNothing) {
    const BlackbodyTable table;
    EXPECT_TRUE(table(499.9).isBlack());
    EXPECT_TRUE(table(-10.0).isBlack());
    EXPECT_TRUE(table(std::nan("")).isBlack());
    EXPECT_FALSE(table(500.0).isBlack());
    EXPECT_FALSE(table(1e9).isBlack());  // clamped to 40000 K, still finite
    EXPECT_TRUE(table(1e9).isFinite());

    BlackbodyTable::Options o;
    o.cutoffK = 1200;
    const BlackbodyTable hot(o);
    EXPECT_TRUE(hot(1199.0).isBlack());
    EXPECT_FALSE(hot(1200.0).isBlack());
    o.cutoffK = -1;
    EXPECT_THROW(BlackbodyTable{o}, Error);
}

TEST(Blackbody, IntensityNames) {
    EXPECT_EQ(parseBlackbodyIntensity("normalized"), BlackbodyIntensity::Normalized);
    EXPECT_EQ(parseBlackbodyIntensity("physical"), BlackbodyIntensity::Physical);
    EXPECT_FALSE(parseBlackbodyIntensity("Physical").has_value());
    EXPECT_STREQ(toString(BlackbodyIntensity::Physical), "physical");
}

// The legacy entry point: Rec.709, normalised, 500 K.
TEST(Blackbody, DefaultTableIsRec709Normalized) {
    const BlackbodyTable &t = blackbody();
    EXPECT_EQ(t.options().intensity, BlackbodyIntensity::Normalized);
    EXPECT_EQ(t.options().cutoffK, kBlackbodyCutoffK);
    EXPECT_LT(t.options().xyzToRgb.maxAbsDiff(kXyzToRec709), 1e-15);
}
