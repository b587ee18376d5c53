// End-to-end tests of the vdb_photon binary (VDBP_BINARY): version, info on a real cache,
// the documented exit codes for bad input (3) and bad usage (2) with no output left behind,
// level sets (refused, or rendered with --levelset-as-fog), the quick look of an empty grid,
// --max-memory parsing and reads over it (exit 6, a corrupt file still 3), and images that do
// not depend on the thread count.
#include "core/log.h"
#include "core/memory.h"
#include "io/read_sandbox.h"
#include "support/run_binary.h"
#include "support/test_scenes.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>

namespace fs = std::filesystem;
using namespace vdbp;
using namespace vdbp::test;

namespace {

/// Runs the binary with `args` (already quoted as needed).
RunResult run(const TempDir &dir, const std::string &args) { return runBinary(dir, args); }
std::string quote(const std::string &s) { return shellQuote(s); }
std::vector<std::string> entries(const TempDir &dir) { return dirEntries(dir.path()); }

int lineCount(const std::string &s) {
    int n = 0;
    for (char c : s) n += c == '\n';
    return n + (!s.empty() && s.back() != '\n');
}

/// A small scene file with a heterogeneous cube, a directional light and an environment.
std::string writeScene(const TempDir &dir, const std::string &vdbPath) {
    const std::string path = dir.file("scene.json");
    std::ofstream(path) << R"({
  "camera": {"position": [0.4, 0.3, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [20, 12]},
  "volumes": [{"file": ")" << vdbPath << R"(", "sigma_a": 0.5, "sigma_s": 4, "phase_g": 0.3}],
  "lights": [{"type": "directional", "direction": [-1, -1, -0.5], "irradiance": 2},
             {"type": "environment", "radiance": 0.1}],
  "render": {"photons": 9130, "spp": 2, "gather_k": 16}
})";
    return path;
}

void writeCube(const std::string &path) {
    writeVdb(path, {makeCubeGrid("density", 16, 1.0 / 16, [](int i, int j, int k) {
                 return float(0.3 + 0.7 * ((i * 3 + j * 5 + k * 7) % 11) / 10.0);
             })});
}

/// The R, G, B, A planes of an EXR file, as raw floats.
std::vector<float> readRgba(const std::string &path, int &w, int &h) {
    Imf::InputFile in(path.c_str());
    const Imath::Box2i dw = in.header().dataWindow();
    w = dw.max.x - dw.min.x + 1;
    h = dw.max.y - dw.min.y + 1;
    std::vector<float> px(size_t(w) * h * 4, -1.0f);
    Imf::FrameBuffer fb;
    const char *names[] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c)
        fb.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char *>(px.data() + c),
                                       4 * sizeof(float), 4 * sizeof(float) * size_t(w)));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return px;
}

}  // namespace

TEST(Cli, VersionNamesOpenVdb) {
    TempDir dir;
    const RunResult r = run(dir, "--version");
    EXPECT_EQ(r.exitCode, 0) << r.err;
    EXPECT_CONTAINS(r.out, "vdb_photon");
    EXPECT_CONTAINS(r.out, "OpenVDB");
}

TEST(Cli, InfoListsTheGridsOfARealCache) {
    const std::string file = std::string(VDBP_SHARED_DIR) + "/vdb/blender_fire_a/fluid_data_0040.vdb";
    if (!fs::exists(file)) GTEST_SKIP() << "no " << file << " (fresh clone)";
    TempDir dir;
    const RunResult r = run(dir, "info " + quote(file));
    ASSERT_EQ(r.exitCode, 0) << r.err;
    for (const char *grid : {"density", "temperature", "flame", "velocity"}) EXPECT_CONTAINS(r.out, grid);
}

TEST(Cli, RenderMissingSceneFileIsBadInput) {
    TempDir dir;
    const std::string scene = dir.file("no_such_scene.json"), out = dir.file("out.exr");
    const RunResult r = run(dir, "render " + quote(scene) + " -o " + quote(out) + " -q");
    EXPECT_EQ(r.exitCode, 3) << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << r.err;
    EXPECT_CONTAINS(r.err, scene);
    EXPECT_FALSE(fs::exists(out));
    EXPECT_TRUE(entries(dir).empty()) << "nothing written, not even a temporary";
}

