// vdb_photon — tests for the scene file loader and its parameter dictionary.
//
// Every failure case asserts on the message: the key path, the file and what was wrong, since the
// message is the only thing a user sees.
#include "core/error.h"
#include "scene/param_dict.h"
#include "scene/scene_loader.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

namespace vdbp {
namespace {

using nlohmann::json;
namespace fs = std::filesystem;

/// The message of the input error `fn` throws; a test failure if it throws nothing or another code.
std::string errorOf(const std::function<void()> &fn) {
    try {
        fn();
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), kExitBadInput) << e.what();
        return e.what();
    }
    ADD_FAILURE() << "expected an Error, nothing was thrown";
    return "";
}

SceneDesc parse(const std::string &text, const std::string &dir = "") {
    return parseScene(json::parse(text), dir, "scene.json", 1);
}

std::string parseError(const std::string &text) {
    return errorOf([&] { parse(text); });
}

/// A scratch directory removed at the end of the test.
class TempDir {
public:
    TempDir() {
        const ::testing::UnitTest *unit = ::testing::UnitTest::GetInstance();
        path_ = fs::temp_directory_path() /
                ("vdbp_scene_test_" + std::to_string(unit->random_seed()) + "_" +
                 unit->current_test_info()->name());
        fs::create_directories(path_);
    }
    ~TempDir() { fs::remove_all(path_); }
    std::string write(const std::string &name, const std::string &text) const {
        const fs::path p = path_ / name;
        std::ofstream(p) << text;
        return p.string();
    }
    const fs::path &path() const { return path_; }

private:
    fs::path path_;
};

// ---------------------------------------------------------------------------------------------
// Defaults and values
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, EmptySceneGivesDefaults) {
    const SceneDesc s = parse("{}");
    const CameraDesc camDefault;
    const RenderSettings renderDefault;
    EXPECT_EQ(s.path, "scene.json");
    EXPECT_EQ(s.camera.position, camDefault.position);
    EXPECT_EQ(s.camera.lookAt, camDefault.lookAt);
    EXPECT_DOUBLE_EQ(s.camera.fovDeg, 40.0);
    EXPECT_EQ(s.camera.width, 512);
    EXPECT_EQ(s.camera.height, 512);
    EXPECT_TRUE(s.volumes.empty());
    EXPECT_TRUE(s.lights.empty());
    EXPECT_EQ(s.render.integrator, RenderSettings::Integrator::Photon);
    EXPECT_EQ(s.render.photons, renderDefault.photons);
    EXPECT_EQ(s.render.gatherK, renderDefault.gatherK);
    EXPECT_EQ(s.render.spp, renderDefault.spp);
    EXPECT_DOUBLE_EQ(s.render.step, renderDefault.step);
    EXPECT_DOUBLE_EQ(s.render.minTransmittance, renderDefault.minTransmittance);
    EXPECT_TRUE(s.render.aovs.empty());
}

TEST(SceneLoader, TheSingleIntegratorMarchesCoarserByDefault) {
    // The preview's defaults: 2-voxel steps, one halving; the others keep 1 voxel, 3 halvings.
    const SceneDesc single = parse(R"({"render": {"integrator": "single"}})");
    EXPECT_DOUBLE_EQ(single.render.step, RenderSettings::kSingleDefaultStep);
    EXPECT_EQ(single.render.maxSubdivisions, RenderSettings::kSingleDefaultSubdivisions);
    const SceneDesc photon = parse(R"({"render": {"integrator": "photon"}})");
    EXPECT_DOUBLE_EQ(photon.render.step, 1.0);
    EXPECT_EQ(photon.render.maxSubdivisions, 3);
    // What the scene gives stays, whatever the integrator.
    const SceneDesc given = parse(R"({"render": {"integrator": "single", "step": 0.5, "max_subdivisions": 2}})");
    EXPECT_DOUBLE_EQ(given.render.step, 0.5);
    EXPECT_EQ(given.render.maxSubdivisions, 2);
    // --integrator after the scene (describeScene): the defaults follow the integrator both ways.
    RenderSettings r = photon.render;
    r.integrator = RenderSettings::Integrator::Single;
    r.applyIntegratorDefaults();
    EXPECT_DOUBLE_EQ(r.step, 2.0);
    EXPECT_EQ(r.maxSubdivisions, 1);
    r.integrator = RenderSettings::Integrator::Path;
    r.applyIntegratorDefaults();
    EXPECT_DOUBLE_EQ(r.step, 1.0);
    EXPECT_EQ(r.maxSubdivisions, 3);
    RenderSettings kept = given.render;
    kept.integrator = RenderSettings::Integrator::Photon;
    kept.applyIntegratorDefaults();
    EXPECT_DOUBLE_EQ(kept.step, 0.5);
    EXPECT_EQ(kept.maxSubdivisions, 2);
}

