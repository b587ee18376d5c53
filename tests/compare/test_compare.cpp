// vdb_photon compare: frame patterns on disk, grid statistics and differences on grids with known answers
// (identical, +0.1 in a region, one voxel, a half-float copy, another voxel size), the CLI's
// report, exit codes and --fail-above gate, matched renders with --scene, and two real Blender
// caches over their frames (skipped without ../shared/vdb).
#include <gtest/gtest.h>
#include <openvdb/io/File.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>

#include "compare/frame_compare.h"
#include "compare/grid_diff.h"
#include "compare/image_metrics.h"
#include "compare/report.h"
#include "compare/sequence.h"
#include "core/error.h"
#include "support/run_binary.h"
#include "support/test_scenes.h"

namespace fs = std::filesystem;
using namespace vdbp;
using namespace vdbp::test;

namespace {

constexpr int kN = 32;
constexpr double kVoxel = 0.1;

/// A 32³ density cube (voxel 0.1) with values 0.3..1.0 that half floats cannot hold exactly.
openvdb::FloatGrid::Ptr densityCube() {
    return makeCubeGrid("density", kN, kVoxel, [](int i, int j, int k) {
        return float(0.3 + 0.7 * ((i * 3 + j * 5 + k * 7) % 11) / 10.0 + 0.0123);
    });
}

/// Adds @p delta to voxels i in [i0, i1], j and k in [j0, j1] (activating those outside).
void addToRegion(openvdb::FloatGrid &g, int i0, int i1, int j0, int j1, float delta) {
    auto acc = g.getAccessor();
    for (int i = i0; i <= i1; ++i)
        for (int j = j0; j <= j1; ++j)
            for (int k = j0; k <= j1; ++k) {
                const openvdb::Coord c(i, j, k);
                acc.setValueOn(c, acc.getValue(c) + delta);
            }
}

const GridComparison &gridNamed(const FrameComparison &f, const std::string &name) {
    for (const GridComparison &g : f.grids)
        if (g.name == name) return g;
    throw std::runtime_error("no grid " + name);
}

nlohmann::json parseJson(const std::string &text) {
    return nlohmann::json::parse(text);
}

bool hasNote(const GridComparison &g, const std::string &part) {
    for (const std::string &n : g.notes)
        if (n.find(part) != std::string::npos) return true;
    return false;
}

}  // namespace

TEST(CompareSequence, FindsTheFramesOfAPatternOnDisk) {
    TempDir dir;
    for (const char *name : {"s_0001.vdb", "s_0003.vdb", "s_12.vdb", "s_0002.vdb.tmp", "other.vdb"})
        std::ofstream(dir.file(name)) << "x";
    EXPECT_TRUE(isFramePattern(dir.file("s_####.vdb")));
    EXPECT_FALSE(isFramePattern(dir.file("s_0001.vdb")));
    EXPECT_EQ(framesOnDisk(dir.file("s_####.vdb")), (std::vector<int>{1, 3}));
    EXPECT_EQ(framesOnDisk(dir.file("s_%d.vdb")), (std::vector<int>{12}));
}

TEST(CompareGrids, IdenticalGridsDifferByNothing) {
    TempDir dir;
    writeVdb(dir.file("a.vdb"), {densityCube()});
    const FrameComparison f = compareFrame(dir.file("a.vdb"), dir.file("a.vdb"), {}, std::nullopt);
    const GridComparison &g = gridNamed(f, "density");
    ASSERT_TRUE(g.diff.compared);
    EXPECT_EQ(g.diff.unionVoxels, uint64_t(kN) * kN * kN);
    EXPECT_EQ(g.diff.differingVoxels, 0u);
    EXPECT_EQ(g.diff.rms, 0.0);
    EXPECT_EQ(g.diff.maxAbs, 0.0);
    EXPECT_FALSE(g.diff.maxAt);
    EXPECT_TRUE(g.transformsMatch);
    EXPECT_EQ(*g.a.mass, *g.b.mass);
    EXPECT_NEAR(*g.a.mass, *g.a.sum * kVoxel * kVoxel * kVoxel, 1e-12);
}

