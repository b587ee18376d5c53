// End-to-end tests of the farm features through the binary (docs/farm.md): --frames (OpenCue
// syntax) with output patterns, --skip-existing, missing frames, farm progress lines; --crop and
// --tile with `merge`, which must give the full render bit for bit.
#include "core/error.h"
#include "core/frame_range.h"
#include "support/run_binary.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;
using namespace vdbp;
using namespace vdbp::test;

namespace {

void writeCube(const std::string &path, float base = 0.3f) {
    writeVdb(path, {makeCubeGrid("density", 12, 1.0 / 12, [base](int i, int j, int k) {
                 return float(base + 0.7 * ((i * 3 + j * 5 + k * 7) % 11) / 10.0);
             })});
}

/// A small scene (20x12) over the volume file pattern `vdb` (relative to the scene).
std::string writeScene(const TempDir &dir, const std::string &vdb, const std::string &name = "scene.json") {
    const std::string path = dir.file(name);
    std::ofstream(path) << R"({
  "camera": {"position": [0.4, 0.3, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [20, 12]},
  "volumes": [{"file": ")" << vdb << R"(", "sigma_a": 0.5, "sigma_s": 4, "phase_g": 0.3}],
  "lights": [{"type": "directional", "direction": [-1, -1, -0.5], "irradiance": 2},
             {"type": "environment", "radiance": 0.1}],
  "render": {"photons": 2140, "spp": 2, "gather_k": 8}
})";
    return path;
}

/// The `Progress: N%` values of one frame's lines, in order.
std::vector<int> progressOf(const std::string &err, int frame) {
    std::vector<int> out;
    std::istringstream in(err);
    const std::string tag = "(frame " + std::to_string(frame) + " ";
    for (std::string line; std::getline(in, line);)
        if (line.rfind("Progress: ", 0) == 0 && line.find(tag) != std::string::npos)
            out.push_back(std::atoi(line.c_str() + 10));
    return out;
}

}  // namespace

TEST(FrameRange, OpenCueSyntax) {
    EXPECT_EQ(parseFrameRange("7"), (std::vector<int>{7}));
    EXPECT_EQ(parseFrameRange("1-5"), (std::vector<int>{1, 2, 3, 4, 5}));
    EXPECT_EQ(parseFrameRange("1-10x3"), (std::vector<int>{1, 4, 7, 10}));
    EXPECT_EQ(parseFrameRange("1-10y3"), (std::vector<int>{2, 3, 5, 6, 8, 9}));
    EXPECT_EQ(parseFrameRange("1-10:3"), (std::vector<int>{1, 4, 7, 10, 3, 5, 9, 2, 6, 8}));
    EXPECT_EQ(parseFrameRange("1,5,10-12"), (std::vector<int>{1, 5, 10, 11, 12}));
    EXPECT_EQ(parseFrameRange("3-1"), (std::vector<int>{3, 2, 1}));
    EXPECT_EQ(parseFrameRange("-2-1"), (std::vector<int>{-2, -1, 0, 1}));
    EXPECT_EQ(parseFrameRange("-8--6"), (std::vector<int>{-8, -7, -6}));
    EXPECT_EQ(parseFrameRange("1-3,2,3-4"), (std::vector<int>{1, 2, 3, 4}));  // each frame once
    for (const char *bad : {"", "a", "1-", "1-5x0", "1-5z2", "1,,2", "1-5x2q", "1-2000000000"}) {
        try {
            parseFrameRange(bad);
            ADD_FAILURE() << "accepted '" << bad << "'";
        } catch (const Error &e) {
            EXPECT_EQ(e.code(), kExitUsage) << bad;
            EXPECT_CONTAINS(e.what(), "--frames");
        }
    }
}

