// Integrator::directLightOne (one shadow ray to a light picked by the light it brings the point,
// Light::fluenceAt, divided by its probability) has the mean of directLight (one shadow ray to
// every light), with a light of zero power, a spot whose cone misses the point and a quad that
// faces away among them and the environment last, and with the environment left out
// (skipEnvironment, where the rounding fallback must land on the last light that takes part);
// and it never spends a shadow ray on a light that cannot reach the point.
#include "integrators/path_integrator.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

using namespace vdbp;
using namespace vdbp::test;

namespace {

/// The protected estimators, reached through a concrete integrator.
class Probe : public PathIntegrator {
public:
    using PathIntegrator::PathIntegrator;
    using Integrator::directLight;
    using Integrator::directLightOne;
};

struct Mean {
    RGB mean, stdError;
};

template <class F> Mean meanOf(int n, F sample) {
    RGB sum(0.0), sum2(0.0);
    for (int i = 0; i < n; ++i) {
        const RGB v = sample(i);
        sum += v;
        sum2 += v * v;
    }
    Mean m;
    m.mean = sum / double(n);
    for (int c = 0; c < 3; ++c)
        m.stdError[c] = std::sqrt(std::max(0.0, sum2[c] / n - m.mean[c] * m.mean[c]) / double(n));
    return m;
}

/// The blob (albedo 0.5) lit by `lights`, with the path tracer's settings, and the probe on it
/// at the point p below.
struct BlobScene {
    explicit BlobScene(const std::vector<LightDesc> &lights) : r(desc(dir, lights)) {}
    static SceneDesc desc(TempDir &dir, const std::vector<LightDesc> &lights) {
        const std::string vdb = dir.file("blob.vdb");
        writeVdb(vdb, {makeBlobGrid("density", 24, 1.0 / 24, 0.5)});
        SceneDesc d;
        d.camera = camera(Vec3(0, 0, 3), Vec3(0, 0, 0), 25.0, 8, 8);
        d.volumes.push_back(volumeDesc(vdb, RGB(0.5), RGB(4.0), 0.3));
        d.lights = lights;
        d.render.integrator = RenderSettings::Integrator::Path;
        return d;
    }
    TempDir dir;
    TestRenderer r;
    const SceneView view{r.scene().media(), r.scene().lights(), nullptr, r.settings()};
    const Probe probe{view};
    Media::Accessor acc = r.scene().media().accessor();
    const Vec3 p{0.1, 0.05, 0.2}, dOut{0, 0, 1};
    const PhaseMix phase = r.scene().media().sample(p, acc, false).phase;
};

// Lights that cannot reach p: a spot pointing away from it, a quad facing away, a black point.
const LightDesc kSpotMissing = spotLight(Vec3(1.5, 0.05, 0.2), Vec3(1, 0, 0), RGB(5.0), 20.0, 5.0);
const LightDesc kQuadAway = quadLight(Vec3(-0.2, -0.9, -0.1), Vec3(0.6, 0, 0), Vec3(0, 0, 0.6), RGB(3.0));
const LightDesc kBlackPoint = pointLight(Vec3(0.8, 0.2, 0.5), RGB(0.0));
const LightDesc kSun = directionalLight(Vec3(-0.5, -1.0, -0.3), RGB(3.0, 2.8, 2.5));

}  // namespace

TEST(DirectLightOne, HasTheMeanOfAShadowRayToEveryLight) {
    BlobScene b({kSun, kBlackPoint, pointLight(Vec3(-0.9, 0.4, 0.2), RGB(0.4, 0.5, 0.6)),
                 spotLight(Vec3(0.1, 1.2, 0.2), Vec3(0, -1, 0), RGB(0.6, 0.5, 0.4), 30.0, 8.0),  // above p
                 kSpotMissing,
                 quadLight(Vec3(-0.2, -0.8, -0.1), Vec3(0, 0, 0.6), Vec3(0.6, 0, 0), RGB(0.3)),  // faces p
                 kQuadAway,
                 environmentLight(RGB(0.2, 0.3, 0.5))});  // last, phase-sampled
    constexpr int kN = 200000;
    for (bool skipEnvironment : {false, true}) {
        Rng ra(11, 1), rb(11, 2);
        const Mean all =
            meanOf(kN, [&](int) { return b.probe.directLight(b.p, b.dOut, b.phase, ra, b.acc, skipEnvironment); });
        const Mean one =
            meanOf(kN, [&](int) { return b.probe.directLightOne(b.p, b.dOut, b.phase, rb, b.acc, skipEnvironment); });
        for (int c = 0; c < 3; ++c) {
            ASSERT_GT(all.mean[c], 0.0);
            EXPECT_NEAR(one.mean[c], all.mean[c], 4.0 * std::hypot(one.stdError[c], all.stdError[c]))
                << "channel " << c << (skipEnvironment ? ", environment skipped" : "");
        }
        std::cout << "[ direct   ] " << (skipEnvironment ? "no environment" : "all lights") << ": every light "
                  << all.mean.average() << " ± " << all.stdError.average() << ", one light "
                  << one.mean.average() << " ± " << one.stdError.average() << std::endl;
    }
}

TEST(DirectLightOne, SpendsNoShadowRayOnALightThatCannotReachThePoint) {
    // With the sun among them, every call's one shadow ray goes to the sun (picked by power,
    // the other three would take 20%/4 of the calls each and more, and return nothing).
    BlobScene b({kSpotMissing, kSun, kQuadAway, kBlackPoint});
    Rng rng(3, 4);
    constexpr int kN = 20000;
    RGB sum(0.0);
    for (int i = 0; i < kN; ++i) sum += b.probe.directLightOne(b.p, b.dOut, b.phase, rng, b.acc);
    EXPECT_EQ(b.acc.counts.shadowRays, uint64_t(kN));
    EXPECT_GT(sum.average(), 0.0);
    // Only lights that cannot reach p: nothing, and no shadow ray.
    BlobScene none({kSpotMissing, kQuadAway, kBlackPoint});
    for (int i = 0; i < 100; ++i)
        EXPECT_TRUE(none.probe.directLightOne(none.p, none.dOut, none.phase, rng, none.acc).isBlack());
    EXPECT_EQ(none.acc.counts.shadowRays, 0u);
}
