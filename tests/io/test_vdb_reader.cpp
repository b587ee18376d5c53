// Tests for io/vdb_reader: synthetic files for each error path, then the real caches in
// ../shared/vdb (skipped when that folder is absent, as in a fresh clone).
#include "core/error.h"
#include "io/grid_summary.h"
#include "io/vdb_reader.h"
#include "support/shared_vdb.h"

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/tools/LevelSetSphere.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

namespace fs = std::filesystem;
using namespace vdbp;
using vdbp::test::sharedVdb;

namespace {

class TempDir {
public:
    TempDir() {
        std::string tmpl = (fs::temp_directory_path() / "vdbp_reader_XXXXXX").string();
        if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
        path_ = tmpl;
    }
    ~TempDir() { std::error_code ec; fs::remove_all(path_, ec); }
    std::string file(const std::string &name) const { return (path_ / name).string(); }

private:
    fs::path path_;
};

void writeGrids(const std::string &path, const openvdb::GridPtrVec &grids) {
    initializeOpenVdb();
    openvdb::io::File(path).write(grids);
}

openvdb::FloatGrid::Ptr fogGrid(const std::string &name, float background = 0.0f) {
    auto g = openvdb::FloatGrid::create(background);
    g->setName(name);
    g->setGridClass(openvdb::GRID_FOG_VOLUME);
    g->setTransform(openvdb::math::Transform::createLinearTransform(0.1));
    for (int i = 0; i < 10; ++i) g->tree().setValue(openvdb::Coord(i, 0, 0), 0.1f * float(i));
    return g;
}

/// The message of the vdbp::Error @p f throws; fails the test when it throws none.
std::string inputErrorOf(const std::function<void()> &f) {
    try {
        f();
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), kExitBadInput) << e.what();
        return e.what();
    }
    ADD_FAILURE() << "no error thrown";
    return "";
}

#define EXPECT_CONTAINS(haystack, needle) \
    EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)


}  // namespace

TEST(VdbReader, ReadsAFogGrid) {
    TempDir dir;
    const std::string path = dir.file("fog.vdb");
    writeGrids(path, {fogGrid("density"), fogGrid("temperature")});
    const ScalarGrid g = readScalarGrid(path, "density", "volumes[0].density_grid");
    ASSERT_TRUE(g.grid);
    EXPECT_EQ(g.name, "density");
    EXPECT_EQ(g.file, path);
    EXPECT_EQ(g.invalidValues, 0u);
    EXPECT_EQ(g.grid->activeVoxelCount(), 10u);
    EXPECT_FLOAT_EQ(g.grid->tree().getValue(openvdb::Coord(5, 0, 0)), 0.5f);
    EXPECT_DOUBLE_EQ(g.grid->voxelSize().x(), 0.1);
}

TEST(VdbReader, ReplacesAndCountsInvalidValues) {
    TempDir dir;
    const std::string path = dir.file("bad.vdb");
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const float inf = std::numeric_limits<float>::infinity();
    auto g = fogGrid("density", /*background=*/nan);
    auto &tree = g->tree();
    tree.setValue(openvdb::Coord(1, 0, 0), nan);
    tree.setValue(openvdb::Coord(2, 0, 0), inf);
    tree.setValue(openvdb::Coord(3, 0, 0), -inf);
    tree.setValue(openvdb::Coord(4, 0, 0), -0.5f);
    tree.setValueOff(openvdb::Coord(5, 0, 0), nan);            // inactive: fixed, not counted
    tree.addTile(1, openvdb::Coord(64, 64, 64), nan, true);   // an active 8^3 tile
    tree.addTile(2, openvdb::Coord(1024, 0, 0), -2.0f, true); // an active 128^3 tile
    writeGrids(path, {g});

    const ScalarGrid r = readScalarGrid(path, "density", "volumes[0].density_grid");
    EXPECT_EQ(r.invalidValues, 4u + 512u + 128u * 128u * 128u + 1u /*background*/);
    const auto &t = r.grid->tree();
    EXPECT_EQ(t.background(), 0.0f);
    for (int i : {1, 2, 3, 4, 5}) EXPECT_EQ(t.getValue(openvdb::Coord(i, 0, 0)), 0.0f) << i;
    EXPECT_FLOAT_EQ(t.getValue(openvdb::Coord(6, 0, 0)), 0.6f);
    EXPECT_EQ(t.getValue(openvdb::Coord(66, 66, 66)), 0.0f);
    EXPECT_EQ(t.getValue(openvdb::Coord(1100, 5, 5)), 0.0f);
    EXPECT_EQ(t.getValue(openvdb::Coord(-500, 0, 0)), 0.0f);  // background
    for (auto it = t.cbeginValueAll(); it; ++it) EXPECT_TRUE(std::isfinite(*it) && *it >= 0.0f);
}

