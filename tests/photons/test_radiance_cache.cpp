// The radiance cache (photons/radiance_cache.h): at its lattice points it is the band-limited
// k-NN estimate times the density ratio, exactly (so its spherical harmonics and phase bands
// are right for every order and for a mixture of lobes); between them it interpolates without
// bias where the light is uniform; its values do not depend on the order threads fill it in.
#include "core/rng.h"
#include "photons/radiance_cache.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>
#include <tbb/parallel_for.h>

#include <cmath>
#include <vector>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 16;
constexpr double kVoxel = 1.0 / 16;

Vec3 randomDirection(Rng &rng) {
    const double z = 2 * rng.uniform() - 1, phi = 2 * kPi * rng.uniform(), s = std::sqrt(1 - z * z);
    return Vec3(s * std::cos(phi), s * std::sin(phi), z);
}

/// A blob medium (density falling from the centre) and photons uniform over its box, their
/// directions drawn around +x with some spread (so the higher bands are not zero).
struct CacheFixture {
    Media media;
    PhotonMap map;
    CacheFixture(size_t photons, uint64_t seed) {
        media = makeMedia({{volumeDesc("blob", RGB(0.5), RGB(4.0), 0.4),
                            makeBlobGrid("density", kN, kVoxel, 0.5)}});
        const Box3 &b = media.bounds();
        const Vec3 origin = b.lo;
        Rng rng(seed, 3);
        std::vector<Photon> v(photons);
        for (Photon &p : v) {
            for (int c = 0; c < 3; ++c)
                p.pos[c] = float((b.lo[c] + rng.uniform() * b.extent()[c]) - origin[c]);
            p.setFlux(RGB(1.0 + rng.uniform(), 1.0, 0.5 * rng.uniform()) * 1e-4, rng.uniform());
            p.setDirection((randomDirection(rng) + Vec3(1.2, 0, 0)).unitSafe());
        }
        map = PhotonMap(std::move(v), origin);
    }
    RadianceCache::Params params(int order) const {
        RadianceCache::Params p;
        p.k = 32;
        p.order = order;
        return p;
    }
};

/// The direct estimate the cache replaces: the band-limited, density-normalised k-NN estimate
/// (local-linear weights, × σ_s(x)/σ̄_s).
RGB directEstimate(const CacheFixture &f, const Vec3 &x, const Vec3 &dOut, const PhaseMix &phase,
                   int order, Media::Accessor &acc, PhotonMap::Scratch &scratch, double &r) {
    const RGB s = f.media.sample(x, acc, false).sigmaS;
    return f.map.estimateNormalized(x, dOut, phase, 32, 0.0, scratch, f.media, acc, s, true, &r, order);
}

}  // namespace

TEST(RadianceCache, LatticePointsAreTheBandLimitedEstimate) {
    const CacheFixture f(40000, 1);
    Media::Accessor acc = f.media.accessor();
    PhotonMap::Scratch scratch(32);
    PhaseMix mix;  // two lobes: the bands must be the weighted g^l
    mix.add(0.45, 2.0);
    mix.add(-0.3, 1.0);
    PhaseMix single;
    single.add(0.4, 1.0);
    for (int order = 0; order <= RadianceCache::kMaxOrder; ++order) {
        const RadianceCache cache(f.map, f.media, f.params(order));
        ASSERT_TRUE(cache.usable());
        const double h = cache.spacing();
        EXPECT_GT(h, 0.0);
        Rng rng(order + 10, 1);
        int checked = 0;
        for (int q = 0; q < 200; ++q) {
            // A lattice point inside the blob (where gathers happen).
            const Vec3 c = f.media.bounds().center();
            Vec3 x;
            for (int a = 0; a < 3; ++a) {
                const double u = (c[a] + (rng.uniform() - 0.5) * 0.5 - f.media.bounds().lo[a]) / h;
                x[a] = f.media.bounds().lo[a] + std::round(u) * h;
            }
            const MediumPoint mp = f.media.sample(x, acc, false);
            if (mp.sigmaS.isBlack()) continue;
            const Vec3 dOut = randomDirection(rng);
            for (const PhaseMix *phase : {&single, &mix}) {
                double r = 0, rc = 0;
                const RGB want = directEstimate(f, x, dOut, *phase, order, acc, scratch, r);
                RGB got;
                ASSERT_TRUE(cache.lookup(x, dOut, *phase, mp.sigmaS, acc, scratch, got, rc));
                EXPECT_NEAR(rc, r, 1e-5 * r);
                for (int ch = 0; ch < 3; ++ch)
                    EXPECT_NEAR(got[ch], want[ch], 2e-5 * (want.maxComponent() + 1e-12))
                        << "order " << order << " channel " << ch;
                ++checked;
            }
        }
        EXPECT_GT(checked, 100);
        EXPECT_GT(cache.filledPoints(), 0u);
        EXPECT_LE(cache.filledPoints(), cache.capacityPoints());
    }
}

