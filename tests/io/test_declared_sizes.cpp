// Files that declare far more than they hold, through the CLI: each must be refused with one
// clear line and exit 3 within 2 s, the reader process (when one runs) under 512 MB resident,
// whatever the declared size (docs/robustness.md, "The read sandbox"). A sound file is written,
// then one count or length in it is raised to billions:
//   - the transform's map-type name, which OpenVDB allocates (and fills with spaces) at its
//     declared length before reading it: 3.75 GiB;
//   - the root node's child count, which OpenVDB loops over, allocating an internal node each.
// Without the layout check's reading of the map type, and with a 4 GiB memory floor for the
// reader process, the first costs 4–6 s and ~4 GB there.
#include "io/read_sandbox.h"
#include "support/run_binary.h"
#include "support/shared_vdb.h"
#include "support/vdb_damage.h"

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <regex>

using namespace vdbp;
using namespace vdbp::test;

namespace {

std::vector<char> readAll(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

uint32_t u32At(const std::vector<char> &b, size_t at) {
    uint32_t v;
    std::memcpy(&v, b.data() + at, 4);
    return v;
}

void setU32(std::vector<char> &b, size_t at, uint32_t v) { std::memcpy(b.data() + at, &v, 4); }

/// Where the map type's length field is, and the bytes of the map's numbers after the name
/// (OpenVDB 10's math/Maps.h: a scale map writes five Vec3d, a scale-translate map a sixth).
struct MapField {
    size_t lengthAt = 0, dataBytes = 0;
};

MapField findMapType(const std::vector<char> &b) {
    const std::pair<const char *, size_t> maps[] = {{"UniformScaleTranslateMap", 6 * 24},
                                                    {"UniformScaleMap", 5 * 24}};
    for (const auto &[name, data] : maps) {
        const size_t n = std::strlen(name);
        for (size_t i = 0; i + 4 + n <= b.size(); ++i)
            if (u32At(b, i) == n && std::memcmp(b.data() + i + 4, name, n) == 0) return {i, data};
    }
    return {};
}

struct Refusal {
    RunResult run;
    double seconds = 0;
    std::string peak;  ///< the reader process's peak from -v, "" when none ran
    double peakMiB = 0;
};

/// The reader process's peak from the `-v` output into @p r.
void readPeak(Refusal &r) {
    std::smatch m;
    static const std::regex peak(R"(peak ([0-9.]+) (bytes|KiB|MiB|GiB) of a)");
    if (!std::regex_search(r.run.err, m, peak)) return;
    r.peak = m[0];
    const double v = std::stod(m[1]);
    r.peakMiB = m[2] == "GiB" ? v * 1024 : m[2] == "MiB" ? v : m[2] == "KiB" ? v / 1024 : v / 1048576;
}

Refusal timed(const TempDir &dir, const std::string &args) {
    Refusal r;
    const auto start = std::chrono::steady_clock::now();
    r.run = runBinary(dir, args);
    r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    readPeak(r);
    return r;
}

Refusal renderOf(const TempDir &dir, const std::string &vdb) {
    const std::string scene = dir.file("scene.json");
    std::ofstream(scene) << R"({"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "resolution": [8, 8]},
 "volumes": [{"file": ")" << vdb << R"(", "sigma_s": 2}],
 "lights": [{"type": "directional", "direction": [0, -1, 0], "irradiance": 1}],
 "render": {"integrator": "single", "spp": 1}})";
    return timed(dir, "render " + q(scene) + " -o " + q(dir.file("out.exr")) + " -v");
}

/// The last line of stderr.
std::string lastLine(const std::string &s) {
    std::string t = s;
    while (!t.empty() && t.back() == '\n') t.pop_back();
    const size_t nl = t.rfind('\n');
    return nl == std::string::npos ? t : t.substr(nl + 1);
}

}  // namespace