TEST(Cli, RenderMissingVdbIsBadInput) {
    TempDir dir;
    const std::string vdb = dir.file("missing.vdb"), out = dir.file("out.exr");
    const std::string scene = writeScene(dir, vdb);
    for (const std::string &input : {scene, vdb}) {  // a scene naming it, and the bare .vdb
        const RunResult r = run(dir, "render " + quote(input) + " -o " + quote(out) + " -q");
        EXPECT_EQ(r.exitCode, 3) << r.err;
        EXPECT_EQ(lineCount(r.err), 1) << r.err;
        EXPECT_CONTAINS(r.err, "missing.vdb");
        EXPECT_CONTAINS(r.err, "no such file");
        // A single render has no frames to speak of.
        EXPECT_EQ(r.err.find("frame"), std::string::npos) << r.err;
        EXPECT_FALSE(fs::exists(out));
    }
    EXPECT_EQ(entries(dir), std::vector<std::string>{"scene.json"});
}

// Every kind of bad scene input through the binary: exit 3, one line on stderr naming the file
// and the key or grid, and nothing written (the library tests check each message in full:
// tests/scene/test_scene_loader.cpp, tests/io/test_vdb_reader.cpp).
TEST(Cli, BadSceneInputIsOneLineExit3AndWritesNothing) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    auto velocity = openvdb::Vec3SGrid::create();
    velocity->setName("velocity");
    velocity->tree().setValue(openvdb::Coord(0), openvdb::Vec3s(1, 2, 3));
    writeVdb(vdb, {makeCubeGrid("density", 8, 1.0 / 8, 1.0f), velocity});
    const std::string camera = R"("camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [8, 6]})";
    const std::string light = R"("lights": [{"type": "directional", "direction": [0, -1, 0], "irradiance": 1}])";
    auto volume = [&](const std::string &extra) {
        return R"("volumes": [{"file": ")" + vdb + R"(", "sigma_s": 2)" + extra + "}]";
    };
    struct Case { const char *name; std::string json; std::string says; };
    const Case cases[] = {
        {"malformed JSON", "{" + camera + ",\n  " + light + ",,\n}", ":2:"},
        {"unknown key", "{" + camera + ", " + light + ", " + volume("") + R"(, "render": {"sppp": 2}})",
         "render.sppp: unknown key"},
        {"wrong type", "{" + camera + ", " + light + ", " + volume("") + R"(, "render": {"spp": "many"}})",
         "render.spp: expected an integer"},
        {"negative density_scale", "{" + camera + ", " + light + ", " + volume(R"(, "density_scale": -1)") + "}",
         "volumes[0].density_scale: must be >= 0"},
        {"|g| = 1", "{" + camera + ", " + light + ", " + volume(R"(, "phase_g": 1.0)") + "}",
         "volumes[0].phase_g: must be in (-1, 1)"},
        {"zero resolution",
         R"({"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "resolution": [0, 6]}, )" + light + ", " +
             volume("") + "}",
         "camera.resolution[0]: must be in [1, 65536]"},
        {"missing grid", "{" + camera + ", " + light + ", " + volume(R"(, "density_grid": "smoke")") + "}",
         "density"},
        {"vec3 grid as density", "{" + camera + ", " + light + ", " + volume(R"(, "density_grid": "velocity")") + "}",
         "holds vec3s values"},
    };
    const std::string scene = dir.file("scene.json"), out = dir.file("out.exr");
    for (const Case &c : cases) {
        SCOPED_TRACE(c.name);
        std::ofstream(scene) << c.json;
        const RunResult r = run(dir, "render " + quote(scene) + " -o " + quote(out) + " -q");
        EXPECT_EQ(r.exitCode, 3) << r.err;
        EXPECT_EQ(lineCount(r.err), 1) << r.err;
        EXPECT_CONTAINS(r.err, c.says);
        EXPECT_FALSE(fs::exists(out));
        EXPECT_EQ(entries(dir), (std::vector<std::string>{"cube.vdb", "scene.json"}));
    }
}

TEST(Cli, BadOptionIsUsageError) {
    TempDir dir;
    const std::string out = dir.file("out.exr");
    for (const std::string &args : {std::string("render x.json -o ") + quote(out) + " --no-such-option",
                                    std::string("--no-such-option"), std::string("render x.json"),
                                    std::string("render x.json -o ") + quote(out) + " --spp many",
                                    std::string("frobnicate")}) {
        const RunResult r = run(dir, args);
        EXPECT_EQ(r.exitCode, 2) << args << "\n" << r.err;
        EXPECT_FALSE(r.err.empty()) << args;
    }
    EXPECT_TRUE(entries(dir).empty());
}

