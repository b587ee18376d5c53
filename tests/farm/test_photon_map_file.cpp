// Photon-map files (docs/farm.md): `vdb_photon photons` then `render --photon-map` gives the
// image of a render that traced its own photons, bit for bit; a map of another scene, seed or
// photon count, another format version or a corrupt file is refused with exit 3.
#include "core/error.h"
#include "photons/photon_map_file.h"
#include "scene/scene_hash.h"
#include "scene/scene_loader.h"
#include "support/run_binary.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace fs = std::filesystem;
using namespace vdbp;
using namespace vdbp::test;

namespace {

std::string writeScene(const TempDir &dir) {
    writeVdb(dir.file("cube.vdb"), {makeCubeGrid("density", 12, 1.0 / 12, [](int i, int j, int k) {
                 return float(0.3 + 0.7 * ((i * 3 + j * 5 + k * 7) % 11) / 10.0);
             })});
    const std::string path = dir.file("scene.json");
    std::ofstream(path) << R"({
  "camera": {"position": [0.4, 0.3, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [20, 12]},
  "volumes": [{"file": "cube.vdb", "sigma_a": 0.3, "sigma_s": 6, "phase_g": 0.3}],
  "lights": [{"type": "directional", "direction": [-1, -1, -0.5], "irradiance": 2}],
  "render": {"photons": 6890, "spp": 2, "gather_k": 8, "seed": 3}
})";
    return path;
}

void flipByte(const std::string &path, long offset) {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(offset);
    char c = 0;
    f.read(&c, 1);
    c ^= 0x5a;
    f.seekp(offset);
    f.write(&c, 1);
}

}  // namespace

TEST(PhotonMapFile, RoundTripsAndRefusesDamage) {
    TempDir dir;
    PhotonMapFile m;
    m.sceneHash = "v1:0123456789abcdef";
    m.origin = Vec3(1.5, -2, 1e5);
    m.emitted = 99;
    m.seconds = 0.25;
    m.multipleScatteringShare = 0.8125;
    for (int i = 0; i < 5; ++i) {
        Photon p{{float(i), 1, 2}};
        p.setDirection(Vec3(0, 0, 1));
        p.setFlux(RGB(0.5, 0.25, double(i)));
        m.photons.push_back(p);
    }
    const std::string path = dir.file("m.photons");
    writePhotonMapFile(path, m);
    EXPECT_EQ(fs::file_size(path), 144u + 5 * sizeof(Photon) + 4);
    const PhotonMapFile r = readPhotonMapFile(path);
    EXPECT_EQ(r.sceneHash, m.sceneHash);
    EXPECT_EQ(r.origin.z(), 1e5);
    EXPECT_EQ(r.emitted, 99u);
    EXPECT_EQ(r.multipleScatteringShare, 0.8125);
    ASSERT_EQ(r.photons.size(), 5u);
    EXPECT_EQ(std::memcmp(r.photons.data(), m.photons.data(), 5 * sizeof(Photon)), 0);

    auto refused = [&](const std::string &p, const std::string &what) {
        try {
            readPhotonMapFile(p);
            ADD_FAILURE() << "accepted " << what;
        } catch (const Error &e) {
            EXPECT_EQ(e.code(), kExitBadInput);
            EXPECT_CONTAINS(e.what(), what);
        }
    };
    fs::copy_file(path, dir.file("bad.photons"));
    flipByte(dir.file("bad.photons"), 144 + 40);  // a photon's bytes
    refused(dir.file("bad.photons"), "checksum mismatch");
    fs::copy_file(path, dir.file("v2.photons"));
    flipByte(dir.file("v2.photons"), 8);  // the version
    refused(dir.file("v2.photons"), "format version");
    fs::resize_file(path, fs::file_size(path) - 10);
    refused(path, "truncated");
    std::ofstream(dir.file("text.photons")) << "hello, this is not a photon map at all, not at all, no...."
                                              "..............................................................."
                                              "..............................................................";
    refused(dir.file("text.photons"), "not a vdb_photon photon map");
    refused(dir.file("none.photons"), "cannot open");
}

TEST(PhotonMapFile, RenderWithAMapEqualsRenderThatTracedItsOwn) {
    TempDir dir;
    const std::string scene = writeScene(dir);
    const RunResult p = runBinary(dir, "photons " + q(scene) + " -o " + q(dir.file("f.photons")));
    ASSERT_EQ(p.exitCode, 0) << p.err;
    EXPECT_TRUE(p.out.empty());
    EXPECT_CONTAINS(p.err, "Finished frame 1 in ");
    ASSERT_EQ(runBinary(dir, "render " + q(scene) + " -q --aov indirect -o " + q(dir.file("own.exr"))).exitCode, 0);
    // Two tiles and another camera (resolution) from the one map.
    std::string tiles;
    for (int i = 1; i <= 2; ++i) {
        const std::string t = dir.file("t" + std::to_string(i) + ".exr");
        const RunResult r = runBinary(dir, "render " + q(scene) + " -q --aov indirect --photon-map " +
                                               q(dir.file("f.photons")) + " --tile " + std::to_string(i) + "/2 -o " + q(t));
        ASSERT_EQ(r.exitCode, 0) << r.err;
        tiles += " " + q(t);
    }
    ASSERT_EQ(runBinary(dir, "merge" + tiles + " -q -o " + q(dir.file("merged.exr"))).exitCode, 0);
    const ExrContents own = readExr(dir.file("own.exr")), merged = readExr(dir.file("merged.exr"));
    ASSERT_EQ(own.channels.size(), merged.channels.size());
    for (const auto &[name, v] : own.channels)
        EXPECT_EQ(std::memcmp(v.data(), merged.channels.at(name).data(), v.size() * sizeof(float)), 0) << name;
    double indirect = 0;
    for (float v : own.channels.at("indirect.R")) indirect += v;
    EXPECT_GT(indirect, 0);  // the photons matter in this image
    const RunResult cam = runBinary(dir, "render " + q(scene) + " -q --resolution 16 16 --set camera.fov=40 "
                                         "--photon-map " + q(dir.file("f.photons")) + " -o " + q(dir.file("cam.exr")));
    EXPECT_EQ(cam.exitCode, 0) << cam.err;
}