TEST(VdbReader, ConvertsDoubleGrids) {
    TempDir dir;
    const std::string path = dir.file("double.vdb");
    auto d = openvdb::DoubleGrid::create(0.0);
    d->setName("density");
    d->setTransform(openvdb::math::Transform::createLinearTransform(0.25));
    d->tree().setValue(openvdb::Coord(1, 2, 3), 0.75);
    d->tree().setValue(openvdb::Coord(4, 5, 6), 1e300);  // overflows float: becomes +Inf, then 0
    writeGrids(path, {d});
    const ScalarGrid r = readScalarGrid(path, "density", "");
    EXPECT_FLOAT_EQ(r.grid->tree().getValue(openvdb::Coord(1, 2, 3)), 0.75f);
    EXPECT_EQ(r.grid->tree().getValue(openvdb::Coord(4, 5, 6)), 0.0f);
    EXPECT_EQ(r.invalidValues, 1u);
    EXPECT_DOUBLE_EQ(r.grid->voxelSize().x(), 0.25);
    EXPECT_EQ(r.grid->getName(), "density");
}

TEST(VdbReader, MissingGridListsTheGrids) {
    TempDir dir;
    const std::string path = dir.file("two.vdb");
    writeGrids(path, {fogGrid("density"), fogGrid("temperature")});
    const std::string msg =
        inputErrorOf([&] { readScalarGrid(path, "dens", "volumes[0].density_grid"); });
    EXPECT_EQ(msg.rfind(path + ": no grid named 'dens' (grids: density, temperature)", 0), 0u)
        << msg;
    EXPECT_CONTAINS(msg, "volumes[0].density_grid");
    EXPECT_EQ(msg.find('\n'), std::string::npos);
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(path, "", ""); }), "no grid named ''");
}

TEST(VdbReader, UnnamedGrid) {
    TempDir dir;
    const std::string path = dir.file("unnamed.vdb");
    writeGrids(path, {fogGrid("")});
    EXPECT_EQ(readScalarGrid(path, "", "").grid->activeVoxelCount(), 10u);
    const auto infos = readGridInfo(path);
    ASSERT_EQ(infos.size(), 1u);
    EXPECT_EQ(infos[0].name, "");
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(path, "density", ""); }), "(grids: '')");
}

TEST(VdbReader, RejectsVectorGridsAndLevelSets) {
    TempDir dir;
    const std::string path = dir.file("mixed.vdb");
    auto vel = openvdb::Vec3SGrid::create();
    vel->setName("velocity");
    vel->tree().setValue(openvdb::Coord(0), openvdb::Vec3s(1, 2, 3));
    auto ls = openvdb::tools::createLevelSetSphere<openvdb::FloatGrid>(1.0f, openvdb::Vec3f(0),
                                                                       0.1f);
    ls->setName("surface");
    writeGrids(path, {vel, ls});
    const std::string v =
        inputErrorOf([&] { readScalarGrid(path, "velocity", "volumes[1].density_grid"); });
    EXPECT_CONTAINS(v, "grid 'velocity' holds vec3s values");
    EXPECT_CONTAINS(v, "volumes[1].density_grid");
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(path, "surface", ""); }), "is a level set");
}

