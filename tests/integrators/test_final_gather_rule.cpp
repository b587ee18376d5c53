// render.final_gather "auto" (RenderSettings::finalGatherOn) through `vdb_photon render -v`:
// the photon pass counts each photon's first scattering and those after it; in emitting media
// the final gather is on where at least 60% came after the first, or where the sky is the only
// light (its gather rays then bring the sky's direct light too), and off elsewhere; without
// emission it is always on. Homogeneous cubes of side 1: dense (optical depth 20) at albedo 0.99,
// 0.9 and 0.5, thin (depth 1) at 0.99, under a sun, lit by their own emission, or by a hidden
// sky alone. The share is checked against what the transport gives (in an unbounded medium the
// share of scatterings after the first is the albedo; a bounded one loses some to escapes), and
// the photon-map file carries it so that `render --photon-map` decides alike.
#include "core/error.h"
#include "support/run_binary.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <fstream>
#include <regex>

using namespace vdbp;
using namespace vdbp::test;

namespace {

struct Decision {
    bool found = false, on = false, automatic = false;
    double sharePercent = -1;
};

/// The "final gather: on|off (...)" line of `-v`.
Decision decision(const std::string &err) {
    Decision d;
    std::smatch m;
    const std::regex line(R"(final gather: (on|off)( \("auto": ([0-9]+)% )?)");
    if (!std::regex_search(err, m, line)) return d;
    d.found = true;
    d.on = m[1] == "on";
    d.automatic = m[2].matched;
    if (m[3].matched) d.sharePercent = std::stod(m[3]);
    return d;
}

/// A cube of side 1 and optical depth `tau` across, albedo `albedo`, with `lights` (JSON) and
/// optionally a uniform emission, rendered tiny: only pass 1 and the decision matter here.
std::string writeScene(const TempDir &dir, const std::string &name, double tau, double albedo,
                       const std::string &lights, bool emission = false) {
    if (!std::ifstream(dir.file("cube.vdb")))
        writeVdb(dir.file("cube.vdb"), {makeCubeGrid("density", 16, 1.0 / 16, 1.0f)});
    const std::string path = dir.file(name + ".json");
    std::ofstream(path) << R"({
  "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [8, 8]},
  "volumes": [{"file": "cube.vdb", "sigma_a": )" << tau * (1 - albedo) << R"(, "sigma_s": )" << tau * albedo
                        << R"(, "phase_g": 0.3)"
                        << (emission ? R"(, "emission": {"grid": "density", "mode": "color", "color": [1, 0.6, 0.3], "scale": 2})" : "")
                        << R"(}],
  "lights": )" << lights << R"(,
  "render": {"photons": 20000, "spp": 1, "seed": 5}
})";
    return path;
}

const char *kSun = R"([{"type": "directional", "direction": [0.3, -1, -0.4], "irradiance": 2}])";
const char *kHiddenSky = R"([{"type": "environment", "radiance": 1, "visible": false}])";

Decision render(const TempDir &dir, const std::string &scene, const std::string &extra = "") {
    const RunResult r = runBinary(dir, "render " + q(scene) + " -v " + extra + " -o " + q(dir.file("o.exr")));
    EXPECT_EQ(r.exitCode, 0) << r.err;
    const Decision d = decision(r.err);
    EXPECT_TRUE(d.found) << scene << ": no final-gather line in\n" << r.err;
    return d;
}

}  // namespace