TEST(CompareGrids, FindsAddedRegionWithItsMaxPositionAndMass) {
    TempDir dir;
    auto a = densityCube();
    auto region = a->deepCopy();
    // +0.1 over i 28..35, j and k 4..7: 128 voxels, the 64 with i >= 32 outside A's cube.
    addToRegion(*region, 28, 35, 4, 7, 0.1f);
    auto single = a->deepCopy();
    addToRegion(*single, 9, 9, 13, 13, 0.1f);  // one voxel, (9, 13, 13)
    writeVdb(dir.file("a.vdb"), {a});
    writeVdb(dir.file("region.vdb"), {region});
    writeVdb(dir.file("single.vdb"), {single});

    const GridComparison g = gridNamed(
        compareFrame(dir.file("a.vdb"), dir.file("region.vdb"), {"density"}, std::nullopt),
        "density");
    const double n = double(kN) * kN * kN + 64, voxelVolume = kVoxel * kVoxel * kVoxel;
    ASSERT_TRUE(g.diff.compared);
    EXPECT_EQ(g.diff.unionVoxels, uint64_t(n));
    EXPECT_EQ(g.diff.differingVoxels, 128u);
    EXPECT_NEAR(g.diff.maxAbs, 0.1, 1e-6);
    EXPECT_NEAR(g.diff.l1, 0.1 * 128 / n, 1e-8);
    EXPECT_NEAR(g.diff.rms, std::sqrt(0.01 * 128 / n), 1e-7);
    EXPECT_NEAR(*g.b.mass - *g.a.mass, 0.1 * 128 * voxelVolume, 1e-6);
    ASSERT_TRUE(g.diff.maxAtIndex && g.diff.maxAt);
    const auto &ijk = *g.diff.maxAtIndex;
    EXPECT_TRUE(ijk[0] >= 28 && ijk[0] <= 35 && ijk[1] >= 4 && ijk[1] <= 7 && ijk[2] >= 4 &&
                ijk[2] <= 7)
        << ijk[0] << "," << ijk[1] << "," << ijk[2];
    const openvdb::Vec3d w = a->transform().indexToWorld(openvdb::Coord(ijk[0], ijk[1], ijk[2]));
    EXPECT_NEAR((*g.diff.maxAt)[0], w.x(), 1e-12);
    EXPECT_EQ(g.b.activeVoxels, g.a.activeVoxels + 64);

    // One voxel: the position is exact, and it is the world centre of voxel (9, 13, 13).
    const GridComparison s = gridNamed(
        compareFrame(dir.file("a.vdb"), dir.file("single.vdb"), {"density"}, std::nullopt),
        "density");
    ASSERT_TRUE(s.diff.maxAt);
    EXPECT_EQ(*s.diff.maxAtIndex, (std::array<int, 3>{9, 13, 13}));
    const openvdb::Vec3d c = a->transform().indexToWorld(openvdb::Coord(9, 13, 13));
    for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ((*s.diff.maxAt)[size_t(i)], c[i]);
    EXPECT_NEAR(s.diff.maxValueB - s.diff.maxValueA, 0.1, 1e-6);
    EXPECT_EQ(s.diff.differingVoxels, 1u);
}

TEST(CompareGrids, HalfFloatCopyHasSmallNonZeroRms) {
    TempDir dir;
    auto a = densityCube();
    writeVdb(dir.file("a.vdb"), {a});
    auto half = a->deepCopy();
    half->setSaveFloatAsHalf(true);
    writeVdb(dir.file("half.vdb"), {half});
    const GridComparison g = gridNamed(
        compareFrame(dir.file("a.vdb"), dir.file("half.vdb"), {}, std::nullopt), "density");
    EXPECT_TRUE(g.b.savedAsHalf);
    EXPECT_FALSE(g.a.savedAsHalf);
    EXPECT_TRUE(hasNote(g, "half floats in B only"));
    // Values 0.31..1.01 in half precision (11-bit significand) are off by at most half a step:
    // 2^-12 below 1, 2^-11 from 1 to 2.
    EXPECT_GT(g.diff.rms, 1e-5);
    EXPECT_LT(g.diff.rms, 3e-4);
    EXPECT_LE(g.diff.maxAbs, std::ldexp(1.0, -11) * 1.0001);
    EXPECT_GT(g.diff.differingVoxels, g.diff.unionVoxels / 2);
}