TEST(Farm, FramesRenderAChunkWithPatternsAndProgress) {
    TempDir dir;
    for (int f = 1; f <= 3; ++f) writeCube(dir.file("cube." + std::to_string(f) + ".vdb"), 0.2f + 0.2f * f);
    const std::string scene = writeScene(dir, "cube.$F.vdb");
    // Three output pattern styles, one per run; frames 1-3x2 = 1, 3.
    const RunResult r = runBinary(dir, "render " + q(scene) + " --frames 1-3x2 -o " + q(dir.file("a.####.exr")));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;  // logs on stderr only
    EXPECT_TRUE(fs::exists(dir.file("a.0001.exr")));
    EXPECT_FALSE(fs::exists(dir.file("a.0002.exr")));
    EXPECT_TRUE(fs::exists(dir.file("a.0003.exr")));
    EXPECT_CONTAINS(r.err, "Finished frame 1 in ");
    EXPECT_CONTAINS(r.err, "Finished frame 3 in ");
    for (int f : {1, 3}) {
        const std::vector<int> p = progressOf(r.err, f);
        ASSERT_FALSE(p.empty()) << r.err;
        for (size_t i = 1; i < p.size(); ++i) EXPECT_GT(p[i], p[i - 1]) << "frame " << f << "\n" << r.err;
        EXPECT_EQ(p.back(), 100);
    }
    // The frames differ (each read its own file) and say which frame they are.
    const ExrContents a1 = readExr(dir.file("a.0001.exr")), a3 = readExr(dir.file("a.0003.exr"));
    EXPECT_EQ(a1.attributes.at("vdbp/frame"), "1");
    EXPECT_EQ(a3.attributes.at("vdbp/frame"), "3");
    EXPECT_NE(a1.channels.at("A"), a3.channels.at("A"));

    const RunResult p = runBinary(dir, "render " + q(scene) + " --frames 2 -q -o " + q(dir.file("b.%04d.exr")));
    EXPECT_EQ(p.exitCode, 0) << p.err;
    EXPECT_TRUE(fs::exists(dir.file("b.0002.exr")));
    EXPECT_TRUE(p.err.empty()) << p.err;  // -q: nothing but errors
    const RunResult h = runBinary(dir, "render " + q(scene) + " --frames 1,2 -q -o " + q(dir.file("c.$F4.exr")));
    EXPECT_EQ(h.exitCode, 0) << h.err;
    EXPECT_TRUE(fs::exists(dir.file("c.0001.exr")) && fs::exists(dir.file("c.0002.exr")));
    // Frame 2 rendered alone or in a chunk is the same image.
    EXPECT_EQ(readExr(dir.file("b.0002.exr")).channels, readExr(dir.file("c.0002.exr")).channels);

    // Several frames into one file name is a usage error, before any work.
    const RunResult u = runBinary(dir, "render " + q(scene) + " --frames 1-2 -o " + q(dir.file("one.exr")));
    EXPECT_EQ(u.exitCode, kExitUsage);
    EXPECT_CONTAINS(u.err, "no frame pattern");
    EXPECT_FALSE(fs::exists(dir.file("one.exr")));
}

TEST(Farm, MissingFrameIsAnErrorNamingItOrSkipped) {
    TempDir dir;
    writeCube(dir.file("cube.0001.vdb"));
    writeCube(dir.file("cube.0003.vdb"));
    const std::string scene = writeScene(dir, "cube.####.vdb");
    const RunResult e = runBinary(dir, "render " + q(scene) + " --frames 1-3 -q -o " + q(dir.file("o.####.exr")));
    EXPECT_EQ(e.exitCode, kExitBadInput) << e.err;
    EXPECT_CONTAINS(e.err, "frame 2: missing volumes[0].file");
    EXPECT_CONTAINS(e.err, "cube.0002.vdb");
    EXPECT_FALSE(fs::exists(dir.file("o.0002.exr")));

    const RunResult s = runBinary(dir, "render " + q(scene) + " --frames 1-3 --missing-frames skip -o " +
                                           q(dir.file("s.####.exr")));
    EXPECT_EQ(s.exitCode, 0) << s.err;
    EXPECT_CONTAINS(s.err, "frame 2: skipped");
    EXPECT_TRUE(fs::exists(dir.file("s.0001.exr")));
    EXPECT_FALSE(fs::exists(dir.file("s.0002.exr")));
    EXPECT_TRUE(fs::exists(dir.file("s.0003.exr")));
}

