// The render loop's scheduling statistics (RenderLoopStats: threads, tiles, busy time; `-v`
// prints them as "pass 2 threads: …" and tools/bench_scaling.py reads them) and that the image
// does not depend on the thread count.
//   - threads is what TBB lets the loop use (a global_control limit of 1 gives 1);
//   - the busy time is the tiles' wall time summed: positive, and never more than the loop's
//     own wall time times the thread count (a property of the bookkeeping, not a timing);
//   - one and two threads give the same image bit for bit and the same work counts.
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <thread>

using namespace vdbp;
using namespace vdbp::test;

namespace {

SceneDesc smallScene(const std::string &vdb) {
    SceneDesc d;
    d.camera = camera(Vec3(0.3, 0.2, 3), Vec3(0, 0, 0), 30.0, 40, 24);
    d.volumes.push_back(volumeDesc(vdb, RGB(0.2), RGB(2.0), 0.3));
    d.lights.push_back(directionalLight(Vec3(-0.3, -1, -0.2), RGB(2.0)));
    d.lights.push_back(environmentLight(RGB(0.1, 0.12, 0.15), true));
    d.render.integrator = RenderSettings::Integrator::Path;
    d.render.spp = 2;
    return d;
}

}  // namespace

TEST(RenderLoop, ReportsThreadsTilesAndBusyTimeAndIsIndependentOfTheThreadCount) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeVdb(vdb, {makeCubeGrid("density", 16, 1.0 / 16, 1.0f)});
    const TestRenderer r(smallScene(vdb));

    RenderLoopStats one, two;
    Image a, b;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        a = r.render(&one);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        b = r.render(&two);
    }
    EXPECT_EQ(one.threads, 1);
    EXPECT_EQ(two.threads, int(std::min(2u, std::max(1u, std::thread::hardware_concurrency()))));
    for (const RenderLoopStats *s : {&one, &two}) {
        EXPECT_GE(s->tiles, 1u);
        EXPECT_LE(s->tiles, uint64_t(40 * 24));
        EXPECT_GT(s->busySeconds, 0.0);
        EXPECT_LE(s->busySeconds, s->seconds * s->threads * 1.001 + 1e-4);
        EXPECT_EQ(s->cameraSamples, uint64_t(40 * 24 * 2));
    }
    EXPECT_EQ(a.rgba, b.rgba);
    EXPECT_EQ(one.work.marchSteps, two.work.marchSteps);
    EXPECT_EQ(one.work.densityLookups, two.work.densityLookups);
    EXPECT_EQ(one.work.shadowRays, two.work.shadowRays);
}
