// render.environment_direct (scene_desc.h, RenderSettings::environmentByPhotonsOn): "auto" takes
// the sky through the photon map when another light is there and at least 1e5 photons are
// emitted, else a shadow ray towards it per step. Checked here: the rule; the loader's three
// values; and that an "auto" render is, bit for bit, the render of the value it resolves to (so
// the photon pass and the integrator both follow it), and differs from the other one.
#include "core/error.h"
#include "scene/scene_loader.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 16;
constexpr double kVoxel = 1.0 / 16;

SceneDesc sunAndSky(const std::string &vdb, long long photons) {
    SceneDesc d;
    d.camera = camera(Vec3(0.3, 0.2, 3), Vec3(0, 0, 0), 30.0, 8, 8);
    d.volumes.push_back(volumeDesc(vdb, RGB(0.1), RGB(4.0), 0.3));
    d.lights.push_back(directionalLight(Vec3(-0.3, -1, -0.2), RGB(2.0)));
    d.lights.push_back(environmentLight(RGB(0.3, 0.35, 0.4), true));
    d.render.spp = 2;
    d.render.photons = photons;
    return d;
}

bool sameImage(const Image &a, const Image &b) { return a.rgba == b.rgba; }

Image renderWith(SceneDesc d, std::optional<bool> envByPhotons) {
    d.render.environmentByPhotons = envByPhotons;
    return TestRenderer(d).render();
}

}  // namespace

TEST(EnvironmentDirect, AutoRule) {
    RenderSettings r;
    r.photons = RenderSettings::kEnvironmentByPhotonsMinPhotons;
    EXPECT_TRUE(r.environmentByPhotonsOn(/*hasOtherLight=*/true));
    EXPECT_FALSE(r.environmentByPhotonsOn(false)) << "a sky-only scene keeps its shadow rays";
    r.photons = RenderSettings::kEnvironmentByPhotonsMinPhotons - 1;
    EXPECT_FALSE(r.environmentByPhotonsOn(true)) << "too few photons to carry the sky";
    r.environmentByPhotons = true;
    EXPECT_TRUE(r.environmentByPhotonsOn(false));
    r.environmentByPhotons = false;
    r.photons = 10 * RenderSettings::kEnvironmentByPhotonsMinPhotons;
    EXPECT_FALSE(r.environmentByPhotonsOn(true));
}

TEST(EnvironmentDirect, LoaderReadsAutoShadowRaysAndPhotons) {
    const auto load = [](const std::string &value) {
        nlohmann::json j = nlohmann::json::parse(R"({"camera": {"position": [0, 0, 3],
            "look_at": [0, 0, 0]}, "volumes": [{"file": "x.vdb"}], "render": {}})");
        if (!value.empty()) j["render"]["environment_direct"] = value;
        return parseScene(j, "", "scene.json", 1).render.environmentByPhotons;
    };
    EXPECT_FALSE(load("").has_value()) << "the default is auto";
    EXPECT_FALSE(load("auto").has_value());
    EXPECT_EQ(load("photons"), std::optional<bool>(true));
    EXPECT_EQ(load("shadow_rays"), std::optional<bool>(false));
    EXPECT_THROW(load("sky"), Error);
}

TEST(EnvironmentDirect, AutoRendersWhatItResolvesTo) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, 1.0f)});
    const long long enough = RenderSettings::kEnvironmentByPhotonsMinPhotons;

    // Sun and sky, enough photons: auto is the photon map's sky.
    const SceneDesc both = sunAndSky(vdb, enough);
    const Image autoImg = renderWith(both, std::nullopt);
    EXPECT_TRUE(sameImage(autoImg, renderWith(both, true)));
    EXPECT_FALSE(sameImage(autoImg, renderWith(both, false)));

    // Too few photons, or the sky alone: auto is the shadow rays.
    const SceneDesc few = sunAndSky(vdb, enough - 1);
    EXPECT_TRUE(sameImage(renderWith(few, std::nullopt), renderWith(few, false)));
    SceneDesc skyOnly = sunAndSky(vdb, enough);
    skyOnly.lights.erase(skyOnly.lights.begin());
    const Image skyAuto = renderWith(skyOnly, std::nullopt);
    EXPECT_TRUE(sameImage(skyAuto, renderWith(skyOnly, false)));
    EXPECT_FALSE(sameImage(skyAuto, renderWith(skyOnly, true)));
}