TEST(CompareGrids, ResamplesBOntoAWhenTheVoxelSizeDiffers) {
    TempDir dir;
    // The same world box, [-0.8, 0.8]³, at voxel 0.1 (A) and 0.05 (B), density 1 everywhere.
    writeVdb(dir.file("a.vdb"), {makeCubeGrid("density", 16, 0.1, 1.0f)});
    writeVdb(dir.file("b.vdb"), {makeCubeGrid("density", 32, 0.05, 1.0f)});
    const GridComparison g =
        gridNamed(compareFrame(dir.file("a.vdb"), dir.file("b.vdb"), {}, std::nullopt), "density");
    ASSERT_TRUE(g.diff.compared);
    EXPECT_TRUE(g.diff.resampled);
    EXPECT_FALSE(g.transformsMatch);
    EXPECT_TRUE(hasNote(g, "voxel size differs"));
    EXPECT_TRUE(hasNote(g, "resampled"));
    EXPECT_NEAR(*g.b.mass / *g.a.mass, 1.0, 1e-9);  // both 1.6³ world units of density 1
    // Inside, B resampled is exactly 1; only the outer shell of A's cube sees B's edge.
    EXPECT_LT(g.diff.l1, 0.1);
    EXPECT_EQ(g.diff.unionVoxels, uint64_t(16 * 16 * 16));
}

TEST(CompareGrids, VectorGridsAndTypeMismatches) {
    TempDir dir;
    auto v = openvdb::Vec3SGrid::create(openvdb::Vec3s(0));
    v->setName("velocity");
    v->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(3, 0, 0));
    auto w = v->deepCopy();
    w->tree().setValue(openvdb::Coord(1, 2, 3), openvdb::Vec3s(0, 4, 0));
    auto asDensity = openvdb::Vec3SGrid::create(openvdb::Vec3s(0));
    asDensity->setName("density");
    writeVdb(dir.file("a.vdb"), {v, densityCube()});
    writeVdb(dir.file("b.vdb"), {w, asDensity});
    const FrameComparison f = compareFrame(dir.file("a.vdb"), dir.file("b.vdb"), {}, std::nullopt);
    const GridComparison &vel = gridNamed(f, "velocity");
    ASSERT_TRUE(vel.diff.compared);
    EXPECT_NEAR(vel.diff.maxAbs, 5.0, 1e-6);  // |(0,4,0) − (3,0,0)|
    EXPECT_FALSE(vel.a.mass);                 // no mass for vectors
    EXPECT_DOUBLE_EQ(*vel.a.max, 3.0);
    const GridComparison &den = gridNamed(f, "density");
    EXPECT_FALSE(den.diff.compared);
    EXPECT_TRUE(hasNote(den, "not compared"));

    // A grid in neither file is an input error naming both files' grids.
    try {
        compareFrame(dir.file("a.vdb"), dir.file("b.vdb"), {"temprature"}, std::nullopt);
        ADD_FAILURE() << "accepted a grid that is in neither file";
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), kExitBadInput);
        EXPECT_NE(std::string(e.what()).find("temprature"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("velocity"), std::string::npos) << e.what();
    }
}

TEST(CompareGrids, NanValuesAreCountedNotReported) {
    TempDir dir;
    auto a = densityCube();
    auto b = a->deepCopy();
    b->tree().setValue(openvdb::Coord(3, 4, 5), std::numeric_limits<float>::quiet_NaN());
    writeVdb(dir.file("a.vdb"), {a});
    writeVdb(dir.file("b.vdb"), {b});
    CompareReport r;
    r.frames.push_back(compareFrame(dir.file("a.vdb"), dir.file("b.vdb"), {}, std::nullopt));
    const GridComparison &g = gridNamed(r.frames[0], "density");
    EXPECT_EQ(g.b.nonFinite, 1u);
    EXPECT_EQ(g.diff.nonFiniteVoxels, 1u);
    EXPECT_EQ(g.diff.rms, 0.0);
    EXPECT_TRUE(hasNote(g, "NaN"));
    std::ostringstream json, table;
    printJson(r, json);
    printTable(r, table);
    for (std::string text : {json.str(), table.str()}) {
        text = std::regex_replace(text, std::regex("NaN or infinite"), "");  // the notes
        EXPECT_FALSE(std::regex_search(text, std::regex("\\b(nan|inf)\\b", std::regex::icase)))
            << text;
    }
    EXPECT_NO_THROW(nlohmann::json::parse(json.str()));
}

