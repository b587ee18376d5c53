// Thinning of the volume map's stores (render.photon_store_probability, photons/photon_tracer.h):
// each volume photon kept with probability q, its power divided by q.
//   - "auto" leaves an ordinary scene's map bit for bit as q = 1 (the pilot finds ~1 store a
//     photon there), and the paths do not depend on q: a thinned map is a subset of the full one;
//   - in a dense white cube (optical depth 100, ~37 stores a photon) "auto" keeps ~8 a photon,
//     and the map's total power matches the full map's within the thinning's own noise (both
//     emit the same photons: PhotonTracer::trace, a count emitted, not the stored budget);
//   - the map (pilot included) is the same at one and at two threads;
//   - the scene file's key: a number in (0, 1] or "auto", anything else one line naming it
//     (exit 3), and the photon-map file's hash changes with it.
#include "core/error.h"
#include "photons/photon_tracer.h"
#include "render/render_job.h"
#include "scene/scene_hash.h"
#include "scene/scene_loader.h"
#include "support/furnace.h"

#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <cmath>
#include <cstring>
#include <set>
#include <tuple>

using namespace vdbp;
using namespace vdbp::test;

namespace {

struct Traced {
    std::vector<Photon> photons;
    PhotonPassStats stats;
};

Traced trace(const SceneDesc &d) {
    const auto scene = Scene::load(d);
    Traced t;
    t.photons = tracePhotons(*scene, d.render, t.stats, nullptr);
    return t;
}

/// `count` photons emitted (no stored budget), the scene's lights as tracePhotons (render/render_job.h) passes
/// them (none here stores its first scatterings: the sky alone, shadow rays or final gather).
Traced traceEmitted(const SceneDesc &d, uint64_t count) {
    const auto scene = Scene::load(d);
    std::vector<const Light *> lights;
    for (const auto &l : scene->lights()) lights.push_back(l.get());
    PhotonTracer tracer(scene->media(), lights, scene->emitter(), d.render.maxBounces);
    tracer.setStoreProbability(d.render.photonStoreProbability.value_or(0.0));
    Traced t;
    t.photons = tracer.trace(count, d.render.seed, t.stats, nullptr);
    return t;
}

SceneDesc denseCube(long long photons) {
    SceneDesc d = furnaceScene(0.0, 100.0, RenderSettings::Integrator::Photon, 20.0, 8);
    d.render.photons = photons;
    return d;
}

bool sameBytes(const std::vector<Photon> &a, const std::vector<Photon> &b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(Photon)) == 0;
}

double totalPower(const std::vector<Photon> &v) {
    double s = 0;
    for (const Photon &p : v) s += p.flux().average();
    return s;
}

}  // namespace

TEST(PhotonThinning, AutoLeavesAnOrdinarySceneUnchanged) {
    // Optical depth 4, albedo 0.9: 0.77 stores a photon (the samples: 0.03 … 1.4).
    SceneDesc d = furnaceScene(0.3, 4.0, RenderSettings::Integrator::Photon, 20.0, 8);
    d.volumes[0].sigmaA = RGB(0.4);
    d.render.photons = 15800;  // stored: what 20000 emitted stored
    const Traced autoQ = trace(d);
    d.render.photonStoreProbability = 1.0;
    const Traced one = trace(d);
    EXPECT_EQ(autoQ.stats.storeProbability, 1.0);
    EXPECT_TRUE(autoQ.stats.storeProbabilityAuto);
    EXPECT_FALSE(one.stats.storeProbabilityAuto);
    ASSERT_GT(one.photons.size(), size_t(d.render.photons / 4));  // 0.77 a photon
    EXPECT_LT(one.photons.size(), size_t(4 * d.render.photons));
    EXPECT_TRUE(sameBytes(autoQ.photons, one.photons));
}