TEST(SceneLoader, VolumeDefaultsAndKeyPath) {
    const SceneDesc s = parse(R"({"volumes": [{"file": "a.vdb"}, {"file": "b.vdb"}]})");
    ASSERT_EQ(s.volumes.size(), 2u);
    const VolumeDesc &v = s.volumes[1];
    EXPECT_EQ(v.keyPath, "volumes[1]");
    EXPECT_EQ(v.file, "b.vdb");
    EXPECT_EQ(v.densityGrid, "density");
    EXPECT_DOUBLE_EQ(v.densityScale, 1.0);
    EXPECT_DOUBLE_EQ(v.sigmaA.g, 0.1);
    EXPECT_DOUBLE_EQ(v.sigmaS.b, 1.0);
    EXPECT_DOUBLE_EQ(v.phaseG, 0.0);
    EXPECT_EQ(v.emission.mode, EmissionDesc::Mode::None);
    EXPECT_FALSE(v.transform.has_value());
}

TEST(SceneLoader, FullCameraRenderAndVolume) {
    const SceneDesc s = parse(R"({
        "camera": {"position": [1, 2, 3], "look_at": [0, 1, 0], "up": [0, 2, 0], "fov": 30,
                   "resolution": [640, 360]},
        "volumes": [{"file": "f.vdb", "density_grid": "smoke", "density_scale": 2.5,
                     "sigma_a": [0.1, 0.2, 0.3], "sigma_s": 4, "phase_g": -0.3,
                     "emission": {"grid": "temperature", "mode": "blackbody",
                                  "temperature_scale": 2000, "temperature_offset": 300, "scale": 2},
                     "transform": [2,0,0,1, 0,2,0,2, 0,0,2,3, 0,0,0,1]}],
        "render": {"integrator": "path", "photons": 1e6, "gather_k": 32, "max_gather_radius": 0.5,
                   "spp": 64, "seed": 7, "step": 0.25, "adaptive_threshold": 0.1,
                   "max_subdivisions": 2, "min_transmittance": 0.001, "max_bounces": 8,
                   "threads": 4, "aovs": ["direct", "indirect"], "shadow_cache": false,
                   "shadow_cache_spacing": 0.5}})");
    EXPECT_EQ(s.camera.position, Vec3(1, 2, 3));
    EXPECT_EQ(s.camera.up, Vec3(0, 1, 0));  // normalized
    EXPECT_DOUBLE_EQ(s.camera.fovDeg, 30);
    EXPECT_EQ(s.camera.width, 640);
    EXPECT_EQ(s.camera.height, 360);

    const VolumeDesc &v = s.volumes.at(0);
    EXPECT_EQ(v.densityGrid, "smoke");
    EXPECT_DOUBLE_EQ(v.densityScale, 2.5);
    EXPECT_DOUBLE_EQ(v.sigmaA.b, 0.3);
    EXPECT_DOUBLE_EQ(v.sigmaS.r, 4);
    EXPECT_DOUBLE_EQ(v.phaseG, -0.3);
    EXPECT_EQ(v.emission.mode, EmissionDesc::Mode::Blackbody);
    EXPECT_EQ(v.emission.grid, "temperature");
    EXPECT_DOUBLE_EQ(v.emission.temperatureScale, 2000);
    EXPECT_DOUBLE_EQ(v.emission.temperatureOffset, 300);
    EXPECT_DOUBLE_EQ(v.emission.scale, 2);
    ASSERT_TRUE(v.transform.has_value());
    EXPECT_DOUBLE_EQ((*v.transform)[3], 1);
    EXPECT_DOUBLE_EQ((*v.transform)[11], 3);

    const RenderSettings &r = s.render;
    EXPECT_EQ(r.integrator, RenderSettings::Integrator::Path);
    EXPECT_EQ(r.photons, 1000000);
    EXPECT_EQ(r.gatherK, 32);
    EXPECT_DOUBLE_EQ(r.maxGatherRadius, 0.5);
    EXPECT_EQ(r.spp, 64);
    EXPECT_EQ(r.seed, 7u);
    EXPECT_DOUBLE_EQ(r.step, 0.25);
    EXPECT_EQ(r.maxSubdivisions, 2);
    EXPECT_EQ(r.maxBounces, 8);
    EXPECT_EQ(r.threads, 4);
    EXPECT_EQ(r.aovs, (std::vector<std::string>{"direct", "indirect"}));
    EXPECT_FALSE(r.shadowCache);
    EXPECT_DOUBLE_EQ(r.shadowCacheSpacing, 0.5);
    EXPECT_TRUE(RenderSettings{}.shadowCache) << "on by default";
}

