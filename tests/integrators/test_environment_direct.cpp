// render.environment_direct (scene_desc.h, RenderSettings::environmentByPhotonsOn and
// environmentByFinalGatherOn): "auto" takes the sky through the photon map when another light is
// there and at least 1e5 photons are stored, else by the final gather's escaped rays where the
// final gather is in use, else a shadow ray towards it per step. Checked here: the rule; the
// loader's four values; that an "auto" render is, bit for bit, the render of the value it
// resolves to (so the photon pass and the integrator both follow it), and differs from the
// others; and that the image hash tells the explicit values apart.
#include "core/error.h"
#include "scene/scene_hash.h"
#include "scene/scene_loader.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <set>
#include <string>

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

using Env = RenderSettings::EnvironmentDirect;

Image renderWith(SceneDesc d, Env env) {
    d.render.environmentDirect = env;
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
    EXPECT_TRUE(r.environmentByFinalGatherOn(true, /*finalGatherInUse=*/true)) << "then the gather's escaped rays";
    EXPECT_FALSE(r.environmentByFinalGatherOn(true, false)) << "no final gather: shadow rays";
    r.photons = RenderSettings::kEnvironmentByPhotonsMinPhotons;
    EXPECT_TRUE(r.environmentByFinalGatherOn(false, true)) << "a sky-only scene: the gather's escaped rays";
    EXPECT_FALSE(r.environmentByFinalGatherOn(true, true)) << "it resolves to the photons";
    r.environmentDirect = Env::Photons;
    EXPECT_TRUE(r.environmentByPhotonsOn(false));
    EXPECT_FALSE(r.environmentByFinalGatherOn(false, true));
    r.environmentDirect = Env::ShadowRays;
    r.photons = 10 * RenderSettings::kEnvironmentByPhotonsMinPhotons;
    EXPECT_FALSE(r.environmentByPhotonsOn(true));
    EXPECT_FALSE(r.environmentByFinalGatherOn(false, true));
    r.environmentDirect = Env::FinalGather;
    EXPECT_FALSE(r.environmentByPhotonsOn(true));
    EXPECT_TRUE(r.environmentByFinalGatherOn(true, true));
    EXPECT_FALSE(r.environmentByFinalGatherOn(true, false)) << "needs the final gather";
}

TEST(EnvironmentDirect, LoaderReadsItsFourValues) {
    const auto load = [](const std::string &value) {
        nlohmann::json j = nlohmann::json::parse(R"({"camera": {"position": [0, 0, 3],
            "look_at": [0, 0, 0]}, "volumes": [{"file": "x.vdb"}], "render": {}})");
        if (!value.empty()) j["render"]["environment_direct"] = value;
        return parseScene(j, "", "scene.json", 1).render.environmentDirect;
    };
    EXPECT_EQ(load(""), Env::Auto) << "the default is auto";
    EXPECT_EQ(load("auto"), Env::Auto);
    EXPECT_EQ(load("photons"), Env::Photons);
    EXPECT_EQ(load("shadow_rays"), Env::ShadowRays);
    EXPECT_EQ(load("final_gather"), Env::FinalGather);
    EXPECT_THROW(load("sky"), Error);
}

TEST(EnvironmentDirect, AutoRendersWhatItResolvesTo) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, 1.0f)});
    const long long enough = RenderSettings::kEnvironmentByPhotonsMinPhotons;

    // Sun and sky, enough photons: auto is the photon map's sky.
    const SceneDesc both = sunAndSky(vdb, enough);
    const Image autoImg = renderWith(both, Env::Auto);
    EXPECT_TRUE(sameImage(autoImg, renderWith(both, Env::Photons)));
    EXPECT_FALSE(sameImage(autoImg, renderWith(both, Env::ShadowRays)));
    EXPECT_FALSE(sameImage(autoImg, renderWith(both, Env::FinalGather)));

    // Too few photons, or the sky alone: auto is the final gather's escaped rays (19300 stored,
    // what 20000 emitted stored: the photon passes are what this test spends its time on, several
    // times over under ASan).
    const SceneDesc few = sunAndSky(vdb, 19300);
    const Image fewAuto = renderWith(few, Env::Auto);
    EXPECT_TRUE(sameImage(fewAuto, renderWith(few, Env::FinalGather)));
    EXPECT_FALSE(sameImage(fewAuto, renderWith(few, Env::ShadowRays)));
    SceneDesc skyOnly = sunAndSky(vdb, 19300);
    skyOnly.lights.erase(skyOnly.lights.begin());
    const Image skyAuto = renderWith(skyOnly, Env::Auto);
    EXPECT_TRUE(sameImage(skyAuto, renderWith(skyOnly, Env::FinalGather)));
    EXPECT_FALSE(sameImage(skyAuto, renderWith(skyOnly, Env::ShadowRays)));
    // "photons" differs from "final_gather" only where a gather path reads the map; with the sky
    // alone "auto" traces 128 vertices first, and in this thin cube every path escapes before
    // that, so they differ only when the map is read at the first vertex.
    SceneDesc skyOnlyFirst = skyOnly;
    skyOnlyFirst.render.finalGatherBounces = 0;
    EXPECT_FALSE(sameImage(renderWith(skyOnlyFirst, Env::Auto), renderWith(skyOnlyFirst, Env::Photons)));

    // Without the final gather (the plain estimate) "final_gather" is the shadow rays.
    SceneDesc plain = few;
    plain.render.finalGather = false;
    EXPECT_TRUE(sameImage(renderWith(plain, Env::FinalGather), renderWith(plain, Env::ShadowRays)));
    EXPECT_TRUE(sameImage(renderWith(plain, Env::Auto), renderWith(plain, Env::ShadowRays)));
}