TEST(DeclaredSizes, FilesThatDeclareBillionsAreRefusedQuicklyAndSmall) {
    TempDir dir;
    const std::string sound = dir.file("sound.vdb");
    writeVdb(sound, {makeCubeGrid("density", 16, 1.0 / 16, [](int i, int j, int k) {
                 return float(0.2 + 0.05 * ((i + 2 * j + 3 * k) % 13));
             })});
    const std::vector<char> bytes = readAll(sound);
    const MapField map = findMapType(bytes);
    ASSERT_GT(map.lengthAt, 0u) << "no scale map type name in " << sound;
    // After the name and the map's numbers: the tree's buffer count (1), the root's background
    // (float), its tile count and its child count.
    const size_t treeAt = map.lengthAt + 4 + u32At(bytes, map.lengthAt) + map.dataBytes;
    ASSERT_LT(treeAt + 16, bytes.size());
    ASSERT_EQ(u32At(bytes, treeAt), 1u) << "the layout assumed here does not match this OpenVDB";
    const size_t childCountAt = treeAt + 12;
    ASSERT_GE(u32At(bytes, childCountAt), 1u);
    ASSERT_LE(u32At(bytes, childCountAt), 8u);

    // The sound file renders (the layout above is the one OpenVDB reads).
    {
        const Refusal ok = renderOf(dir, sound);
        ASSERT_EQ(ok.run.exitCode, 0) << ok.run.err;
    }

    struct Case {
        const char *what;
        size_t at;
        uint32_t value;
    };
    for (const Case &c : {Case{"a 3.75 GiB map type name", map.lengthAt, 0xF0000000u},
                          Case{"4 billion root children", childCountAt, 0xFFFFFFF0u}}) {
        std::vector<char> damaged = bytes;
        setU32(damaged, c.at, c.value);
        const std::string path = dir.file("declares.vdb");
        std::ofstream(path, std::ios::binary).write(damaged.data(), std::streamsize(damaged.size()));
        std::remove(dir.file("out.exr").c_str());

        const Refusal r = renderOf(dir, path);
        EXPECT_EQ(r.run.exitCode, 3) << c.what << ": " << r.run.err;
        const std::string line = lastLine(r.run.err);
        EXPECT_CONTAINS(line, path);
        EXPECT_LT(line.size(), 400u) << line;
        EXPECT_FALSE(std::ifstream(dir.file("out.exr")).good()) << c.what << ": an output was written";
        // Generous for a refusal that takes milliseconds here; without the map-type check the
        // first takes 4–6 s. (Under ASan neither the time nor the memory is the product's.)
        if (!builtWithAddressSanitizer()) {
            EXPECT_LT(r.seconds, 2.0) << c.what << ": " << line;
            if (!r.peak.empty()) {
                EXPECT_LT(r.peakMiB, 512.0) << c.what << ": " << r.peak;
            }
        }
        std::cout << "[          ] " << c.what << ": " << r.seconds << " s, "
                  << (r.peak.empty() ? std::string("no reader process") : r.peak) << "; " << line
                  << "\n";
    }
}

// A real one, found by the bad-VDB corpus: eight changed bytes of the Blender half-float cache
// (flip case 65 of misc/blender_halffloat_early_a.vdb, 75 KB) make OpenVDB allocate without
// bound in `info` (all grids read): 8–17 GB and 20–60 s without the sandbox, and 4–6 s at the
// reader's old 4 GiB floor. The limit a file this small gets now stops it at once.
TEST(DeclaredSizes, AFuzzFoundHalfFloatFlipIsRefusedQuicklyAndSmall) {
    REQUIRE_SHARED();
    const std::vector<char> damaged =
        flipCase(readAll(sharedVdb("misc/blender_halffloat_early_a.vdb")), 65);
    ASSERT_EQ(damaged.size(), 75284u);
    TempDir dir;
    const std::string path = dir.file("halffloat_flip65.vdb");
    std::ofstream(path, std::ios::binary).write(damaged.data(), std::streamsize(damaged.size()));
    for (int attempt = 0; attempt < 3; ++attempt) {  // OpenVDB's allocation varies run to run
        const Refusal r = timed(dir, "info -v " + q(path));
        EXPECT_EQ(r.run.exitCode, 3) << r.run.err;
        EXPECT_CONTAINS(lastLine(r.run.err), path);
        EXPECT_FALSE(r.peak.empty()) << "no reader process in: " << r.run.err;
        if (!builtWithAddressSanitizer()) {
            EXPECT_LT(r.seconds, 2.0) << r.run.err;
            EXPECT_LT(r.peakMiB, 512.0) << r.peak;
        }
        if (attempt == 0)
            std::cout << "[          ] " << r.seconds << " s, " << r.peak << "; " << lastLine(r.run.err) << "\n";
    }
}

// The other side of the bound: a sound cache of more than 100 MB (27 million voxels of
// incompressible values, stored uncompressed) still reads through the reader process under the
// automatic limit (32 × its size), and its grid is summarised.
TEST(DeclaredSizes, ALargeSoundCacheStillReads) {
    TempDir dir;
    const std::string path = dir.file("large.vdb");
    {
        openvdb::initialize();
        auto grid = openvdb::FloatGrid::create(0.0f);
        grid->setName("density");
        grid->setGridClass(openvdb::GRID_FOG_VOLUME);
        using Leaf = openvdb::FloatTree::LeafNodeType;
        constexpr int kLeaves = 38;  // 304³ voxels
        uint32_t h = 12345;
        for (int x = 0; x < kLeaves; ++x)
            for (int y = 0; y < kLeaves; ++y)
                for (int z = 0; z < kLeaves; ++z) {
                    Leaf *leaf = grid->tree().touchLeaf(openvdb::Coord(x, y, z) << int(Leaf::LOG2DIM));
                    float *v = leaf->buffer().data();
                    for (openvdb::Index i = 0; i < Leaf::SIZE; ++i) {
                        h = h * 1664525u + 1013904223u;
                        v[i] = 0.05f + float(h >> 8) * (0.9f / 16777216.0f);
                    }
                    leaf->setValuesOn();
                }
        openvdb::io::File file(path);
        file.setCompression(openvdb::io::COMPRESS_NONE);
        file.write({grid});
    }
    const auto bytes = std::filesystem::file_size(path);
    ASSERT_GT(bytes, uint64_t(100) << 20);
    const Refusal r = timed(dir, "info -v " + q(path));
    ASSERT_EQ(r.run.exitCode, 0) << r.run.err;
    EXPECT_CONTAINS(r.run.err, "checked in a reader process");
    EXPECT_CONTAINS(r.run.out, "28094464");  // 304³ active voxels
    std::cout << "[          ] " << bytes / 1048576 << " MiB file: " << r.seconds << " s, " << r.peak << "\n";
}