TEST(SceneLoader, ColorEmission) {
    const SceneDesc s = parse(R"({"volumes": [{"file": "f.vdb",
        "emission": {"grid": "flame", "mode": "color", "color": [1, 0.5, 0.25], "scale": 3}}]})");
    const EmissionDesc &e = s.volumes.at(0).emission;
    EXPECT_EQ(e.mode, EmissionDesc::Mode::Color);
    EXPECT_EQ(e.grid, "flame");
    EXPECT_DOUBLE_EQ(e.color.g, 0.5);
    EXPECT_DOUBLE_EQ(e.scale, 3);
}

TEST(SceneLoader, RgbAcceptsScalarOrTriple) {
    const SceneDesc s = parse(R"({"volumes": [{"file": "f.vdb", "sigma_a": 0.5,
                                               "sigma_s": [1, 2, 3]}]})");
    const VolumeDesc &v = s.volumes.at(0);
    EXPECT_DOUBLE_EQ(v.sigmaA.r, 0.5);
    EXPECT_DOUBLE_EQ(v.sigmaA.g, 0.5);
    EXPECT_DOUBLE_EQ(v.sigmaA.b, 0.5);
    EXPECT_DOUBLE_EQ(v.sigmaS.r, 1);
    EXPECT_DOUBLE_EQ(v.sigmaS.b, 3);
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "sigma_s": [1, 2]}]})"),
              "scene.json: volumes[0].sigma_s: expected [r, g, b] or a number, got array [1,2]");
}

TEST(SceneLoader, IgnoredKeysAnywhere) {
    const SceneDesc s = parse(R"({"$schema": "x", "comment": "hi", "_note": 1,
        "camera": {"_todo": "wider", "comment": "c"},
        "volumes": [{"file": "f.vdb", "_old_sigma": 3, "emission": {"mode": "color",
                     "grid": "g", "_x": 0}}],
        "lights": [{"type": "point", "comment": "key light"}]})");
    EXPECT_EQ(s.volumes.size(), 1u);
}

