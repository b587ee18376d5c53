// The stored budget (photons/photon_tracer.h): render.photons counts the photons pass 1 stores
// (volume map plus surface maps); a pilot of the first photons measures the stores an emitted
// photon makes and the pass emits photons / that, within [min(photons, kMinEmitted),
// kMaxEmittedPerStored · photons].
//   - the stored count follows render.photons (within kTolerance) in a thin cube lit by the sun
//     (optical depth 2 across, albedo 1: ~0.3 stores a photon; at depth 1 ~0.12, and the cap
//     binds), a dense one (thinned by "auto" to ~8 stores a photon) and a sky-lit one, and with a
//     diffuse surface under a point light (the surface map counts);
//   - a nearly transparent cube stores little: the emission stops at the cap and says so;
//   - a store probability set by hand in a dense cube would emit very few photons: the floor;
//   - the pass (pilot, count emitted, map) is the same at 1 and at 4 threads.
#include "io/read_sandbox.h"
#include "photons/photon_tracer.h"
#include "render/render_job.h"
#include "support/furnace.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <cstring>

using namespace vdbp;
using namespace vdbp::test;

namespace {

/// The stored count against the budget. Measured (Release, seed 0, 20000 asked): thin 19898,
/// dense 20196, sky-lit 19782, over the floor 19888; the Blender smoke, 500000 asked, seeds 0–5:
/// −2.0 … +3.2% (docs/performance.md). The pilot's error is ~2% (one sigma, kPilotRelError)
/// where stores a photon are light-tailed, more in the dense cube, where a few long walks make
/// most of them (~±20%).
constexpr double kTolerance = 0.10, kDenseTolerance = 0.25;

long long asked() { return builtWithAddressSanitizer() ? 4000 : 20000; }

/// The furnace cube (albedo 1) at optical depth `tau` lit by `light`.
SceneDesc cube(double tau, const LightDesc &light) {
    SceneDesc d = furnaceScene(0.0, tau, RenderSettings::Integrator::Photon, 20.0, 8);
    d.lights = {light};
    d.render.photons = asked();
    return d;
}

struct Pass {
    std::vector<Photon> photons;
    SurfacePhotonLists surface;
    PhotonPassStats stats;
};
Pass trace(const SceneDesc &d, int threads = 0) {
    std::unique_ptr<tbb::global_control> limit;
    if (threads > 0) limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, threads);
    const auto scene = Scene::load(d);
    Pass p;
    p.photons = tracePhotons(*scene, d.render, p.stats, nullptr, scene->surfaces() ? &p.surface : nullptr);
    return p;
}

void report(const char *what, const Pass &p) {
    std::cout << "[ budget   ] " << what << ": " << p.stats.stored << " stored of " << p.stats.target << " asked, "
              << p.stats.emitted << " emitted (pilot " << p.stats.pilotPhotons << " photons, "
              << p.stats.pilotStoresPerPhoton << " stores a photon, q " << p.stats.storeProbability << ")"
              << (p.stats.emissionCapped ? ", capped" : "") << (p.stats.emissionFloored ? ", floored" : "")
              << std::endl;
}

bool sameBytes(const std::vector<Photon> &a, const std::vector<Photon> &b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Photon)) == 0;
}

const LightDesc kSun = directionalLight(Vec3(-0.3, -1, -0.2), RGB(2.0));

}  // namespace

TEST(PhotonBudget, FollowsThePhotonsAsked) {
    struct Case {
        const char *name;
        SceneDesc scene;
        double tolerance;
    };
    SceneDesc withFloor = cube(4.0, pointLight(Vec3(0.4, 2.5, 0.3), RGB(5.0)));
    SurfaceDesc floor;
    floor.type = SurfaceDesc::Type::Quad;
    floor.corner = Vec3(-1, -0.6, 1), floor.edgeU = Vec3(2, 0, 0), floor.edgeV = Vec3(0, 0, -2);
    floor.material.albedo = RGB(0.8);
    floor.keyPath = "surfaces[0]";
    withFloor.surfaces.push_back(floor);
    const Case cases[] = {{"thin cube (tau 2), sun", cube(2.0, kSun), kTolerance},
                          {"dense cube (tau 100), sun", cube(100.0, kSun), kDenseTolerance},
                          {"sky-lit cube (tau 4)", cube(4.0, environmentLight(RGB(1.0))), kTolerance},
                          {"cube (tau 4) over a diffuse floor, point light", withFloor, kTolerance}};
    for (const Case &c : cases) {
        const Pass p = trace(c.scene);
        report(c.name, p);
        EXPECT_EQ(p.stats.target, uint64_t(asked())) << c.name;
        EXPECT_FALSE(p.stats.emissionCapped) << c.name;
        EXPECT_FALSE(p.stats.emissionFloored) << c.name;
        EXPECT_EQ(p.stats.stored, p.photons.size() + p.surface.caustic.size() + p.surface.global.size()) << c.name;
        EXPECT_NEAR(double(p.stats.stored) / double(asked()), 1.0, c.tolerance) << c.name;
    }
}

TEST(PhotonBudget, ANearlyTransparentMediumStopsAtTheCap) {
    // τ 0.01: ~1e-4 stores a photon; the pass emits kMaxEmittedPerStored a photon asked for.
    const Pass p = trace(cube(0.01, kSun));
    report("nearly transparent cube (tau 0.01), sun", p);
    EXPECT_TRUE(p.stats.emissionCapped);
    EXPECT_EQ(p.stats.emitted, uint64_t(PhotonTracer::kMaxEmittedPerStored * double(asked())));
    EXPECT_LT(p.stats.stored, uint64_t(asked() / 10));
}

TEST(PhotonBudget, AStoreProbabilitySetByHandMeetsTheFloor) {
    // q = 1 in the dense cube: ~40 stores a photon, so 2000 asked would emit ~50; the pass emits
    // kMinEmitted and stores more than asked.
    SceneDesc d = cube(100.0, kSun);
    d.render.photons = 2000;
    d.render.photonStoreProbability = 1.0;
    const Pass p = trace(d);
    report("dense cube, q = 1, 2000 asked", p);
    EXPECT_TRUE(p.stats.emissionFloored);
    EXPECT_EQ(p.stats.emitted, PhotonTracer::kMinEmitted);
    EXPECT_GT(p.stats.stored, uint64_t(d.render.photons));
}

TEST(PhotonBudget, ThePassDoesNotDependOnTheThreadCount) {
    for (const SceneDesc &d : {cube(2.0, kSun), cube(100.0, kSun), cube(4.0, environmentLight(RGB(1.0)))}) {
        const Pass one = trace(d, 1), four = trace(d, 4);
        EXPECT_EQ(one.stats.pilotPhotons, four.stats.pilotPhotons);
        EXPECT_EQ(one.stats.emitted, four.stats.emitted);
        EXPECT_EQ(one.stats.storeProbability, four.stats.storeProbability);
        EXPECT_TRUE(sameBytes(one.photons, four.photons));
    }
}