TEST(FinalGatherRule, FollowsTheShareOfLightScatteredMoreThanOnce) {
    TempDir dir;
    // Without emission: on, whatever the share.
    const Decision dense = render(dir, writeScene(dir, "dense", 20, 0.99, kSun));
    EXPECT_TRUE(dense.on);
    EXPECT_TRUE(dense.automatic);
    EXPECT_GT(dense.sharePercent, 80);
    const Decision absorbing = render(dir, writeScene(dir, "absorbing", 20, 0.5, kSun));
    EXPECT_TRUE(absorbing.on);
    EXPECT_GT(absorbing.sharePercent, 25);  // below the albedo: escapes
    EXPECT_LE(absorbing.sharePercent, 50);
    // Emission lighting a dense albedo-0.9 medium: most light scattered before, on.
    const Decision fire = render(dir, writeScene(dir, "fire", 20, 0.9, "[]", true));
    EXPECT_TRUE(fire.on);
    EXPECT_GT(fire.sharePercent, 60);
    // Emitting at albedo 0.5 under a sun, and thin at 0.99: most light scatters once, off.
    const Decision fireball = render(dir, writeScene(dir, "fireball", 20, 0.5, kSun, true));
    EXPECT_FALSE(fireball.on);
    EXPECT_LE(fireball.sharePercent, 50);
    const Decision thin = render(dir, writeScene(dir, "thin", 1, 0.99, kSun, true));
    EXPECT_FALSE(thin.on);
    EXPECT_LT(thin.sharePercent, 60);
    EXPECT_GT(thin.sharePercent, 10);
    // The thin emitting cube with a hidden sky alone: the gather's escaped rays are the sky's
    // estimator, so it stays on whatever the share.
    const Decision sky = render(dir, writeScene(dir, "thin_sky", 1, 0.99, kHiddenSky, true));
    EXPECT_TRUE(sky.on);
    EXPECT_LT(sky.sharePercent, 60);
    // A set value wins, and -v says it is not "auto".
    const Decision set = render(dir, dir.file("fire.json"), "--set render.final_gather=false");
    EXPECT_FALSE(set.on);
    EXPECT_FALSE(set.automatic);
}

TEST(FinalGatherRule, APhotonMapFileCarriesTheShare) {
    TempDir dir;
    // Traced by `photons` and read by `render --photon-map`: the same share, the same decision
    // as the render that traced its own (a map without the share would take the gather).
    const std::string scene = writeScene(dir, "fireball", 20, 0.5, kSun, true);
    const Decision own = render(dir, scene);
    const RunResult p = runBinary(dir, "photons " + q(scene) + " -q -o " + q(dir.file("f.photons")));
    ASSERT_EQ(p.exitCode, 0) << p.err;
    const Decision read = render(dir, scene, "--photon-map " + q(dir.file("f.photons")));
    EXPECT_FALSE(own.on);
    EXPECT_EQ(read.on, own.on);
    EXPECT_EQ(read.sharePercent, own.sharePercent);
}

// render.final_gather_bounces "auto": the long gather paths (128 vertices or more) are the sky's
// estimator where the sky is the only light; media lit by their own emission alone trace 2
// vertices before they read the map (8 in dense media; these cubes' gather balls span far less
// than 1.75 scattering lengths). Before, emission alone took the sky's rule, and the map was
// hardly read.
TEST(FinalGatherRule, EmissionAloneReadsTheMapAfterTwoVertices) {
    TempDir dir;
    const std::regex depth(R"(final gather: the map's gather balls span a median [0-9.e-]+ scattering lengths; ([^(]*)\()");
    const auto verticesLine = [&](const std::string &scene) {
        const RunResult r = runBinary(dir, "render " + q(scene) + " -v -o " + q(dir.file("o.exr")));
        EXPECT_EQ(r.exitCode, 0) << r.err;
        std::smatch m;
        EXPECT_TRUE(std::regex_search(r.err, m, depth)) << scene << ": no gather-depth line in\n" << r.err;
        return m.size() > 1 ? std::string(m[1]) : std::string();
    };
    EXPECT_EQ(verticesLine(writeScene(dir, "fire", 20, 0.9, "[]", true)), "2 more vertices before the map is read ");
    // The sky alone, with or without the emission: 128 / (1 − 0.3)² = 261.
    EXPECT_EQ(verticesLine(writeScene(dir, "sky", 20, 0.9, kHiddenSky)), "261 more vertices before the map is read ");
    EXPECT_EQ(verticesLine(writeScene(dir, "fire_sky", 20, 0.9, kHiddenSky, true)),
              "261 more vertices before the map is read ");
}