// ---------------------------------------------------------------------------------------------
// Lights
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, EveryLightType) {
    const SceneDesc s = parse(R"({"lights": [
        {"type": "directional", "direction": [0, 0, -2], "irradiance": [1, 2, 3]},
        {"type": "point", "position": [1, 2, 3], "intensity": 5},
        {"type": "spot", "position": [0, 4, 0], "direction": [0, -1, 0], "intensity": 2,
         "cone_angle": 20, "falloff_angle": 4},
        {"type": "quad", "corner": [-1, 3, -1], "edge_u": [2, 0, 0], "edge_v": [0, 0, 2],
         "radiance": [4, 4, 4], "visible": false},
        {"type": "environment", "radiance": 0.25, "visible": false}]})");
    ASSERT_EQ(s.lights.size(), 5u);
    const LightDesc &dir = s.lights[0], &point = s.lights[1], &spot = s.lights[2];
    const LightDesc &quad = s.lights[3], &env = s.lights[4];

    EXPECT_EQ(dir.type, LightDesc::Type::Directional);
    EXPECT_EQ(dir.keyPath, "lights[0]");
    EXPECT_EQ(dir.direction, Vec3(0, 0, -1));
    EXPECT_DOUBLE_EQ(dir.irradiance.b, 3);

    EXPECT_EQ(point.type, LightDesc::Type::Point);
    EXPECT_EQ(point.position, Vec3(1, 2, 3));
    EXPECT_DOUBLE_EQ(point.intensity.g, 5);

    EXPECT_EQ(spot.type, LightDesc::Type::Spot);
    EXPECT_EQ(spot.direction, Vec3(0, -1, 0));
    EXPECT_DOUBLE_EQ(spot.coneAngleDeg, 20);
    EXPECT_DOUBLE_EQ(spot.falloffAngleDeg, 4);

    EXPECT_EQ(quad.type, LightDesc::Type::Quad);
    EXPECT_EQ(quad.corner, Vec3(-1, 3, -1));
    EXPECT_EQ(quad.edgeV, Vec3(0, 0, 2));
    EXPECT_FALSE(quad.visible);

    EXPECT_EQ(env.type, LightDesc::Type::Environment);
    EXPECT_EQ(env.keyPath, "lights[4]");
    EXPECT_DOUBLE_EQ(env.radiance.r, 0.25);
    EXPECT_FALSE(env.visible);
}

TEST(SceneLoader, LightErrors) {
    EXPECT_EQ(parseError(R"({"lights": [{"type": "sun"}]})"),
              "scene.json: lights[0].type: must be one of \"directional\", \"point\", \"spot\", "
              "\"quad\", \"environment\", got \"sun\"");
    EXPECT_NE(parseError(R"({"lights": [{"direction": [0, 1, 0]}]})")
                  .find("scene.json: lights[0].type: missing required key"),
              std::string::npos);
    EXPECT_EQ(parseError(R"({"lights": [{"type": "directional", "direction": [0, 0, 0]}]})"),
              "scene.json: lights[0].direction: must be a non-zero direction, got array [0,0,0]");
    EXPECT_EQ(parseError(R"({"lights": [{"type": "directional", "position": [0, 0, 0]}]})"),
              "scene.json: lights[0].position: unknown key in a directional light (expected one "
              "of: direction, irradiance, type)");
    EXPECT_EQ(parseError(R"({"lights": [{"type": "spot", "cone_angle": 10,
                                         "falloff_angle": 12}]})"),
              "scene.json: lights[0].falloff_angle: must be in [0, 10], got 12");
    EXPECT_EQ(parseError(R"({"lights": [{"type": "spot", "cone_angle": 95}]})"),
              "scene.json: lights[0].cone_angle: must be in (0, 90], got 95");
    EXPECT_EQ(parseError(R"({"lights": [{"type": "quad", "edge_u": [1, 0, 0],
                                         "edge_v": [-2, 0, 0]}]})"),
              "scene.json: lights[0].edge_v: must not be parallel to edge_u "
              "(the quad has no area)");
    EXPECT_EQ(parseError(R"({"lights": [{"type": "point", "intensity": -1}]})"),
              "scene.json: lights[0].intensity: must be >= 0, got -1");
}

TEST(SceneLoader, NarrowSpotShrinksDefaultFalloff) {
    const SceneDesc s = parse(R"({"lights": [{"type": "spot", "cone_angle": 3}]})");
    EXPECT_DOUBLE_EQ(s.lights.at(0).falloffAngleDeg, 3);
}