TEST(Farm, SkipExistingLeavesFinishedFramesAlone) {
    TempDir dir;
    writeCube(dir.file("cube.vdb"));
    const std::string scene = writeScene(dir, "cube.vdb");
    std::ofstream(dir.file("o.0002.exr")) << "finished earlier";
    const RunResult r = runBinary(dir, "render " + q(scene) + " --frames 1-3 --skip-existing -o " +
                                           q(dir.file("o.####.exr")));
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_CONTAINS(r.err, "frame 2: skipped");
    EXPECT_EQ(slurp(dir.file("o.0002.exr")), "finished earlier");
    EXPECT_TRUE(fs::exists(dir.file("o.0001.exr")) && fs::exists(dir.file("o.0003.exr")));
    // Only the outputs: no temporary left behind.
    EXPECT_EQ(dirEntries(dir.path()),
              (std::vector<std::string>{"cube.vdb", "o.0001.exr", "o.0002.exr", "o.0003.exr", "scene.json"}));
}

TEST(Farm, TilesMergeBitForBitIntoTheFullRender) {
    TempDir dir;
    writeCube(dir.file("cube.vdb"));
    const std::string scene = writeScene(dir, "cube.vdb");
    const std::string common = " -q --seed 7 --aov direct,depth ";
    ASSERT_EQ(runBinary(dir, "render " + q(scene) + common + "-o " + q(dir.file("full.exr"))).exitCode, 0);
    std::string tiles;
    for (int i = 1; i <= 3; ++i) {
        const std::string t = dir.file("t" + std::to_string(i) + ".exr");
        const RunResult r = runBinary(dir, "render " + q(scene) + common + "--tile " + std::to_string(i) +
                                               "/3 --threads 1 -o " + q(t));
        ASSERT_EQ(r.exitCode, 0) << r.err;
        tiles += " " + q(t);
    }
    // A tile's data window is its band of rows, its display window the full image.
    const ExrContents t2 = readExr(dir.file("t2.exr"));
    EXPECT_EQ(t2.dataX0, 0);
    EXPECT_EQ(t2.dataX1, 19);
    EXPECT_EQ(t2.dataY0, 4);
    EXPECT_EQ(t2.dataY1, 7);
    EXPECT_EQ(t2.displayX1, 19);
    EXPECT_EQ(t2.displayY1, 11);
    EXPECT_EQ(t2.attributes.at("vdbp/tile"), "2/3");

    // Merged in any order, the tiles are the full render: every channel, every bit.
    const RunResult m = runBinary(dir, "merge " + q(dir.file("t3.exr")) + tiles.substr(0, tiles.rfind(' ')) +
                                           " -o " + q(dir.file("merged.exr")));
    ASSERT_EQ(m.exitCode, 0) << m.err;
    EXPECT_TRUE(m.out.empty());
    const ExrContents full = readExr(dir.file("full.exr")), merged = readExr(dir.file("merged.exr"));
    EXPECT_EQ(merged.dataY0, 0);
    EXPECT_EQ(merged.dataY1, 11);
    ASSERT_EQ(merged.channels.size(), full.channels.size());
    EXPECT_TRUE(merged.channels.count("direct.R") && merged.channels.count("depth.Z"));
    for (const auto &[name, values] : full.channels) {
        const std::vector<float> &mv = merged.channels.at(name);
        ASSERT_EQ(mv.size(), values.size());
        EXPECT_EQ(std::memcmp(mv.data(), values.data(), values.size() * sizeof(float)), 0) << name;
    }
    // The render's metadata survives; the tile's own window does not.
    for (const char *key : {"vdbp/seed", "vdbp/image_hash", "vdbp/photon_scene_hash", "vdbp/spp",
                            "vdbp/ocio/colorspace"})
        EXPECT_EQ(merged.attributes.at(key), full.attributes.at(key)) << key;
    EXPECT_EQ(merged.attributes.count("vdbp/tile"), 0u);
    EXPECT_EQ(merged.attributes.at("vdbp/merged_tiles"), "3");

    // A crop is the same pixels as the full render at its place.
    ASSERT_EQ(runBinary(dir, "render " + q(scene) + common + "--crop 3,2,11,9 -o " + q(dir.file("crop.exr"))).exitCode, 0);
    const ExrContents crop = readExr(dir.file("crop.exr"));
    EXPECT_EQ(crop.dataX0, 3);
    EXPECT_EQ(crop.dataY1, 8);
    for (int y = 2; y < 9; ++y)
        for (int x = 3; x < 11; ++x)
            EXPECT_EQ(crop.channels.at("R")[size_t(y - 2) * 8 + (x - 3)], full.channels.at("R")[size_t(y) * 20 + x]);
}