TEST(Cli, RenderIsIndependentOfTheThreadCount) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeCube(vdb);
    const std::string scene = writeScene(dir, vdb);
    for (const char *integrator : {"photon", "path", "single"}) {
        std::vector<float> images[2];
        int w = 0, h = 0;
        for (int threads : {1, 2}) {
            const std::string out = dir.file(std::string(integrator) + std::to_string(threads) + ".exr");
            const RunResult r = run(dir, "render " + quote(scene) + " -o " + quote(out) + " -q --integrator " +
                                             integrator + " --threads " + std::to_string(threads));
            ASSERT_EQ(r.exitCode, 0) << r.err;
            ASSERT_TRUE(fs::exists(out));
            images[threads - 1] = readRgba(out, w, h);
            EXPECT_EQ(w, 20);
            EXPECT_EQ(h, 12);
        }
        ASSERT_EQ(images[0].size(), images[1].size());
        EXPECT_EQ(std::memcmp(images[0].data(), images[1].data(), images[0].size() * sizeof(float)), 0)
            << integrator << ": pixels differ between --threads 1 and --threads 2";
        // And the image is not trivially empty.
        double sum = 0;
        for (size_t i = 0; i < images[0].size(); i += 4) sum += images[0][i];
        EXPECT_GT(sum, 0.0) << integrator;
    }
}

TEST(Cli, UnwritableOutputIsOutputError) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeCube(vdb);
    const std::string scene = writeScene(dir, vdb);
    const std::string out = dir.file("no_such_dir/out.exr");
    const RunResult r = run(dir, "render " + quote(scene) + " -o " + quote(out) + " -q");
    EXPECT_EQ(r.exitCode, 5) << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << r.err;
    EXPECT_CONTAINS(r.err, out);
}

TEST(Cli, LevelSetNeedsLevelSetAsFog) {
    const std::string file = std::string(VDBP_SHARED_DIR) + "/vdb/misc/levelset_sphere.vdb";
    if (!fs::exists(file)) GTEST_SKIP() << "no " << file << " (fresh clone)";
    TempDir dir;
    const std::string out = dir.file("out.exr");
    // A scene naming the level set, and the quick look of the bare file.
    const std::string scene = dir.file("scene.json");
    std::ofstream(scene) << R"({
  "camera": {"position": [0, 0.4, 2], "look_at": [-0.04, 0.4, 0.01], "fov": 20, "resolution": [12, 10]},
  "volumes": [{"file": ")" << file << R"(", "density_grid": "[0]", "sigma_a": 0.5, "sigma_s": 20}],
  "lights": [{"type": "directional", "direction": [-1, -1, -0.5], "irradiance": 2}],
  "render": {"photons": 4120, "spp": 1}
})";
    for (const std::string &input : {scene, file}) {
        const RunResult r = run(dir, "render " + quote(input) + " -o " + quote(out) + " -q");
        EXPECT_EQ(r.exitCode, 3) << r.err;
        EXPECT_EQ(lineCount(r.err), 1) << r.err;
        EXPECT_CONTAINS(r.err, file);
        EXPECT_CONTAINS(r.err, "is a level set");
        EXPECT_CONTAINS(r.err, "--levelset-as-fog");
        EXPECT_FALSE(fs::exists(out));
        EXPECT_EQ(entries(dir), std::vector<std::string>{"scene.json"});
    }
    for (const std::string &input : {scene, file}) {
        const RunResult r = run(dir, "render " + quote(input) + " -o " + quote(out) +
                                         " -q --levelset-as-fog --resolution 12 10 --spp 1 --photons 4120");
        ASSERT_EQ(r.exitCode, 0) << r.err;
        int w = 0, h = 0;
        const std::vector<float> px = readRgba(out, w, h);
        EXPECT_EQ(w, 12);
        double alpha = 0;
        for (size_t i = 3; i < px.size(); i += 4) alpha += px[i];
        EXPECT_GT(alpha, 1.0) << input << ": the sphere covers some pixels";
        fs::remove(out);
    }
}

TEST(Cli, QuickLookOfAnEmptyGridRendersTheSky) {
    TempDir dir;
    const std::string vdb = dir.file("empty.vdb"), out = dir.file("out.exr");
    auto empty = openvdb::FloatGrid::create(0.0f);
    empty->setName("density");
    writeVdb(vdb, {empty});
    const RunResult r = run(dir, "render " + quote(vdb) + " -o " + quote(out) +
                                     " --resolution 8 6 --spp 1 --photons 100");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    EXPECT_CONTAINS(r.err, "has no active voxels; the quick look frames a unit cube at the origin");
    EXPECT_TRUE(fs::exists(out));
}