// ---------------------------------------------------------------------------------------------
// Errors: unknown keys, types, ranges
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, UnknownKeyNamesPathAndSuggests) {
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "sigmaa": 0.2}]})"),
              "scene.json: volumes[0].sigmaa: unknown key in a volume (did you mean 'sigma_a'?)");
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "emision": {}}]})"),
              "scene.json: volumes[0].emision: unknown key in a volume (did you mean 'emission'?)");
    EXPECT_EQ(parseError(R"({"camra": {}})"),
              "scene.json: camra: unknown key in the scene (did you mean 'camera'?)");
    EXPECT_EQ(parseError(R"({"camera": {"fvo": 30}})"),
              "scene.json: camera.fvo: unknown key in the camera (did you mean 'fov'?)");
    // A prefix of a key is offered the key; a key that only shares a suffix with one is offered
    // the list instead.
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "phase": 0.5}]})"),
              "scene.json: volumes[0].phase: unknown key in a volume (did you mean 'phase_g'?)");
    const std::string vel = parseError(R"({"volumes": [{"file": "f.vdb", "velocity_grid": "vel"}]})");
    EXPECT_EQ(vel.find("did you mean"), std::string::npos) << vel;
    EXPECT_NE(vel.find("expected one of: "), std::string::npos) << vel;
    EXPECT_NE(vel.find("density_grid"), std::string::npos) << vel;
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "emission": {"mode": "color",
                             "grid": "g", "colour": 1}}]})"),
              "scene.json: volumes[0].emission.colour: unknown key in a color emission "
              "(did you mean 'color'?)");
    // A key valid for the other mode is still unknown here.
    EXPECT_NE(parseError(R"({"volumes": [{"file": "f.vdb", "emission": {"mode": "blackbody",
                             "grid": "g", "color": 1}}]})")
                  .find("volumes[0].emission.color: unknown key in a blackbody emission"),
              std::string::npos);
}

TEST(SceneLoader, WrongTypeNamesPath) {
    EXPECT_EQ(parseError(R"({"camera": {"fov": "wide"}})"),
              "scene.json: camera.fov: expected a number, got string \"wide\"");
    EXPECT_EQ(parseError(R"({"camera": {"position": [0, "1", 0]}})"),
              "scene.json: camera.position[1]: expected a number, got string \"1\"");
    EXPECT_EQ(parseError(R"({"render": {"spp": 2.5}})"),
              "scene.json: render.spp: expected an integer, got number 2.5");
    EXPECT_EQ(parseError(R"({"lights": [{"type": "quad", "visible": 1}]})"),
              "scene.json: lights[0].visible: expected true or false, got number 1");
    EXPECT_EQ(parseError(R"({"volumes": {"file": "f.vdb"}})"),
              "scene.json: volumes: expected an array of objects, got object {\"file\":\"f.vdb\"}");
    EXPECT_EQ(parseError(R"({"volumes": [{}]})"),
              "scene.json: volumes[0].file: missing required key");
    EXPECT_EQ(parseError("[1, 2]"), "scene.json: expected an object, got array [1,2]");
}

TEST(SceneLoader, OutOfRange) {
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "density_scale": -1}]})"),
              "scene.json: volumes[0].density_scale: must be >= 0, got -1");
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "phase_g": 1.0}]})"),
              "scene.json: volumes[0].phase_g: must be in (-1, 1), got 1");
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "sigma_a": [0.1, -0.5, 0]}]})"),
              "scene.json: volumes[0].sigma_a[1]: must be >= 0, got -0.5");
    EXPECT_EQ(parseError(R"({"camera": {"resolution": [0, 64]}})"),
              "scene.json: camera.resolution[0]: must be in [1, 65536], got 0");
    EXPECT_EQ(parseError(R"({"camera": {"resolution": [64, 70000]}})"),
              "scene.json: camera.resolution[1]: must be in [1, 65536], got 70000");
    EXPECT_EQ(parseError(R"({"camera": {"fov": 180}})"),
              "scene.json: camera.fov: must be in (0, 180), got 180");
    EXPECT_EQ(parseError(R"({"render": {"photons": -1}})"),
              "scene.json: render.photons: must be >= 0, got -1");
    EXPECT_EQ(parseError(R"({"render": {"gather_k": 0}})"),
              "scene.json: render.gather_k: must be >= 1, got 0");
    EXPECT_EQ(parseError(R"({"render": {"spp": 0}})"),
              "scene.json: render.spp: must be >= 1, got 0");
    EXPECT_EQ(parseError(R"({"render": {"step": 0}})"),
              "scene.json: render.step: must be > 0, got 0");
    EXPECT_EQ(parseError(R"({"render": {"shadow_cache_spacing": 0}})"),
              "scene.json: render.shadow_cache_spacing: must be in [0.05, 64], got 0");
    EXPECT_EQ(parseError(R"({"render": {"shadow_cache": "yes"}})").rfind("scene.json: render.shadow_cache:", 0), 0u);
    EXPECT_EQ(parseError(R"({"render": {"threads": 3000000000}})"),
              "scene.json: render.threads: must be in [-2147483648, 2147483647], got 3000000000");
}