TEST(PhotonThinning, AutoThinsADenseMediumWithoutBiasingThePower) {
    constexpr uint64_t kEmitted = 3000;
    SceneDesc d = denseCube(0);
    d.render.photonStoreProbability = 1.0;
    const Traced full = traceEmitted(d, kEmitted);
    d.render.photonStoreProbability.reset();
    const Traced thin = traceEmitted(d, kEmitted);
    EXPECT_EQ(full.stats.emitted, kEmitted);
    EXPECT_EQ(thin.stats.emitted, kEmitted);

    const double perPhotonFull = double(full.photons.size()) / double(kEmitted);
    const double perPhotonThin = double(thin.photons.size()) / double(kEmitted);
    const double q = thin.stats.storeProbability;
    std::cout << "[ thinning ] tau 100: " << perPhotonFull << " stores a photon, auto q " << q << ": "
              << perPhotonThin << " kept" << std::endl;
    EXPECT_GT(perPhotonFull, 20.0);
    EXPECT_LT(q, 0.5);
    // The pilot (the first 1024 photons) estimates the stores a photon, ~8 kept.
    EXPECT_GT(perPhotonThin, 0.6 * PhotonTracer::kAutoStoresPerPhoton);
    EXPECT_LT(perPhotonThin, 1.6 * PhotonTracer::kAutoStoresPerPhoton);

    // The same paths: every kept photon is at the position of one of the full map's.
    std::set<std::tuple<float, float, float>> positions;
    for (const Photon &p : full.photons) positions.insert({float(p.pos[0]), float(p.pos[1]), float(p.pos[2])});
    size_t missing = 0;
    for (const Photon &p : thin.photons)
        missing += !positions.count({float(p.pos[0]), float(p.pos[1]), float(p.pos[2])});
    EXPECT_EQ(missing, 0u);

    // Unbiased: the kept power is the full power within the thinning's noise. Photons carry
    // about the same power P (albedo 1, one light), so the kept sum has relative sd
    // √((1 − q) / (q · n)) for n stores; 4σ, plus 0.5% for the power's rounding dither.
    const double pFull = totalPower(full.photons), pThin = totalPower(thin.photons);
    const double sd = std::sqrt((1 - q) / (q * double(full.photons.size())));
    std::cout << "[ thinning ] power kept / full " << pThin / pFull << " (sd " << sd << ")" << std::endl;
    EXPECT_NEAR(pThin / pFull, 1.0, 4 * sd + 0.005);
}

TEST(PhotonThinning, TheMapDoesNotDependOnTheThreadCount) {
    SceneDesc d = denseCube(52500);  // stored: what 6000 emitted stored (two blocks of the pass)
    Traced one, two;
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
        one = trace(d);
    }
    {
        tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
        two = trace(d);
    }
    EXPECT_LT(one.stats.storeProbability, 1.0);
    EXPECT_EQ(one.stats.storeProbability, two.stats.storeProbability);
    EXPECT_TRUE(sameBytes(one.photons, two.photons));
}

TEST(SceneLoader, PhotonStoreProbability) {
    auto parse = [](const std::string &value) {
        return parseScene(nlohmann::json::parse(R"({"render": {"photon_store_probability": )" + value + "}}"),
                          "", "scene.json", 1)
            .render.photonStoreProbability;
    };
    auto errorOf = [&](const std::string &value) -> std::string {
        try {
            parse(value);
        } catch (const Error &e) {
            EXPECT_EQ(e.code(), kExitBadInput) << e.what();
            return e.what();
        }
        ADD_FAILURE() << value << " was accepted";
        return "";
    };
    EXPECT_FALSE(parseScene(nlohmann::json::parse("{}"), "", "scene.json", 1).render.photonStoreProbability);
    EXPECT_FALSE(parse(R"("auto")"));
    EXPECT_EQ(parse("0.25"), 0.25);
    EXPECT_EQ(parse("1"), 1.0);
    EXPECT_EQ(errorOf("0"), "scene.json: render.photon_store_probability: must be in (0, 1], got 0");
    EXPECT_EQ(errorOf("1.5"), "scene.json: render.photon_store_probability: must be in (0, 1], got 1.5");
    EXPECT_EQ(errorOf(R"("half")"),
              "scene.json: render.photon_store_probability: must be a number in (0, 1] or \"auto\", got \"half\"");
    EXPECT_EQ(errorOf("true"), "scene.json: render.photon_store_probability: expected a number, got boolean true");
}

TEST(PhotonMapFile, SceneHashCoversThePhotonStoreProbability) {
    SceneDesc d = denseCube(1000);
    const std::string autoHash = photonSceneHash(d, "");
    d.render.photonStoreProbability = 1.0;
    const std::string oneHash = photonSceneHash(d, "");
    d.render.photonStoreProbability = 0.5;
    const std::string halfHash = photonSceneHash(d, "");
    EXPECT_NE(autoHash, oneHash);
    EXPECT_NE(autoHash, halfHash);
    EXPECT_NE(oneHash, halfHash);
}