TEST(EnvironmentDirect, ImageHashTellsTheSetValuesApart) {
    SceneDesc d = sunAndSky("cube.vdb", 1000);
    std::set<std::string> hashes;
    for (Env e : {Env::Auto, Env::ShadowRays, Env::Photons, Env::FinalGather}) {
        d.render.environmentDirect = e;
        hashes.insert(imageHash(d, "p", ""));
    }
    EXPECT_EQ(hashes.size(), 4u);
}

// `visible` decides what camera rays see and nothing else: the light a medium receives from an
// invisible sky (or quad) is the light it receives from a visible one. With the same seed, every
// random draw is the same, so the medium's parts of the image (direct, indirect, emission) must
// be the same numbers; only the background layer differs. (An invisible sky once lit nothing
// where its direct light came by the final gather's escaped rays, which read the radiance camera
// rays see: a black image.)
TEST(EnvironmentDirect, VisibleOnlyDecidesWhatCameraRaysSee) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeVdb(vdb, {makeCubeGrid("density", kN, kVoxel, 1.0f)});
    struct Case {
        const char *what;
        bool sun;
        RenderSettings::Integrator integrator;
        Env env;
        int gatherBounces;  // −1: "auto"
    };
    const RenderSettings::Integrator photon = RenderSettings::Integrator::Photon;
    const Case cases[] = {
        {"photon, sky alone", false, photon, Env::Auto, -1},
        {"photon, sky alone, map at the first vertex", false, photon, Env::Auto, 0},
        {"photon, sky alone, shadow rays", false, photon, Env::ShadowRays, -1},
        {"photon, sun and sky", true, photon, Env::Auto, -1},
        {"photon, sun and sky, 8 gather vertices", true, photon, Env::Auto, 8},
        {"photon, sun and sky, final_gather", true, photon, Env::FinalGather, 8},
        {"path", true, RenderSettings::Integrator::Path, Env::Auto, -1},
        {"single", true, RenderSettings::Integrator::Single, Env::Auto, -1},
    };
    for (const Case &c : cases) {
        SceneDesc d = sunAndSky(vdb, 16900);  // stored: what 20000 emitted stored
        if (!c.sun) d.lights.erase(d.lights.begin());
        // A quad beside the cube too, facing it, also seen by the camera when visible.
        d.lights.push_back(quadLight(Vec3(-0.8, -0.4, 0.6), Vec3(0, 0.8, 0), Vec3(0, 0, 0.8), RGB(1.5), true));
        d.render.integrator = c.integrator;
        d.render.environmentDirect = c.env;
        if (c.gatherBounces >= 0) d.render.finalGatherBounces = c.gatherBounces;
        d.render.aovs = {"direct", "indirect", "emission", "background"};
        const Image seen = TestRenderer(d).render();
        for (LightDesc &l : d.lights) l.visible = false;
        const Image unseen = TestRenderer(d).render();
        double medium = 0;
        for (const char *layer : {"direct", "indirect"})
            for (const char *ch : {".R", ".G", ".B"}) {
                const std::string name = std::string(layer) + ch;
                EXPECT_EQ(seen.aovs.at(name), unseen.aovs.at(name)) << c.what << ": layer " << name;
                for (float v : seen.aovs.at(name)) medium += v;
            }
        EXPECT_GT(medium, 0.0) << c.what << ": the medium is lit";
        double background = 0;
        for (float v : unseen.aovs.at("background.R")) background += v;
        EXPECT_EQ(background, 0.0) << c.what << ": no light is seen";
    }
}