TEST(VdbReader, FileErrors) {
    TempDir dir;
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(dir.file("none.vdb"), "density", ""); }),
                    "none.vdb: no such file");
    const std::string text = dir.file("text.vdb");
    std::ofstream(text) << "this is not a volume\n";
    EXPECT_CONTAINS(inputErrorOf([&] { readGridInfo(text); }), "not an OpenVDB file");
    const std::string empty = dir.file("empty.vdb");
    std::ofstream{empty};
    EXPECT_CONTAINS(inputErrorOf([&] { readGridInfo(empty); }), "empty file");
    EXPECT_CONTAINS(inputErrorOf([&] { readGridInfo(dir.file("")); }), "is a directory");
}

TEST(VdbReader, TruncatedFileIsCorrupt) {
    TempDir dir;
    const std::string path = dir.file("whole.vdb");
    auto big = openvdb::FloatGrid::create(0.0f);
    big->setName("density");
    for (int i = 0; i < 40; ++i)
        for (int j = 0; j < 40; ++j)
            for (int k = 0; k < 40; ++k)
                big->tree().setValue(openvdb::Coord(i, j, k),
                                     float((i * 7 + j * 3 + k) % 11) / 11.f);
    writeGrids(path, {fogGrid("flame"), big});
    const auto size = fs::file_size(path);
    // Cut inside the header, inside the descriptors, and inside the last grid's voxels.
    for (uintmax_t cut : {uintmax_t(6), uintmax_t(40), uintmax_t(100), size / 2, size - 8}) {
        const std::string cutPath = dir.file("cut" + std::to_string(cut) + ".vdb");
        fs::copy_file(path, cutPath);
        fs::resize_file(cutPath, cut);
        const std::string msg = inputErrorOf([&] { readScalarGrid(cutPath, "density", ""); });
        EXPECT_CONTAINS(msg, "truncated") << " cut at " << cut;
        EXPECT_EQ(msg.rfind(cutPath + ": ", 0), 0u) << msg;
    }
}

TEST(VdbReader, InfoHandlesEmptyGrids) {
    TempDir dir;
    const std::string path = dir.file("empty_grid.vdb");
    auto empty = openvdb::FloatGrid::create(0.0f);
    empty->setName("flame");
    writeGrids(path, {empty, fogGrid("density")});
    const auto infos = readGridInfo(path);
    ASSERT_EQ(infos.size(), 2u);
    const GridInfo &e = infos[0].name == "flame" ? infos[0] : infos[1];
    const GridInfo &d = infos[0].name == "flame" ? infos[1] : infos[0];
    EXPECT_TRUE(e.empty());
    EXPECT_EQ(e.valueMin, "-");
    EXPECT_FALSE(d.empty());
    EXPECT_EQ(d.type, "float");
    EXPECT_EQ(d.gridClass, "fog volume");
    EXPECT_EQ(d.activeVoxels, 10u);
    EXPECT_EQ(d.valueMin, "0");
    EXPECT_EQ(d.valueMax, "0.9");
    EXPECT_EQ(d.activeIndexBBox, openvdb::CoordBBox(openvdb::Coord(0), openvdb::Coord(9, 0, 0)));
    EXPECT_NEAR(d.worldMin.x(), -0.05, 1e-12);
    EXPECT_NEAR(d.worldMax.x(), 0.95, 1e-12);
    std::ostringstream os;
    printVdbInfo(path, os);
    EXPECT_CONTAINS(os.str(), "2 grids");
    EXPECT_CONTAINS(os.str(), "empty");
    EXPECT_CONTAINS(os.str(), "0 .. 0.9");
}

// ---------------------------------------------------------------------------------------------
// The real caches
// ---------------------------------------------------------------------------------------------

