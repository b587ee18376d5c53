// The photon integrator's gather strata at a density edge seen through thin medium.
//
// A camera ray crosses a long stretch of thin haze and then hits a dense block (the Blender
// smoke at its source looks like this). A gather stratum planned in the haze is long and its
// roulette probability p tiny, because little light scatters there; when it reached into the
// block, a surviving gather came back weighted by 1/p over the block's light: fireflies (a smoke
// pixel at 13× the reference from one sample of 2, about one pixel in 40 000). A rouletted
// stratum now ends where it would take more than twice its planned share
// (PhotonIntegrator::gatherInStep).
//
// Checked on the axis ray (4000 photon samples, 20000 path samples): the spread of one sample,
// sd / mean, stays below the path tracer's own, and the mean agrees with the path tracer's
// loosely (one ray: the map's frozen noise). Measured (Release): before the change sd / mean was
// 8.2 (final gather) and 18.6 (plain gather), means 1.24 and 1.58 of the path tracer's; after it
// 0.27 and 0.12 (0.24 before the final gather took one light), means 0.996 and 0.921; the
// path tracer's sd / mean is 1.04.
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 32;
constexpr double kVoxel = 1.0 / kN;
constexpr int kDenseLayers = 8;  // k < 8: the dense block at the far end (z < −0.25)
constexpr float kHaze = 2e-5f;   // the haze's density, relative to the block's

SceneDesc hazeBeforeBlock(const std::string &vdb) {
    SceneDesc d;
    d.camera = camera(Vec3(0, 0, 3), Vec3(0, 0, 0), 10.0, 8, 8);
    // Dense: optical depth 2 per voxel, like the smoke; the haze 2e-5 of that (its strata are
    // rouletted with p ≈ 0.05; at 2e-4 p is ~0.5 and the old tail smaller, at 2e-6 the haze
    // strata end before the block).
    const double sigmaT = 2.0 / kVoxel;
    d.volumes.push_back(volumeDesc(vdb, RGB(0.05 * sigmaT), RGB(0.95 * sigmaT), 0.3));
    d.lights.push_back(directionalLight(Vec3(0.3, 0.2, -1.0), RGB(3.0, 2.9, 2.7)));
    d.lights.push_back(environmentLight(RGB(0.2, 0.3, 0.5)));
    d.render.photons = 262000;  // stored: what 100000 emitted stored
    d.render.gatherK = 32;
    return d;
}

struct Spread {
    double mean, sdOverMean;
};
Spread spread(const RayEstimate &e) {
    const double m = e.mean.average();
    return {m, e.stdError.average() * std::sqrt(double(e.samples)) / m};
}

}  // namespace

TEST(GatherStrata, NoFirefliesWhereHazeMeetsADenseBlock) {
    TempDir dir;
    const std::string vdb = dir.file("haze_block.vdb");
    writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, [](int, int, int k) {
                 return k < kDenseLayers ? 1.0f : kHaze;
             })});
    const Ray axis{Vec3(0, 0, 3), Vec3(0, 0, -1)};
    constexpr int kSamples = 4000, kPathSamples = 20000;

    SceneDesc d = hazeBeforeBlock(vdb);
    const Spread path = spread(TestRenderer(withIntegrator(d, RenderSettings::Integrator::Path))
                                   .evalRay(axis, kPathSamples));
    for (bool finalGather : {true, false}) {
        SceneDesc p = withIntegrator(d, RenderSettings::Integrator::Photon);
        p.render.finalGather = finalGather;
        TestRenderer r(p);
        const RayEstimate e = r.evalRay(axis, kSamples);
        const Spread s = spread(e);
        std::cout << "[ strata   ] " << (finalGather ? "final" : "plain") << " gather: mean " << s.mean
                  << " (path " << path.mean << "), sd/mean of a sample " << s.sdOverMean << " (path "
                  << path.sdOverMean << ")" << std::endl;
        // One ray sees one patch of the photon map, whose frozen noise (k = 32) and blur at the
        // block's face do not average out over samples: the mean is a sanity check only.
        const double se = std::hypot(path.mean * path.sdOverMean / std::sqrt(double(kPathSamples)),
                                     s.mean * s.sdOverMean / std::sqrt(double(kSamples)));
        EXPECT_NEAR(s.mean, path.mean, 0.12 * path.mean + 4.0 * se);
        EXPECT_LT(s.sdOverMean, 1.0) << "a heavy tail: gathers weighted far above 1";
    }
}