TEST(Farm, MergeRefusesOverlapsGapsAndOtherRenders) {
    TempDir dir;
    writeCube(dir.file("cube.vdb"));
    const std::string scene = writeScene(dir, "cube.vdb");
    auto tile = [&](const std::string &spec, const std::string &name, const std::string &extra = "") {
        const RunResult r = runBinary(dir, "render " + q(scene) + " -q --tile " + spec + extra + " -o " + q(dir.file(name)));
        ASSERT_EQ(r.exitCode, 0) << r.err;
    };
    tile("1/2", "a1.exr");
    tile("2/2", "a2.exr");
    tile("2/2", "b2.exr", " --seed 99");
    tile("1/3", "c1.exr");
    const std::string out = dir.file("m.exr");
    auto merge = [&](const std::string &files) { return runBinary(dir, "merge " + files + " -o " + q(out)); };

    RunResult r = merge(q(dir.file("a1.exr")));
    EXPECT_EQ(r.exitCode, kExitBadInput);
    EXPECT_CONTAINS(r.err, "uncovered");
    r = merge(q(dir.file("a1.exr")) + " " + q(dir.file("a2.exr")) + " " + q(dir.file("c1.exr")));
    EXPECT_EQ(r.exitCode, kExitBadInput);
    EXPECT_CONTAINS(r.err, "overlaps");
    r = merge(q(dir.file("a1.exr")) + " " + q(dir.file("b2.exr")));
    EXPECT_EQ(r.exitCode, kExitBadInput);
    EXPECT_CONTAINS(r.err, "different render");
    r = merge(q(dir.file("a1.exr")) + " " + q(dir.file("nope.exr")));
    EXPECT_EQ(r.exitCode, kExitBadInput);
    EXPECT_CONTAINS(r.err, "nope.exr");
    EXPECT_FALSE(fs::exists(out));
    r = merge(q(dir.file("a1.exr")) + " " + q(dir.file("a2.exr")));
    EXPECT_EQ(r.exitCode, 0) << r.err;

    // Bad --tile / --crop values are usage errors.
    for (const char *bad : {"--tile 0/2", "--tile 3/2", "--tile 1/13", "--crop 0,0,21,5", "--crop 4,4,4,8",
                            "--tile 1/2 --crop 0,0,2,2"}) {
        r = runBinary(dir, "render " + q(scene) + " -q " + bad + " -o " + q(dir.file("bad.exr")));
        EXPECT_EQ(r.exitCode, kExitUsage) << bad << ": " << r.err;
        EXPECT_FALSE(fs::exists(dir.file("bad.exr")));
    }
}

TEST(Farm, HalfTilesMergeBitForBitAndStayHalf) {
    TempDir dir;
    writeCube(dir.file("cube.vdb"));
    const std::string scene = writeScene(dir, "cube.vdb");
    ASSERT_EQ(runBinary(dir, "render " + q(scene) + " -q --half -o " + q(dir.file("full.exr"))).exitCode, 0);
    for (const char *t : {"1/2", "2/2"})
        ASSERT_EQ(runBinary(dir, "render " + q(scene) + " -q --half --tile " + t + " -o " +
                                     q(dir.file(std::string("t") + t[0] + ".exr"))).exitCode, 0);
    ASSERT_EQ(runBinary(dir, "merge " + q(dir.file("t1.exr")) + " " + q(dir.file("t2.exr")) + " -o " +
                                 q(dir.file("m.exr"))).exitCode, 0);
    EXPECT_EQ(readExr(dir.file("m.exr")).channels, readExr(dir.file("full.exr")).channels);
    EXPECT_EQ(readExrChannelTypes(dir.file("m.exr")), readExrChannelTypes(dir.file("full.exr")));
    EXPECT_EQ(readExrChannelTypes(dir.file("m.exr")).at("R"), "half");
}