// The first hour's rough edges: an option's value in either case, a refused output that says
// what to do, and the summary's durations at three significant figures with their unit.
TEST(Cli, UpAxisInEitherCase) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeCube(vdb);
    for (const char *up : {"Z", "z", "Y"}) {
        const std::string out = dir.file(std::string("up_") + up + ".exr");
        const RunResult r = run(dir, "render " + quote(vdb) + " -o " + quote(out) + " --up " + up +
                                         " --resolution 8 6 --spp 1 --photons 100");
        EXPECT_EQ(r.exitCode, 0) << up << ": " << r.err;
        EXPECT_TRUE(fs::exists(out)) << up;
    }
    const RunResult bad = run(dir, "render " + quote(vdb) + " -o " + quote(dir.file("x.exr")) + " --up x");
    EXPECT_EQ(bad.exitCode, 2);
    EXPECT_CONTAINS(bad.err, "--up must be 'y' or 'z' (either case), not 'x'");
}

TEST(Cli, PngOutputIsRefusedSayingToUsePreview) {
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb");
    writeCube(vdb);
    const RunResult r = run(dir, "render " + quote(vdb) + " -o " + quote(dir.file("out.png")));
    EXPECT_EQ(r.exitCode, 2);
    EXPECT_EQ(lineCount(r.err), 1) << r.err;
    EXPECT_CONTAINS(r.err, "--preview " + dir.file("out.png"));
    EXPECT_FALSE(fs::exists(dir.file("out.png")));
}

TEST(Cli, SummaryDurationsHaveThreeFiguresAndAUnit) {
    EXPECT_EQ(formatSeconds(0.0217012), "21.7 ms");
    EXPECT_EQ(formatSeconds(0.029), "29.0 ms");
    EXPECT_EQ(formatSeconds(0.6234), "623 ms");
    EXPECT_EQ(formatSeconds(0.99971), "1.00 s");
    EXPECT_EQ(formatSeconds(12.345), "12.3 s");
    EXPECT_EQ(formatSeconds(1234.6), "1235 s");
    EXPECT_EQ(formatSeconds(0.0000812), "0.0812 ms");
    EXPECT_EQ(formatSeconds(0.0), "0 s");
    // Through the binary: every duration of the summary is a number of at most three
    // significant figures followed by " ms" or " s".
    TempDir dir;
    const std::string vdb = dir.file("cube.vdb"), out = dir.file("out.exr");
    writeCube(vdb);
    const RunResult r = run(dir, "render " + quote(vdb) + " -o " + quote(out) + " --resolution 8 6 --spp 1 --photons 1000");
    ASSERT_EQ(r.exitCode, 0) << r.err;
    const std::regex duration(R"((load|pass 1|kd-tree|pass 2|total)\s+([0-9.]+) (ms|s)\b)");
    int found = 0;
    for (std::sregex_iterator it(r.err.begin(), r.err.end(), duration), end; it != end; ++it) {
        ++found;
        std::string digits = (*it)[2].str();
        digits.erase(std::remove(digits.begin(), digits.end(), '.'), digits.end());
        digits.erase(0, digits.find_first_not_of('0'));
        EXPECT_LE(digits.size(), 3u) << (*it)[0].str();
    }
    EXPECT_GE(found, 5) << r.err;
}

TEST(Cli, BadMaxMemoryIsUsageError) {
    TempDir dir;
    const std::string out = dir.file("out.exr");
    for (const char *size : {"8X", "-1G", "0", "G", "1e9", "32M"}) {
        const RunResult r = run(dir, std::string("render x.json -o ") + quote(out) + " --max-memory " + size);
        EXPECT_EQ(r.exitCode, 2) << size << "\n" << r.err;
        EXPECT_CONTAINS(r.err, "--max-memory");
        EXPECT_EQ(lineCount(r.err), 1) << r.err;
    }
    EXPECT_TRUE(entries(dir).empty());
}