TEST(SceneLoader, FinalGatherBounces) {
    EXPECT_FALSE(parse("{}").render.finalGatherBounces) << "\"auto\" by default";
    EXPECT_FALSE(parse(R"({"render": {"final_gather_bounces": "auto"}})").render.finalGatherBounces);
    EXPECT_EQ(parse(R"({"render": {"final_gather_bounces": 0}})").render.finalGatherBounces, 0);
    EXPECT_EQ(parse(R"({"render": {"final_gather_bounces": 16384}})").render.finalGatherBounces, 16384);
    EXPECT_EQ(parseError(R"({"render": {"final_gather_bounces": 16385}})"),
              "scene.json: render.final_gather_bounces: must be in [0, 16384], got 16385");
    EXPECT_EQ(parseError(R"({"render": {"final_gather_bounces": -1}})"),
              "scene.json: render.final_gather_bounces: must be in [0, 16384], got -1");
    EXPECT_EQ(parseError(R"({"render": {"final_gather_bounces": "many"}})"),
              "scene.json: render.final_gather_bounces: must be an integer in [0, 16384] or \"auto\", got \"many\"");
    EXPECT_EQ(parseError(R"({"render": {"final_gather_bounces": 2.5}})").rfind("scene.json: render.final_gather_bounces:", 0),
              0u);
}

TEST(SceneLoader, CameraAndTransformGeometry) {
    EXPECT_EQ(parseError(R"({"camera": {"position": [0, 0, 0], "look_at": [0, 0, 0]}})"),
              "scene.json: camera.look_at: must differ from camera.position");
    EXPECT_EQ(parseError(R"({"camera": {"position": [0, 5, 0], "look_at": [0, 0, 0]}})"),
              "scene.json: camera.up: must not be parallel to the view direction "
              "(look_at - position)");
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb",
                             "transform": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,1,1]}]})"),
              "scene.json: volumes[0].transform: last row must be 0 0 0 1 (projective "
              "transforms are not supported)");
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb",
                             "transform": [1,0,0,0, 2,0,0,0, 0,0,1,0, 0,0,0,1]}]})"),
              "scene.json: volumes[0].transform: is not invertible (its 3x3 part is singular)");
    EXPECT_EQ(parseError(R"({"volumes": [{"file": "f.vdb", "transform": [1, 0, 0]}]})"),
              "scene.json: volumes[0].transform: expected an array of 16 numbers, got array "
              "[1,0,0]");
}

TEST(SceneLoader, ControlCharactersInKeysAndValuesStayOnOneLine) {
    // Found by fuzz_scene: a JSON string with an escaped newline in it came back raw inside the
    // error message, splitting it over two lines.
    EXPECT_EQ(parseError(R"({"lights": [{"type": "environm\nt"}]})"),
              "scene.json: lights[0].type: must be one of \"directional\", \"point\", \"spot\", "
              "\"quad\", \"environment\", got \"environm\\nt\"");
    const std::string unknown = parseError(R"({"camera": {"fo\u0001v": 40}})");
    EXPECT_EQ(unknown.find('\x01'), std::string::npos) << unknown;
    EXPECT_NE(unknown.find("fo\\u0001v"), std::string::npos) << unknown;
}

TEST(SceneLoader, NonFiniteNumbersRejected) {
    json j = json::parse(R"({"volumes": [{"file": "f.vdb"}]})");
    j["volumes"][0]["density_scale"] = std::numeric_limits<double>::infinity();
    EXPECT_EQ(errorOf([&] { parseScene(j, "", "scene.json", 1); }),
              "scene.json: volumes[0].density_scale: expected a finite number, got inf");
}

