// The dense copy GridMedium's lookups read (media/dense_copy.h): bit for bit the tree lookup
// (media/trilinear.h) wherever it answers, no answer outside its box, and refused over its
// budget; and the tree lookup within a float rounding of OpenVDB's BoxSampler.
#include "core/rng.h"
#include "media/dense_copy.h"
#include "media/trilinear.h"

#include <gtest/gtest.h>

#include <openvdb/tools/Interpolation.h>

#include <cmath>
#include <cstring>
#include <limits>

using namespace vdbp;

namespace {

/// A grid with leaves, an active tile, negative coordinates, a non-zero background and values
/// that differ voxel to voxel.
openvdb::FloatGrid::Ptr testGrid(float background) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(background);
    auto acc = grid->getAccessor();
    for (int x = -13; x < 11; ++x)
        for (int y = -5; y < 9; ++y)
            for (int z = -20; z < -3; ++z)
                acc.setValue(openvdb::Coord(x, y, z), float(std::sin(0.7 * x + 1.3 * y + 0.4 * z) + 1.5));
    grid->tree().addTile(1, openvdb::Coord(16, 0, -16), 0.75f, true);  // one 8³ tile
    return grid;
}

bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(DenseCopy, BitForBitTheTreesTrilinearLookupInsideItsBox) {
    for (float background : {0.0f, 0.5f}) {
        const auto grid = testGrid(background);
        const auto copy = DenseCopy::build(*grid, DenseCopy::kMaxBytes);
        ASSERT_NE(copy, nullptr);
        auto acc = grid->getConstAccessor();
        Rng rng(3, 4);
        int inside = 0, outside = 0;
        for (int n = 0; n < 200000; ++n) {
            // Over the box and a margin around it, and exactly on voxel centres now and then.
            Vec3 idx(-18 + 44 * rng.uniform(), -10 + 28 * rng.uniform(), -26 + 36 * rng.uniform());
            if (n % 7 == 0) idx = Vec3(std::round(idx[0]), std::round(idx[1]), std::round(idx[2]));
            double v = -1;
            const double tree = sampleTree(acc, idx);
            // BoxSampler rounds each of its three levels of lerps to float: within a few float
            // roundings (2^-24 ≈ 6e-8) of the stencil's values, which are at most 2.5 here.
            const double box = openvdb::tools::BoxSampler::sample(acc, idx);
            ASSERT_NEAR(tree, box, 4 * 6e-8 * 2.5) << idx;
            if (copy->sample(idx, v)) {
                ++inside;
                ASSERT_TRUE(sameBits(v, tree)) << idx << ": copy " << v << ", tree " << tree;
            } else {
                ++outside;
                EXPECT_EQ(v, -1.0) << "no answer leaves the value alone";
                // Only where the stencil leaves the box.
                const openvdb::CoordBBox &b = copy->box();
                bool out = false;
                for (int a = 0; a < 3; ++a) {
                    const double f = std::floor(idx[a]);
                    out = out || f < b.min()[a] || f + 1 > b.max()[a];
                }
                EXPECT_TRUE(out) << idx << " is inside the copy's box " << b;
            }
        }
        EXPECT_GT(inside, 100000);
        EXPECT_GT(outside, 10000);
    }
}

TEST(DenseCopy, NoAnswerForNaNOrHugePositions) {
    const auto grid = testGrid(0.0f);
    const auto copy = DenseCopy::build(*grid, DenseCopy::kMaxBytes);
    ASSERT_NE(copy, nullptr);
    double v = 0;
    EXPECT_FALSE(copy->sample(Vec3(std::nan(""), 0, -10), v));
    EXPECT_FALSE(copy->sample(Vec3(1e300, 0, -10), v));
    EXPECT_FALSE(copy->sample(Vec3(-1e19, 0, -10), v));
}

TEST(DenseCopy, NoneForAnEmptyGridOrOverItsBudget) {
    openvdb::initialize();
    EXPECT_EQ(DenseCopy::build(*openvdb::FloatGrid::create(0.0f), DenseCopy::kMaxBytes), nullptr);
    const auto grid = testGrid(0.0f);
    const auto copy = DenseCopy::build(*grid, DenseCopy::kMaxBytes);
    ASSERT_NE(copy, nullptr);
    EXPECT_EQ(copy->bytes(), uint64_t(copy->box().volume()) * sizeof(float));
    EXPECT_EQ(DenseCopy::build(*grid, copy->bytes() - 1), nullptr);
    EXPECT_NE(DenseCopy::build(*grid, copy->bytes()), nullptr);
    // Two voxels a million apart: a box of 1e18 voxels, never allocated.
    auto sparse = openvdb::FloatGrid::create(0.0f);
    sparse->tree().setValue(openvdb::Coord(0, 0, 0), 1.0f);
    sparse->tree().setValue(openvdb::Coord(1000000, 1000000, 1000000), 1.0f);
    EXPECT_EQ(DenseCopy::build(*sparse, UINT64_MAX), nullptr);
    // Voxels at both ends of the index range: a box whose voxel count overflows 64 bits.
    sparse->tree().setValue(openvdb::Coord(-2000000000, -2000000000, -2000000000), 1.0f);
    sparse->tree().setValue(openvdb::Coord(2000000000, 2000000000, 2000000000), 1.0f);
    EXPECT_EQ(DenseCopy::build(*sparse, UINT64_MAX), nullptr);
}

TEST(Trilinear, ExactOnAConstantStencilAndNeverOutsideItsValues) {
    // The majorant grid bounds the eight values of each stencil, and residual ratio tracking
    // takes a constant cell in closed form: a lookup must never exceed the stencil's maximum,
    // and must return a constant stencil's value exactly.
    Rng rng(5, 6);
    for (int n = 0; n < 100000; ++n) {
        float c[2][2][2];
        float lo = std::numeric_limits<float>::max(), hi = -lo;
        const float k = float(std::exp(40.0 * rng.uniform() - 20.0));
        for (auto &a : c)
            for (auto &b : a)
                for (float &x : b) {
                    x = n % 5 == 0 ? k : float(rng.uniform()) * k;
                    lo = std::min(lo, x);
                    hi = std::max(hi, x);
                }
        const double u = rng.uniform(), v = rng.uniform(), w = n % 3 ? rng.uniform() : 1.0;
        const double t = trilinear(c, u, v, w);
        ASSERT_GE(t, double(lo)) << n;
        ASSERT_LE(t, double(hi)) << n;
        if (n % 5 == 0) {
            ASSERT_EQ(t, double(k)) << n;
        }
    }
}
