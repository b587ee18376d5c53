// White furnace for the path tracer across phase functions and optical depths: a non-absorbing
// cube (albedo 1) inside a visible environment of radiance 1 must look like the environment,
// L = 1, for every g and every density. g ∈ {−0.9, 0, 0.9}, optical depth across the cube
// τ ∈ {1e-3, 1e-2, 0.1, 1, 10, 100, 1000}. (test_furnace.cpp checks both integrators at τ 1
// and 4; this file is the path tracer's sweep.)
//
// The camera is close enough that every pixel sees the cube, so the image mean is the mean over
// the cube. Checks: image mean within 1% of 1 (the furnace's bound), and within 5 standard errors
// of 1 (the stderr from the spread of the pixel values, each pixel an independent estimate); the
// scattered part (direct + indirect AOVs) equals 1 − transmittance within 5 standard errors
// where enough paths scatter for that to mean something (τ ≥ 0.1); no pixel is NaN or negative.
//
// Cost: a camera path that enters a cube of optical depth τ makes ~τ scattering events before it
// leaves (a 1D random walk from the face, absorbed only at the faces), each with a next-event
// ratio-tracking shadow ray, so spp falls with τ (up to τ = 10, about a second a case).
// Measured (Release, seed 0, 8×8 pixels, on a loaded 2-core machine; mean ± stderr, CPU time),
// with the environment shared between next-event estimation and escaping paths (MIS,
// path_integrator.h), which halved every stderr below against next-event estimation alone:
//   τ     spp    g = −0.9               g = 0                  g = 0.9                 CPU
//   1e-3    64   1.00000                1.00000                1.00000                 < 0.01 s
//   1e-2   256   1.00002                0.99995                0.99999                 < 0.01 s
//   0.1   2048   0.99993 ± 0.00012      1.00012 ± 0.00010      1.00012 ± 0.00011       0.04 s
//   1     4096   0.9998 ± 0.0006        0.9997 ± 0.0006        0.9999 ± 0.0006         0.25 s
//   10    2048   1.0013 ± 0.0017        1.0016 ± 0.0015        0.9996 ± 0.0014         0.9 s
//   100   1024   0.9985 ± 0.0018        0.9965 ± 0.0018        1.0021 ± 0.0018         4 s
//   1000   640   0.9956 ± 0.0021        0.9971 ± 0.0027        0.9998 ± 0.0016         17–20 s
// (Before the MIS, at τ = 100 / 1000 and 320 / 40 spp: stderr 0.0065–0.0079 / 0.017–0.025.)
#include "io/read_sandbox.h"
#include "support/furnace.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <iostream>
#include <sstream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kRes = 8;

struct FurnaceCase {
    double g, tau;
    int spp;
    double tolerance;  ///< on |image mean − 1|: 1% where it is affordable
};
void PrintTo(const FurnaceCase &c, std::ostream *os) { *os << "g=" << c.g << " tau=" << c.tau; }

std::string caseName(const testing::TestParamInfo<FurnaceCase> &info) {
    return furnaceCaseName(info.param.g, info.param.tau);
}

class PathFurnace : public testing::TestWithParam<FurnaceCase> {
protected:
    static bool reduced(const FurnaceCase &c) { return c.tau >= 100 && builtWithAddressSanitizer(); }
    /// The albedo-1 cube seen from +z, slightly off-axis; the view (14°) stays inside the cube.
    static SceneDesc scene(const FurnaceCase &c) {
        SceneDesc d = furnaceScene(c.g, c.tau, RenderSettings::Integrator::Path, 14.0, kRes);
        d.render.spp = reduced(c) ? c.spp / (c.tau >= 1000 ? 32 : 8) : c.spp;
        return d;
    }
};

/// Mean and standard error of per-pixel values (R, G, B averaged per pixel).
struct PixelStats {
    double mean = 0, stdError = 0, min = kInfinity, max = -kInfinity;
    bool finite = true;
};
template <class F>
PixelStats pixelStats(const Image &img, F &&value) {
    PixelStats s;
    double sum = 0, sum2 = 0;
    const int n = img.width * img.height;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const double v = value(x, y);
            s.finite = s.finite && std::isfinite(v);
            sum += v;
            sum2 += v * v;
            s.min = std::min(s.min, v);
            s.max = std::max(s.max, v);
        }
    s.mean = sum / n;
    s.stdError = std::sqrt(std::max(0.0, sum2 / n - s.mean * s.mean) / (n - 1));
    return s;
}