TEST(VdbReaderShared, BlenderFireCache) {
    REQUIRE_SHARED();
    const std::string path = sharedVdb("blender_fire_a/fluid_data_0030.vdb");
    const auto infos = readGridInfo(path);
    ASSERT_EQ(infos.size(), 5u);
    for (const GridInfo &g : infos) {
        EXPECT_NEAR(g.voxelSize.x(), 0.05, 1e-7) << g.name;  // stored as float
        EXPECT_EQ(g.type, g.name == "velocity" ? "vec3s" : "float") << g.name;
    }
    for (const char *name : {"density", "temperature", "flame"}) {
        const ScalarGrid g = readScalarGrid(path, name, "volumes[0].density_grid");
        EXPECT_GT(g.grid->activeVoxelCount(), 0u) << name;
        EXPECT_EQ(g.invalidValues, 0u) << name;
    }
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(path, "dens", ""); }),
                    "(grids: density, flame, shadow, temperature, velocity)");
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(path, "velocity", ""); }), "vec3s");
}

TEST(VdbReaderShared, HalfFloatFileFromNewerOpenVdb) {
    REQUIRE_SHARED();
    const std::string path = sharedVdb("misc/blender_halffloat_early_a.vdb");
    const auto infos = readGridInfo(path);
    ASSERT_FALSE(infos.empty());
    int empty = 0;
    for (const GridInfo &g : infos) {
        EXPECT_TRUE(g.savedAsHalf) << g.name;
        if (g.empty()) {
            ++empty;
            EXPECT_EQ(g.valueMin, "-");
        }
    }
    EXPECT_GE(empty, 1);
    const ScalarGrid d = readScalarGrid(path, "density", "");
    EXPECT_GT(d.grid->activeVoxelCount(), 0u);
    const ScalarGrid flame = readScalarGrid(path, "flame", "");  // an empty grid is fine
    EXPECT_EQ(flame.grid->activeVoxelCount(), 0u);
    std::ostringstream os;
    printVdbInfo(path, os);
    EXPECT_CONTAINS(os.str(), "float (half)");
}

TEST(VdbReaderShared, HoudiniVectorGridAndLevelSets) {
    REQUIRE_SHARED();
    EXPECT_CONTAINS(inputErrorOf([] {
                        readScalarGrid(sharedVdb("misc/houdini_vel_vec3.vdb"), "vel", "");
                    }),
                    "holds vec3s values");
    EXPECT_CONTAINS(inputErrorOf([] {
                        readScalarGrid(sharedVdb("misc/levelset_sphere.vdb"), "", "");
                    }),
                    "is a level set");
    const std::string unnamed = sharedVdb("misc/levelset_unnamed.vdb");
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(unnamed, "", ""); }), "is a level set");
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(unnamed, "density", ""); }), "(grids: '')");
    const auto infos = readGridInfo(unnamed);
    ASSERT_EQ(infos.size(), 1u);
    EXPECT_EQ(infos[0].gridClass, "level set");
}

TEST(VdbReaderShared, EveryFilePrintsInfo) {
    REQUIRE_SHARED();
    for (const auto &entry : fs::recursive_directory_iterator(sharedVdb(""))) {
        if (entry.path().extension() != ".vdb") continue;
        std::ostringstream os;
        EXPECT_NO_THROW(printVdbInfo(entry.path().string(), os)) << entry.path();
        EXPECT_CONTAINS(os.str(), "grid");
    }
}

TEST(VdbReaderShared, TruncatedRealCache) {
    REQUIRE_SHARED();
    TempDir dir;
    const std::string cut = dir.file("cut.vdb");
    fs::copy_file(sharedVdb("blender_fire_a/fluid_data_0030.vdb"), cut);
    fs::resize_file(cut, fs::file_size(cut) - 20000);  // inside the last grid's voxels
    EXPECT_CONTAINS(inputErrorOf([&] { readScalarGrid(cut, "density", ""); }), "truncated");
}