TEST(CompareImages, MetricsOfKnownImages) {
    Image a(4, 2), b(4, 2);
    for (size_t i = 0; i < a.rgba.size(); ++i) a.rgba[i] = b.rgba[i] = 0.5f;
    ImageMetrics same = measureImages(a, a, 0.05);
    EXPECT_EQ(same.relMse, 0.0);
    EXPECT_FALSE(same.psnr);
    EXPECT_EQ(same.overThreshold, 0.0);
    b.pixel(1, 1)[0] = 0.6f;  // one channel of one pixel of eight
    const ImageMetrics m = measureImages(a, b, 0.05);
    EXPECT_NEAR(m.relMse, 0.01 / (0.25 + 0.01) / 24, 1e-7);
    EXPECT_NEAR(m.mse, 0.01 / 24, 1e-8);
    ASSERT_TRUE(m.psnr);
    EXPECT_NEAR(*m.psnr, 10 * std::log10(0.25 / (0.01 / 24)), 1e-4);
    EXPECT_DOUBLE_EQ(m.overThreshold, 1.0 / 8);
    const Image d = signedDifference(a, b);
    EXPECT_NEAR(d.pixel(1, 1)[0], 0.1f, 1e-6);
    const Rgb8Image heat = differenceHeatmap(d, 0.1);
    EXPECT_GT(heat.height, 2);  // the image and the colour scale under it
    const uint8_t *hot = &heat.rgb[(1 * 4 + 1) * 3], *zero = &heat.rgb[0];
    EXPECT_GT(hot[0], hot[2]);    // red where B is brighter
    EXPECT_EQ(zero[0], zero[2]);  // white-grey where equal
}

TEST(CompareGates, ParseAndEvaluate) {
    EXPECT_EQ(parseGate("density.rms=0.01").limit, 0.01);
    EXPECT_EQ(parseGate("my.grid.mass_change=0.5").metric, "my.grid.mass_change");
    for (const char *bad :
         {"density.rms", "density.rsm=1", "image.rms=1", "rms=1", "density.rms=x"})
        EXPECT_THROW(parseGate(bad), Error) << bad;
    CompareReport r;
    FrameComparison f;
    f.frame = 3;
    GridComparison g;
    g.name = "density";
    g.diff.compared = true;
    g.diff.rms = 0.2;
    f.grids.push_back(g);
    r.frames.push_back(f);
    r.gates = {parseGate("density.rms=0.3")};
    EXPECT_FALSE(evaluateGates(r));
    r.gates = {parseGate("density.rms=0.1")};
    EXPECT_TRUE(evaluateGates(r));
    EXPECT_EQ(*r.gates[0].worstFrame, 3);
    r.gates = {parseGate("flame.rms=1")};  // never measured: fails
    EXPECT_TRUE(evaluateGates(r));
}

TEST(CompareCli, IdenticalFilesExitZeroAndBadUsageIsCodeTwo) {
    TempDir dir;
    const std::string a = dir.file("a.vdb");
    writeVdb(a, {densityCube()});
    RunResult r = runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(a) +
                                  " --json --fail-above density.rms=0");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const nlohmann::json j = parseJson(r.out);
    const auto &d = j["frames"][0]["grids"]["density"]["diff"];
    EXPECT_EQ(d["rms"], 0.0);
    EXPECT_EQ(d["max_abs"], 0.0);
    EXPECT_EQ(d["mass_ratio"], 1.0);
    EXPECT_EQ(j["failed"], false);

    r = runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(a));
    EXPECT_EQ(r.exitCode, 0);
    EXPECT_NE(r.out.find("density"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("union voxels"), std::string::npos) << r.out;

    EXPECT_EQ(runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(a) +
                              " --fail-above density.rsm=1")
                  .exitCode,
              2);
    EXPECT_EQ(
        runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(a) + " --frames 1-3").exitCode,
        2);
    EXPECT_EQ(
        runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(a) + " --scene x.json").exitCode,
        2);
    r = runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(dir.file("nope.vdb")));
    EXPECT_EQ(r.exitCode, 3);
    EXPECT_NE(r.err.find("nope.vdb"), std::string::npos) << r.err;
    EXPECT_EQ(
        runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(a) + " --grids nope").exitCode,
        3);
}

