// Integrator::directLightOne (one shadow ray to a light picked by power, divided by its
// probability) has the mean of directLight (one shadow ray to every light), with a light of
// zero power among them and the environment last, and with the environment left out
// (skipEnvironment, where the rounding fallback must land on the last light that takes part).
#include "integrators/path_integrator.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cmath>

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

}  // namespace

TEST(DirectLightOne, HasTheMeanOfAShadowRayToEveryLight) {
    TempDir dir;
    const std::string vdb = dir.file("blob.vdb");
    writeVdb(vdb, {makeBlobGrid("density", 24, 1.0 / 24, 0.5)});
    SceneDesc d;
    d.camera = camera(Vec3(0, 0, 3), Vec3(0, 0, 0), 25.0, 8, 8);
    d.volumes.push_back(volumeDesc(vdb, RGB(0.5), RGB(4.0), 0.3));
    d.lights.push_back(directionalLight(Vec3(-0.5, -1.0, -0.3), RGB(3.0, 2.8, 2.5)));
    d.lights.push_back(pointLight(Vec3(0.8, 0.2, 0.5), RGB(0.0)));  // power 0: still picked sometimes
    d.lights.push_back(pointLight(Vec3(-0.9, 0.4, 0.2), RGB(0.4, 0.5, 0.6)));
    d.lights.push_back(environmentLight(RGB(0.2, 0.3, 0.5)));  // last, phase-sampled
    d.render.integrator = RenderSettings::Integrator::Path;
    TestRenderer r(d);
    const SceneView view{r.scene().media(), r.scene().lights(), nullptr, r.settings()};
    const Probe probe(view);
    Media::Accessor acc = r.scene().media().accessor();
    const Vec3 p(0.1, 0.05, 0.2), dOut(0, 0, 1);
    const PhaseMix phase = r.scene().media().sample(p, acc, false).phase;
    constexpr int kN = 200000;
    for (bool skipEnvironment : {false, true}) {
        Rng ra(11, 1), rb(11, 2);
        const Mean all = meanOf(kN, [&](int) { return probe.directLight(p, dOut, phase, ra, acc, skipEnvironment); });
        const Mean one = meanOf(kN, [&](int) { return probe.directLightOne(p, dOut, phase, rb, acc, skipEnvironment); });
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