TEST(RadianceCache, InterpolationIsUnbiasedInUniformLight) {
    // Uniform photons of one power and isotropic light: the σ_s-weighted estimate is constant,
    // so at random points (off the lattice) the cache and the direct estimate agree on average
    // and the cache, which averages 8 estimates, is not noisier.
    const CacheFixture f(100000, 2);
    const RadianceCache cache(f.map, f.media, f.params(0));
    ASSERT_TRUE(cache.usable());
    Media::Accessor acc = f.media.accessor();
    PhotonMap::Scratch scratch(32);
    const PhaseMix iso;
    Rng rng(5, 1);
    double sumC = 0, sumD = 0, sqC = 0, sqD = 0;
    int n = 0;
    for (int q = 0; q < 3000; ++q) {
        Vec3 x = f.media.bounds().center();
        for (int a = 0; a < 3; ++a) x[a] += (rng.uniform() - 0.5) * 0.4;
        const MediumPoint mp = f.media.sample(x, acc, false);
        if (mp.sigmaS.isBlack()) continue;
        double r = 0, rc = 0;
        const double d = directEstimate(f, x, Vec3(0, 0, 1), iso, 0, acc, scratch, r).average() /
                         mp.sigmaS.average();
        RGB e;
        ASSERT_TRUE(cache.lookup(x, Vec3(0, 0, 1), iso, mp.sigmaS, acc, scratch, e, rc));
        const double c = e.average() / mp.sigmaS.average();
        sumC += c, sumD += d, sqC += c * c, sqD += d * d;
        ++n;
    }
    ASSERT_GT(n, 2000);
    const double mC = sumC / n, mD = sumD / n;
    const double sdC = std::sqrt(sqC / n - mC * mC), sdD = std::sqrt(sqD / n - mD * mD);
    EXPECT_NEAR(mC / mD, 1.0, 0.01);
    EXPECT_LT(sdC, sdD);
}

TEST(RadianceCache, ValuesDoNotDependOnTheThreadsThatFillIt) {
    const CacheFixture f(20000, 3);
    const RadianceCache serial(f.map, f.media, f.params(2)), parallel(f.map, f.media, f.params(2));
    ASSERT_TRUE(serial.usable());
    constexpr int kQueries = 4000;
    std::vector<Vec3> xs(kQueries), ds(kQueries);
    Rng rng(9, 1);
    for (int i = 0; i < kQueries; ++i) {
        xs[i] = f.media.bounds().center();
        for (int a = 0; a < 3; ++a) xs[i][a] += (rng.uniform() - 0.5) * 0.6;
        ds[i] = randomDirection(rng);
    }
    PhaseMix phase;
    phase.add(0.3, 1.0);
    std::vector<RGB> a(kQueries), b(kQueries);
    {
        Media::Accessor acc = f.media.accessor();
        PhotonMap::Scratch scratch(32);
        for (int i = kQueries - 1; i >= 0; --i) {  // the other order
            double r;
            const RGB s = f.media.sample(xs[i], acc, false).sigmaS;
            if (!serial.lookup(xs[i], ds[i], phase, s, acc, scratch, a[i], r)) a[i] = RGB(-1.0);
        }
    }
    tbb::parallel_for(0, kQueries, [&](int i) {
        Media::Accessor acc = f.media.accessor();
        PhotonMap::Scratch scratch(32);
        double r;
        const RGB s = f.media.sample(xs[i], acc, false).sigmaS;
        if (!parallel.lookup(xs[i], ds[i], phase, s, acc, scratch, b[i], r)) b[i] = RGB(-1.0);
    });
    for (int i = 0; i < kQueries; ++i)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(a[i][c], b[i][c]) << i;
    EXPECT_EQ(serial.filledPoints(), parallel.filledPoints());
}

TEST(RadianceCache, SpacingGrowsToFitTheMemoryBudget) {
    const CacheFixture f(20000, 4);
    RadianceCache::Params p = f.params(2);
    const RadianceCache free(f.map, f.media, p);
    ASSERT_TRUE(free.usable());
    p.memoryBudget = free.capacityBytes() / 4;
    const RadianceCache tight(f.map, f.media, p);
    ASSERT_TRUE(tight.usable());
    EXPECT_GT(tight.spacing(), free.spacing());
    EXPECT_LE(tight.capacityBytes(), p.memoryBudget);
    p.memoryBudget = 1;  // nothing fits: not usable, and the integrator takes the direct estimate
    EXPECT_FALSE(RadianceCache(f.map, f.media, p).usable());
}

// "auto": the lowest order whose first band left out, |g|^(L+1), weighs at most 0.08; none
// where even the highest order leaves out more.
TEST(RadianceCache, AutoOrderIsTheLowestWhoseOmittedBandIsLight) {
    for (int i = 0; i <= 99; ++i) {
        const double g = i / 100.0;
        const int L = RadianceCache::autoOrder(g);
        EXPECT_EQ(L, RadianceCache::autoOrder(-g)) << "g " << g;
        if (L < 0) {
            EXPECT_GT(std::pow(g, RadianceCache::kMaxOrder + 1), RadianceCache::kMaxOmittedBand) << "g " << g;
            continue;
        }
        EXPECT_LE(std::pow(g, L + 1), RadianceCache::kMaxOmittedBand) << "g " << g;
        if (L > 0) {
            EXPECT_GT(std::pow(g, L), RadianceCache::kMaxOmittedBand) << "g " << g;
        }
    }
    EXPECT_EQ(RadianceCache::autoOrder(0.0), 0);
    EXPECT_EQ(RadianceCache::autoOrder(0.3), 2);
    EXPECT_EQ(RadianceCache::autoOrder(0.5), 3);
    EXPECT_EQ(RadianceCache::autoOrder(0.6), 4);
    EXPECT_EQ(RadianceCache::autoOrder(0.65), -1);
}