double aov(const Image &img, const char *layer, int x, int y) {
    const size_t i = size_t(y) * img.width + x;
    return (double(img.aovs.at(std::string(layer) + ".R")[i]) + img.aovs.at(std::string(layer) + ".G")[i] +
            img.aovs.at(std::string(layer) + ".B")[i]) / 3.0;
}

}  // namespace

TEST_P(PathFurnace, ImageMeanIsOne) {
    const FurnaceCase c = GetParam();
    const auto start = std::chrono::steady_clock::now();
    const std::clock_t cpuStart = std::clock();
    TestRenderer r(scene(c));
    const Image img = r.render();
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double cpu = double(std::clock() - cpuStart) / CLOCKS_PER_SEC;

    const PixelStats L = pixelStats(img, [&](int x, int y) { return pixelValue(img, x, y); });
    // Scattered light against what the cube took out of the background, per pixel.
    const PixelStats diff = pixelStats(img, [&](int x, int y) {
        return aov(img, "direct", x, y) + aov(img, "indirect", x, y) - (1.0 - aov(img, "transmittance", x, y));
    });
    const PixelStats T = pixelStats(img, [&](int x, int y) { return aov(img, "transmittance", x, y); });
    std::cout << "[ furnace  ] path g=" << c.g << " tau=" << c.tau << " spp " << r.settings().spp << ": mean "
              << L.mean << " +- " << L.stdError << " (min " << L.min << ", max " << L.max
              << "), transmittance " << T.mean << ", scattered − (1 − T) " << diff.mean << " +- "
              << diff.stdError << ", " << seconds << " s (cpu " << cpu << " s)" << std::endl;

    EXPECT_TRUE(L.finite);
    EXPECT_GE(L.min, 0.0);
    EXPECT_NEAR(L.mean, 1.0, reduced(c) ? 0.05 : c.tolerance);
    // The cube is really there: its transmittance is e^{−τ·(path length)} ≤ e^{−τ}.
    EXPECT_LT(T.mean, std::exp(-c.tau) + 0.01);
    // Below τ = 0.1 few paths scatter and the rare second scatterings make the pixel values so
    // skewed that their spread underestimates the error: no σ-based checks there.
    if (c.tau >= 0.1) {
        EXPECT_NEAR(L.mean, 1.0, 5 * L.stdError);
        EXPECT_NEAR(diff.mean, 0.0, 5 * diff.stdError);
    }
}

// spp per optical depth: ≲ 2 s a case on 2 cores up to τ = 10. At τ = 100 and 1000 a path costs
// ~0.1 ms and ~0.7 ms (it scatters ~τ times) and carries a per-sample standard deviation of
// ~0.5 (~1 before the environment's MIS): 1% there takes the spp below, several seconds a case.
// Under AddressSanitizer (~10× slower) those two depths run at 1/8 and 1/32 of the spp (τ = 1000
// at 1/8 took 18–32 s a case there, the slowest tests of CI, and 8–16 s at 1/16) and are held to
// 5% (and the 5σ bound).
constexpr FurnaceCase kCases[] = {
    {-0.9, 1e-3, 64, 0.01},  {0.0, 1e-3, 64, 0.01},  {0.9, 1e-3, 64, 0.01},
    {-0.9, 1e-2, 256, 0.01}, {0.0, 1e-2, 256, 0.01}, {0.9, 1e-2, 256, 0.01},
    {-0.9, 0.1, 2048, 0.01}, {0.0, 0.1, 2048, 0.01}, {0.9, 0.1, 2048, 0.01},
    {-0.9, 1.0, 4096, 0.01}, {0.0, 1.0, 4096, 0.01}, {0.9, 1.0, 4096, 0.01},
    {-0.9, 10.0, 2048, 0.01}, {0.0, 10.0, 2048, 0.01}, {0.9, 10.0, 2048, 0.01},
    {-0.9, 100.0, 1024, 0.01}, {0.0, 100.0, 1024, 0.01}, {0.9, 100.0, 1024, 0.01},
    {-0.9, 1000.0, 640, 0.01}, {0.0, 1000.0, 640, 0.01}, {0.9, 1000.0, 640, 0.01},
};
INSTANTIATE_TEST_SUITE_P(AlbedoOne, PathFurnace, testing::ValuesIn(kCases), caseName);