TEST(ParamDict, IntegralFloatsAreIntegersAndRequireRangeNamesKey) {
    const json j = json::parse(R"({"n": 1e6, "x": -3})");
    ParamDict d(j, "render", "s.json");
    EXPECT_EQ(d.getInt64("n", 0), 1000000);
    EXPECT_EQ(errorOf([&] { d.requireRange("x", d.getDouble("x", 0), ParamRange::atLeast(0)); }),
              "s.json: render.x: must be >= 0, got -3");
    EXPECT_EQ(errorOf([&] { d.requireDouble("missing"); }),
              "s.json: render.missing: missing required key");
    d.reportUnused();  // everything present was read
    const json k = json::parse(R"({"a": 1, "b": 2})");
    ParamDict e(k, "");
    e.getInt("a", 0);
    EXPECT_EQ(errorOf([&] { e.reportUnused(); }), "b: unknown key (expected one of: a)");
}

// ---------------------------------------------------------------------------------------------
// Files: malformed JSON, missing files, relative paths
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, MalformedJsonReportsLineAndColumn) {
    TempDir dir;
    const std::string path =
        dir.write("bad.json", "{\n  \"camera\": {\"fov\": 40},\n  \"render\": }\n");
    const std::string msg = errorOf([&] { loadSceneFile(path, 1, {}); });
    EXPECT_EQ(msg.rfind(path + ":3:13: invalid JSON: ", 0), 0u) << msg;
    EXPECT_NE(msg.find("unexpected '}'"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos);

    const std::string eof = dir.write("eof.json", "{\"a\": [1,\n2");
    EXPECT_EQ(errorOf([&] { loadSceneFile(eof, 1, {}); }).rfind(eof + ":2:2: invalid JSON", 0), 0u);
}

TEST(SceneLoader, CommentsAllowedInFile) {
    TempDir dir;
    const std::string path =
        dir.write("c.json", "{\n  // wide shot\n  \"camera\": {\"fov\": 60 /* degrees */}\n}\n");
    EXPECT_DOUBLE_EQ(loadSceneFile(path, 1, {}).camera.fovDeg, 60);
}

TEST(SceneLoader, MissingFileNamesPath) {
    const std::string msg = errorOf([] { loadSceneFile("/nonexistent/dir/scene.json", 1, {}); });
    EXPECT_EQ(msg.rfind("/nonexistent/dir/scene.json: cannot open scene file", 0), 0u) << msg;
}

TEST(SceneLoader, RelativeVolumeFilesResolveAgainstSceneDir) {
    TempDir dir;
    fs::create_directories(dir.path() / "shots");
    const std::string path = dir.write("shots/scene.json", R"({"volumes": [
        {"file": "../vdb/smoke.####.vdb"}, {"file": "/abs/fire.$F3.vdb"}]})");
    const SceneDesc s = loadSceneFile(path, 12, {});
    EXPECT_EQ(s.path, path);
    EXPECT_EQ(s.volumes.at(0).file, (dir.path() / "vdb" / "smoke.0012.vdb").string());
    EXPECT_EQ(s.volumes.at(0).fileKey, "../vdb/smoke.####.vdb");
    EXPECT_EQ(s.volumes.at(1).file, "/abs/fire.012.vdb");
    EXPECT_EQ(parse(R"({"volumes": [{"file": "a.vdb"}]})", "/scenes").volumes[0].file,
              "/scenes/a.vdb");
}

// ---------------------------------------------------------------------------------------------
// --set overrides
// ---------------------------------------------------------------------------------------------

TEST(SceneLoader, OverridesChangeValues) {
    json j = json::parse(R"({"volumes": [{"file": "f.vdb"}], "render": {"spp": 16}})");
    applyOverride(j, "render.spp=4");
    applyOverride(j, "volumes.0.phase_g=0.5");
    applyOverride(j, "volumes[0].sigma_s=[1,2,3]");
    applyOverride(j, "camera.resolution=[64,32]");  // creates "camera"
    applyOverride(j, "render.integrator=path");     // not JSON: taken as a string
    const SceneDesc s = parseScene(j, "", "scene.json", 1);
    EXPECT_EQ(s.render.spp, 4);
    EXPECT_DOUBLE_EQ(s.volumes.at(0).phaseG, 0.5);
    EXPECT_DOUBLE_EQ(s.volumes.at(0).sigmaS.b, 3);
    EXPECT_EQ(s.camera.width, 64);
    EXPECT_EQ(s.camera.height, 32);
    EXPECT_EQ(s.render.integrator, RenderSettings::Integrator::Path);
}

