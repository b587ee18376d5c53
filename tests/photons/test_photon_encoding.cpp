// The 20-byte stored photon (photons/photon.h): its octahedral direction and RGBE power decode
// to what was stored within their quantisation, the power's stochastic rounding is unbiased,
// and nothing non-finite comes out.
#include "core/rng.h"
#include "photons/photon.h"

#include <gtest/gtest.h>

#include <cmath>

using namespace vdbp;

TEST(PhotonEncoding, DirectionRoundTripsWithinAHundredMicroradians) {
    Rng rng(3, 1);
    double worst = 0;
    for (int i = 0; i < 200000; ++i) {
        const double z = 2 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform(), s = std::sqrt(1 - z * z);
        Vec3 d(s * std::cos(phi), s * std::sin(phi), z);
        if (i < 6) d = Vec3(i == 0 ? 1 : i == 1 ? -1 : 0, i == 2 ? 1 : i == 3 ? -1 : 0, i == 4 ? 1 : i == 5 ? -1 : 0);
        Photon p{};
        p.setDirection(d);
        const Vec3 e = p.direction();
        ASSERT_NEAR(e.length(), 1.0, 1e-12);
        worst = std::max(worst, std::acos(std::clamp(e.dot(d), -1.0, 1.0)));
    }
    std::cout << "worst direction error " << worst << " rad\n";
    EXPECT_LT(worst, 1e-4);  // measured 6.4e-5
}

TEST(PhotonEncoding, PowerKeepsEightBitsOfTheLargestChannelOverAWideRange) {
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
            // One unit of the shared exponent's last place: at most 1/128 of the largest channel.
            ASSERT_LE(std::abs(d[k] - c[k]), m / 128.0 + 1e-300) << i;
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
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(sum[k] / n / c[k], 1.0, k == 2 ? 2e-2 : 1e-3) << k;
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
