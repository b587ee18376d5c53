// The 18-byte stored photon (photons/photon.h): its 12-bit octahedral direction and 3-byte
// shared-exponent power decode to what was stored within their quantisation, the power's
// stochastic rounding is unbiased channel by channel, the position is the float stored, and
// nothing non-finite comes out.
#include "core/rng.h"
#include "photons/photon.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace vdbp;

TEST(PhotonEncoding, DirectionRoundTripsWithinAMilliradian) {
    Rng rng(3, 1);
    double worst = 0, sum2 = 0;
    const int n = 200000;
    for (int i = 0; i < n; ++i) {
        const double z = 2 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform(), s = std::sqrt(1 - z * z);
        Vec3 d(s * std::cos(phi), s * std::sin(phi), z);
        if (i < 6) d = Vec3(i == 0 ? 1 : i == 1 ? -1 : 0, i == 2 ? 1 : i == 3 ? -1 : 0, i == 4 ? 1 : i == 5 ? -1 : 0);
        Photon p{};
        p.setDirection(d);
        const Vec3 e = p.direction();
        ASSERT_NEAR(e.length(), 1.0, 1e-12);
        const double err = std::acos(std::clamp(e.dot(d), -1.0, 1.0));
        worst = std::max(worst, err);
        sum2 += err * err;
    }
    const double rms = std::sqrt(sum2 / n);
    std::cout << "direction error: worst " << worst << " rad, rms " << rms << " rad\n";
    // The bounds photon.h quotes against the Henyey–Greenstein lobe's width.
    EXPECT_LT(worst, 7.5e-4);  // measured 6.8e-4
    EXPECT_LT(rms, 4e-4);      // measured 3.7e-4
}

TEST(PhotonEncoding, IsEighteenPackedBytesAndKeepsThePositionFloat) {
    static_assert(sizeof(Photon) == 18 && alignof(Photon) == 1);
    std::vector<Photon> v(3);
    v[1].pos[0] = 1e-7f;
    v[1].pos[1] = -12345.678f;
    v[1].pos[2] = 3.0f;
    EXPECT_EQ(v[1].position(), Vec3(double(1e-7f), double(-12345.678f), 3.0));
    EXPECT_EQ(float(v[0].pos[0]), 0.0f);  // value-initialised
    EXPECT_TRUE(v[0].flux().isBlack());
}

TEST(PhotonEncoding, PowerKeepsFourBitsOfTheLargestChannelOverAWideRange) {
    Rng rng(5, 2);
    for (int i = 0; i < 100000; ++i) {
        const double scale = std::ldexp(1.0, int(rng.uniform() * 200) - 120);  // 2^-120 … 2^80
        const RGB c(rng.uniform() * scale, rng.uniform() * scale, rng.uniform() * scale);
        Photon p{};
        p.setFlux(c, rng.uniform());
        const RGB d = p.flux();
        const double m = c.maxComponent();
        for (int k = 0; k < 3; ++k) {
            ASSERT_TRUE(std::isfinite(d[k]) && d[k] >= 0);
            // One unit of the shared exponent's last place: at most 1/16 of the largest channel,
            // 2/31 where it rounded up into the next exponent.
            ASSERT_LE(std::abs(d[k] - c[k]), m * 2 / 31 + 1e-300) << i;
        }
    }
}

TEST(PhotonEncoding, DitheredPowerIsUnbiasedForEqualPhotons) {
    // A grey medium: every photon carries the same power. Rounding to nearest would put every
    // one the same way off; the dithered rounding averages to the power itself.
    const RGB c(0.0123456, 0.00777, 0.0001234);
    RGB sum(0.0);
    const int n = 100000;
    Rng rng(7, 3);
    for (int i = 0; i < n; ++i) {
        Photon p{};
        p.setFlux(c, rng.uniform());
        sum += p.flux();
    }
    // Standard errors of the mean (5-bit mantissas: red sits at 25.3 units of the last place,
    // green at 15.9, blue at 0.25): 6e-5, 1e-4 and 5.5e-3.
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(sum[k] / n / c[k], 1.0, k == 2 ? 2e-2 : 2e-3) << k;
}

TEST(PhotonEncoding, DitheredPowerIsUnbiasedWhereTheLargestChannelRoundsUp) {
    // 31.9 units of the top mantissa: rounding up carries into the next exponent, where every
    // channel is rounded again; each channel's mean must still be what was stored.
    const RGB c(std::ldexp(31.9, -5), std::ldexp(7.3, -5), std::ldexp(0.05, -5));
    RGB sum(0.0);
    const int n = 200000;
    Rng rng(9, 4);
    for (int i = 0; i < n; ++i) {
        Photon p{};
        p.setFlux(c, rng.uniform());
        sum += p.flux();
    }
    EXPECT_NEAR(sum[0] / n / c[0], 1.0, 1e-3);
    EXPECT_NEAR(sum[1] / n / c[1], 1.0, 5e-3);
    EXPECT_NEAR(sum[2] / n / c[2], 1.0, 0.1);
    Photon p{};
    p.setFlux(c);  // round to nearest: 32 units → the next exponent, exactly
    EXPECT_NEAR(p.flux().r, 1.0, 1e-12);
}

TEST(PhotonEncoding, NothingNonFiniteOrNegativeComesOut) {
    for (const RGB c : {RGB(0.0), RGB(-1.0), RGB(NAN), RGB(INFINITY), RGB(1e-300), RGB(1e300), RGB(1, -1, 0)}) {
        Photon p{};
        p.setFlux(c);
        const RGB d = p.flux();
        for (int k = 0; k < 3; ++k) EXPECT_TRUE(std::isfinite(d[k]) && d[k] >= 0) << c[k];
    }
    Photon p{};
    p.setDirection(Vec3(0, 0, 0));
    EXPECT_TRUE(std::isfinite(p.direction().length()));
}