TEST(SceneLoader, BadOverridesNameTheAssignment) {
    json j = json::parse(R"({"volumes": [{"file": "f.vdb"}], "camera": {"fov": 40}})");
    EXPECT_EQ(errorOf([&] { applyOverride(j, "volumes.3.phase_g=0.5"); }),
              "--set volumes.3.phase_g=0.5: no volumes[3] (volumes has 1 element)");
    EXPECT_EQ(errorOf([&] { applyOverride(j, "lights.0.type=\"point\""); }),
              "--set lights.0.type=\"point\": no lights[0] (lights is missing)");
    EXPECT_EQ(errorOf([&] { applyOverride(j, "render.spp"); }),
              "--set render.spp: expected key.path=value (e.g. render.spp=4)");
    EXPECT_EQ(errorOf([&] { applyOverride(j, "camera.fov.x=1"); }),
              "--set camera.fov.x=1: camera.fov is number 40, not an object");
    EXPECT_EQ(errorOf([&] { applyOverride(j, "camera..fov=1"); }),
              "--set camera..fov=1: empty key in the key path");
}

TEST(SceneLoader, FileOverridesAreAppliedAndBlamed) {
    TempDir dir;
    const std::string path = dir.write("s.json", R"({"render": {"spp": 16}})");
    EXPECT_EQ(loadSceneFile(path, 1, {"render.spp=2", "render.spp=3"}).render.spp, 3);
    EXPECT_EQ(errorOf([&] { loadSceneFile(path, 1, {"render.spp=0"}); }),
              path + ": render.spp: must be >= 1, got 0 (from --set render.spp=0)");
    EXPECT_EQ(errorOf([&] { loadSceneFile(path, 1, {"camera.fvo=30"}); }),
              path + ": camera.fvo: unknown key in the camera (did you mean 'fov'?) "
                     "(from --set camera.fvo=30)");
}

// ---------------------------------------------------------------------------------------------
// Frame patterns
// ---------------------------------------------------------------------------------------------

TEST(FramePattern, AllStyles) {
    EXPECT_EQ(substituteFrame("smoke.####.vdb", 7), "smoke.0007.vdb");
    EXPECT_EQ(substituteFrame("smoke.#.vdb", 7), "smoke.7.vdb");
    EXPECT_EQ(substituteFrame("smoke.##.vdb", 123), "smoke.123.vdb");
    EXPECT_EQ(substituteFrame("smoke.%04d.vdb", 42), "smoke.0042.vdb");
    EXPECT_EQ(substituteFrame("smoke.%d.vdb", 42), "smoke.42.vdb");
    EXPECT_EQ(substituteFrame("smoke.$F4.vdb", 42), "smoke.0042.vdb");
    EXPECT_EQ(substituteFrame("smoke.$F.vdb", 42), "smoke.42.vdb");
    EXPECT_EQ(substituteFrame("smoke.####.vdb", -3), "smoke.-003.vdb");
    EXPECT_EQ(substituteFrame("shot#/smoke.####.vdb", 5), "shot5/smoke.0005.vdb");
    EXPECT_EQ(substituteFrame("smoke.vdb", 5), "smoke.vdb");
    EXPECT_EQ(substituteFrame("100%.vdb", 5), "100%.vdb");
}

TEST(SceneLoader, FinalGatherIsTrueFalseOrAuto) {
    const auto fg = [](const std::string &v) {
        return parse(R"({"volumes": [{"file": "f.vdb"}], "render": {"final_gather": )" + v + "}}")
            .render.finalGather;
    };
    EXPECT_FALSE(parse(R"({"volumes": [{"file": "f.vdb"}]})").render.finalGather.has_value());  // auto
    EXPECT_FALSE(fg(R"("auto")").has_value());
    EXPECT_EQ(fg("true"), std::optional<bool>(true));
    EXPECT_EQ(fg("false"), std::optional<bool>(false));
    const std::string err =
        parseError(R"({"volumes": [{"file": "f.vdb"}], "render": {"final_gather": "sometimes"}})");
    EXPECT_NE(err.find("render.final_gather"), std::string::npos) << err;
    EXPECT_NE(err.find("\"auto\""), std::string::npos) << err;
}

}  // namespace
}  // namespace vdbp