TEST(CompareCli, MatchedRendersOfIdenticalCachesAreIdentical) {
    TempDir dir;
    const std::string a = dir.file("a.vdb"), b = dir.file("b.vdb"), scene = dir.file("scene.json");
    auto grid = makeBlobGrid("density", 16, 1.0 / 16, 0.5);
    writeVdb(a, {grid});
    auto bumped = grid->deepCopy();
    addToRegion(*bumped, -3, 3, -3, 3, 0.5f);
    writeVdb(b, {bumped});
    std::ofstream(scene) << R"({
  "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [24, 16]},
  "volumes": [{"file": "placeholder.vdb", "sigma_a": 0.5, "sigma_s": 4}],
  "lights": [{"type": "directional", "direction": [-1, -1, -0.5], "irradiance": 2}],
  "render": {"photons": 240, "spp": 1, "gather_k": 8}
})";
    const std::string out = dir.file("report");
    RunResult r = runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(a) + " --scene " +
                                  shellQuote(scene) + " -o " + shellQuote(out) + " --json -q");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    nlohmann::json img = parseJson(r.out)["frames"][0]["image"];
    EXPECT_EQ(img["relmse"], 0.0);
    EXPECT_TRUE(img["psnr"].is_null());
    for (const char *f : {"a.exr", "b.exr", "a.png", "diff.exr", "heatmap.png", "side_by_side.png",
                          "report.json", "report.txt", "frames.csv"})
        EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;

    r = runBinary(dir, "compare " + shellQuote(a) + " " + shellQuote(b) + " --scene " +
                        shellQuote(scene) + " -o " + shellQuote(out) +
                        " --json -q --fail-above image.relmse=1e-9");
    ASSERT_EQ(r.exitCode, 7) << r.err;
    img = parseJson(r.out)["frames"][0]["image"];
    EXPECT_GT(img["relmse"].get<double>(), 1e-4);
    EXPECT_GT(img["over_threshold"].get<double>(), 0.0);
    EXPECT_GT(img["heatmap_scale"].get<double>(), 0.0);
}

TEST(CompareCli, TwoRealBlenderCachesOverTheirFrames) {
    const std::string root = std::string(VDBP_SHARED_DIR) + "/vdb/";
    if (!fs::exists(root + "blender_fire_a/fluid_data_0020.vdb") ||
        !fs::exists(root + "blender_fire_b/fluid_data_0040.vdb"))
        GTEST_SKIP() << "no Blender caches in " << root << " (fresh clone)";
    TempDir dir;
    const std::string out = dir.file("report");
    // Vorticity 0.0 (a, frames 10-60x10) against 0.3 (b, frames 20 and 40): the frames in common.
    const RunResult r =
        runBinary(dir, "compare " + shellQuote(root + "blender_fire_a/fluid_data_####.vdb") + " " +
                        shellQuote(root + "blender_fire_b/fluid_data_####.vdb") +
                        " --grids density,temperature,velocity -o " + shellQuote(out) +
                        " --fail-above density.rms=0.01 --fail-above density.mass_change=0.5");
    ASSERT_EQ(r.exitCode, 7) << r.err;  // the re-sim differs by more than 0.01 RMS
    EXPECT_NE(r.out.find("frame 20"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("frame 40"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("frames only in A, not compared: 10, 30, 50, 60"), std::string::npos)
        << r.out;
    EXPECT_NE(r.out.find("density.rms > 0.01: EXCEEDED"), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("density.mass_change > 0.5: ok"), std::string::npos) << r.out;

    std::ifstream jf(fs::path(out) / "report.json");
    const nlohmann::json j = nlohmann::json::parse(jf);
    ASSERT_EQ(j["frames"].size(), 2u);
    for (const auto &f : j["frames"]) {
        const auto &den = f["grids"]["density"];
        EXPECT_NEAR(den["a"]["voxel_size"][0].get<double>(), 0.05, 1e-6);
        EXPECT_GT(den["diff"]["rms"].get<double>(), 0.05);
        EXPECT_LT(den["diff"]["rms"].get<double>(), 1.0);
        EXPECT_NEAR(den["diff"]["mass_ratio"].get<double>(), 1.0, 0.2);  // same emitter, same mass
        EXPECT_TRUE(f["grids"]["velocity"]["diff"]["compared"].get<bool>());
        EXPECT_EQ(f["grids"]["velocity"]["a"]["type"], "vec3s");
    }
    std::ifstream csv(fs::path(out) / "frames.csv");
    std::string line;
    int lines = 0;
    while (std::getline(csv, line)) ++lines;
    EXPECT_EQ(lines, 3);  // header + 2 frames
    if (std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0) {
        EXPECT_TRUE(fs::exists(fs::path(out) / "plot_rms.png"));
    }
}