// The VDB read sandbox under --max-memory: a sound file whose grid needs more than the budget
// is out of memory (exit 6, one line naming the file and the budget), while a corrupt file read
// under the same budget stays bad input (exit 3); neither leaves output behind.
TEST(Cli, ReadOverTheMemoryBudgetIsOutOfMemoryAndACorruptFileBadInput) {
    TempDir dir;
    const std::string out = dir.file("out.exr");
    // 64x32x64 dense leaves (512x256x512 voxels): ~290 MB in memory, a few MB on disk.
    const std::string big = dir.file("big.vdb");
    {
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setName("density");
        grid->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 512));
        for (int i = 0; i < 64; ++i)
            for (int j = 0; j < 32; ++j)
                for (int k = 0; k < 64; ++k)
                    grid->tree().touchLeaf(openvdb::Coord(8 * i, 8 * j, 8 * k))->fill(0.5f, true);
        writeVdb(big, {grid});
    }
    // The cube with its grid type replaced by garbage: OpenVDB throws in the child.
    const std::string corrupt = dir.file("corrupt.vdb");
    writeCube(corrupt);
    std::string bytes = slurp(corrupt);
    const size_t type = bytes.find("Tree_float_5_4_3");
    ASSERT_NE(type, std::string::npos);
    bytes.replace(type, 16, "Tree_gar\x01age_5_4");
    std::ofstream(corrupt, std::ios::binary) << bytes;

    const std::string budget = " -q --resolution 8 6 --spp 1 --photons 100 --max-memory 128M";
    RunResult r = run(dir, "render " + quote(big) + " -o " + quote(out) + budget);
    EXPECT_EQ(r.exitCode, 6) << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << r.err;
    EXPECT_CONTAINS(r.err, big + ": ");
    EXPECT_CONTAINS(r.err, "out of memory: reading needs more than 128.0 MiB, the --max-memory budget");
    r = run(dir, "render " + quote(corrupt) + " -o " + quote(out) + budget);
    EXPECT_EQ(r.exitCode, 3) << r.err;
    EXPECT_EQ(lineCount(r.err), 1) << r.err;
    EXPECT_CONTAINS(r.err, corrupt + ": ");
    EXPECT_EQ(entries(dir), (std::vector<std::string>{"big.vdb", "corrupt.vdb"}));
}

// An allocation the system refuses although the budget checks passed (here an address-space
// ulimit of 400 MB, far below the machine's memory that the budget defaults to; the photon pass of
// 300M photons outgrows it after a few seconds): exit 6 and one line that says which step ran,
// not a bare "out of memory"; no output. Not under ASan, whose shadow memory needs terabytes of
// address space.
TEST(Cli, AllocationRefusedBySystemIsOutOfMemoryNamingTheStep) {
    if (builtWithAddressSanitizer()) GTEST_SKIP() << "ASan reserves terabytes of address space";
    TempDir dir;
    const std::string out = dir.file("out.exr"), err = dir.file("err.txt");
    const std::string cmd = "ulimit -v 400000 && exec " + quote(VDBP_BINARY) + " render " +
                            quote(std::string(VDBP_SOURCE_DIR) + "/vdb_samples/cloud.json") + " -o " +
                            quote(out) + " --photons 300000000 --resolution 16 12 --threads 2 -q 2>" + quote(err);
    const int status = std::system(("sh -c " + quote(cmd)).c_str());
    ASSERT_TRUE(WIFEXITED(status));
    const std::string text = slurp(err);
    EXPECT_EQ(WEXITSTATUS(status), 6) << text;
    EXPECT_EQ(lineCount(text), 1) << text;
    EXPECT_CONTAINS(text, "vdb_photon: error: out of memory during ");
    EXPECT_CONTAINS(text, ": the system refused an allocation (resident ");
    EXPECT_EQ(entries(dir), std::vector<std::string>{"err.txt"});
}

TEST(Cli, ParseByteSize) {
    EXPECT_EQ(parseByteSize("8G"), uint64_t(8) << 30);
    EXPECT_EQ(parseByteSize("512M"), uint64_t(512) << 20);
    EXPECT_EQ(parseByteSize("512mib"), uint64_t(512) << 20);
    EXPECT_EQ(parseByteSize("1.5g"), uint64_t(3) << 29);
    EXPECT_EQ(parseByteSize("2TB"), uint64_t(2) << 40);
    EXPECT_EQ(parseByteSize("1000000"), uint64_t(1000000));
    EXPECT_EQ(parseByteSize("64k"), uint64_t(64) << 10);
    for (const char *bad : {"", "G", "8X", "-1G", "0", "1e9", "8 G", "1..5G", "99999999999T"})
        EXPECT_FALSE(parseByteSize(bad)) << bad;
}