TEST(PhotonMapFile, MapOfAnotherSceneIsRefused) {
    TempDir dir;
    const std::string scene = writeScene(dir);
    ASSERT_EQ(runBinary(dir, "photons " + q(scene) + " -q -o " + q(dir.file("f.photons"))).exitCode, 0);
    for (const char *other : {"--seed 4", "--photons 9000", "--set volumes.0.sigma_s=5", "--set lights.0.irradiance=3"}) {
        const RunResult r = runBinary(dir, "render " + q(scene) + " -q " + other + " --photon-map " +
                                               q(dir.file("f.photons")) + " -o " + q(dir.file("o.exr")));
        EXPECT_EQ(r.exitCode, kExitBadInput) << other << ": " << r.err;
        EXPECT_CONTAINS(r.err, "made for another scene");
        EXPECT_FALSE(fs::exists(dir.file("o.exr")));
    }
    // Another .vdb with the same name is another scene too.
    writeVdb(dir.file("cube.vdb"), {makeCubeGrid("density", 12, 1.0 / 12, 0.5f)});
    RunResult r = runBinary(dir, "render " + q(scene) + " -q --photon-map " + q(dir.file("f.photons")) + " -o " +
                                     q(dir.file("o.exr")));
    EXPECT_EQ(r.exitCode, kExitBadInput) << r.err;
    // A damaged map: exit 3 naming it.
    flipByte(dir.file("f.photons"), 200);
    r = runBinary(dir, "render " + q(scene) + " -q --photon-map " + q(dir.file("f.photons")) + " -o " + q(dir.file("o.exr")));
    EXPECT_EQ(r.exitCode, kExitBadInput);
    EXPECT_CONTAINS(r.err, "f.photons");
    EXPECT_FALSE(fs::exists(dir.file("o.exr")));
    r = runBinary(dir, "render " + q(scene) + " -q --integrator path --photon-map " + q(dir.file("f.photons")) +
                           " -o " + q(dir.file("o.exr")));
    EXPECT_EQ(r.exitCode, kExitUsage);
}

// The photons follow mirrors and glass: a glass sphere focuses them into the medium, and the
// surfaces' own caustic and global maps are not in a photon-map file. So the photon scene hash
// covers the surfaces, and a scene with surfaces neither writes nor reads a photon-map file
// (before, a map traced without the sphere was accepted by a render of the scene with it, which
// then had no surface photons at all).
TEST(PhotonMapFile, ScenesWithSurfacesDoNotShareMaps) {
    TempDir dir;
    const std::string plain = writeScene(dir);
    const std::string glass = dir.file("glass.json");
    {
        std::ifstream in(plain);
        std::string text((std::istreambuf_iterator<char>(in)), {});
        const std::string anchor = R"("render":)";
        text.insert(text.find(anchor), R"("surfaces": [{"type": "sphere", "center": [0, 0.9, 0], "radius": 0.3, "material": {"type": "dielectric", "ior": 1.5}}],
  )");
        std::ofstream(glass) << text;
    }
    ASSERT_EQ(runBinary(dir, "photons " + q(plain) + " -q -o " + q(dir.file("f.photons"))).exitCode, 0);

    RunResult r = runBinary(dir, "render " + q(glass) + " -q --photon-map " + q(dir.file("f.photons")) +
                                     " -o " + q(dir.file("o.exr")));
    EXPECT_EQ(r.exitCode, kExitUsage) << r.err;
    EXPECT_CONTAINS(r.err, "surfaces");
    EXPECT_FALSE(fs::exists(dir.file("o.exr")));

    r = runBinary(dir, "photons " + q(glass) + " -q -o " + q(dir.file("g.photons")));
    EXPECT_EQ(r.exitCode, kExitUsage) << r.err;
    EXPECT_CONTAINS(r.err, "surfaces");
    EXPECT_FALSE(fs::exists(dir.file("g.photons")));

    // The hashes themselves: the surfaces are in the photon hash, their gather counts in the
    // image hash, and a scene without surfaces keeps the hash it had.
    SceneDesc a = loadSceneFile(plain, 1, {}), b = loadSceneFile(glass, 1, {});
    const std::string ha = photonSceneHash(a, ""), hb = photonSceneHash(b, "");
    EXPECT_NE(ha, hb);
    SceneDesc c = b;
    c.surfaces[0].material.ior = 1.33;
    EXPECT_NE(photonSceneHash(c, ""), hb);
    c = b;
    c.surfaces[0].radius = 0.31;
    EXPECT_NE(photonSceneHash(c, ""), hb);
    c = b;
    c.render.causticGatherK = 16;
    EXPECT_EQ(photonSceneHash(c, ""), hb);
    EXPECT_NE(imageHash(c, hb, ""), imageHash(b, hb, ""));
    a.render.causticGatherK = 16;  // no surfaces: no effect, no change
    EXPECT_EQ(imageHash(a, ha, ""), imageHash(loadSceneFile(plain, 1, {}), ha, ""));
}
