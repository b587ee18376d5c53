// Tests for reading damaged and unsuitable .vdb files: the read sandbox itself, then a corpus of
// truncated and byte-flipped files derived from the samples (and from ../shared/vdb when it is
// present), then the real files that are not fog volumes.
//
// Every case must end in one of two ways, never in a crash, a hang or an unbounded allocation:
// a vdbp::Error with kExitBadInput whose message is one line under 400 characters starting with
// the file's path, or (for a harmless flip) a grid whose values are all finite and >= 0.
#include "core/error.h"
#include "io/read_sandbox.h"
#include "io/vdb_reader.h"
#include "support/shared_vdb.h"
#include "support/vdb_damage.h"

#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <random>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using namespace vdbp;
using vdbp::test::flipCases;
using vdbp::test::sharedVdb;

namespace {

class TempDir {
public:
    TempDir() {
        std::string tmpl = (fs::temp_directory_path() / "vdbp_bad_XXXXXX").string();
        if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
        path_ = tmpl;
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path_, ec);
    }
    std::string file(const std::string &name) const { return (path_ / name).string(); }

private:
    fs::path path_;
};

std::vector<char> readBytes(const std::string &path) {
    std::ifstream in(path, std::ios::binary);
    return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

void writeBytes(const std::string &path, const char *data, size_t size) {
    std::ofstream(path, std::ios::binary).write(data, std::streamsize(size));
}


/// Sets a read policy for one test and restores the previous one.
class PolicyScope {
public:
    explicit PolicyScope(const VdbReadPolicy &p) : saved_(vdbReadPolicy()) { setVdbReadPolicy(p); }
    ~PolicyScope() { setVdbReadPolicy(saved_); }

private:
    VdbReadPolicy saved_;
};

/// The policy the corpus runs under: the product's (the sandbox on, its memory and time limits
/// derived from each file's size), whatever the environment says.
VdbReadPolicy corpusPolicy() {
    VdbReadPolicy p;
    p.sandbox = true;
    return p;
}

double secondsSince(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// A bad-input message: one printable line under 400 characters that starts with the path.
void expectGoodMessage(const Error &e, const std::string &path, const std::string &context) {
    const std::string msg = e.what();
    EXPECT_EQ(e.code(), kExitBadInput) << context << ": " << msg;
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << context << ": " << msg;
    EXPECT_LT(msg.size(), 400u) << context << ": " << msg.substr(0, 600);
    for (unsigned char c : msg)
        if (c < 0x20 || c == 0x7f) {
            ADD_FAILURE() << context << ": control character " << int(c) << " in: " << msg;
            break;
        }
}

/// What one damaged file did.
struct CaseResult {
    int errors = 0, successes = 0;
    int contained = 0;  ///< errors from a child that crashed, ran out of memory or time
    double seconds = 0;
    double readerSeconds = 0;   ///< the slower of its two reader processes
    uint64_t readerPeak = 0;    ///< the larger peak resident memory of the two
};

/// Records the last read's reader process in @p r and checks the bound every file under 1 MB
/// must meet whatever it declares (docs/robustness.md): refused or read within 2 s, under
/// 512 MB resident. Timing and memory under ASan are not the product's, so only Release checks.
void recordReader(CaseResult &r, const std::string &context) {
    const ReaderProcessCost c = lastReaderProcessCost();
    if (!c.ran) return;
    r.readerSeconds = std::max(r.readerSeconds, c.seconds);
    r.readerPeak = std::max(r.readerPeak, c.peakBytes);
    if (builtWithAddressSanitizer()) return;
    EXPECT_LT(c.seconds, 2.0) << context;
    EXPECT_LT(c.peakBytes, uint64_t(512) << 20) << context;
}

/// Reads @p path as readGridInfo and as readScalarGrid(@p grid) and checks both outcomes.
CaseResult checkCase(const std::string &path, const std::string &grid, const std::string &context) {
    CaseResult r;
    const auto start = std::chrono::steady_clock::now();
    try {
        readGridInfo(path);
        ++r.successes;
    } catch (const Error &e) {
        expectGoodMessage(e, path, context + " (info)");
        ++r.errors;
        r.contained += std::string(e.what()).find("(the OpenVDB reader ") != std::string::npos;
    }
    recordReader(r, context + " (info)");
    try {
        struct Record {  // the reader process of the grid read, on every way out
            CaseResult &r;
            const std::string &context;
            ~Record() { recordReader(r, context + " (grid)"); }
        } record{r, context};
        const ScalarGrid g = readScalarGrid(path, grid, "volumes[0].density_grid");
        ++r.successes;
        EXPECT_TRUE(g.grid) << context;
        if (g.grid) {
            for (auto it = g.grid->tree().cbeginValueAll(); it; ++it) {
                if (!(std::isfinite(*it) && *it >= 0.0f)) {
                    ADD_FAILURE() << context << ": value " << *it << " after a harmless read";
                    break;
                }
            }
        }
    } catch (const Error &e) {
        expectGoodMessage(e, path, context + " (grid)");
        ++r.errors;
        r.contained += std::string(e.what()).find("(the OpenVDB reader ") != std::string::npos;
    }
    r.seconds = secondsSince(start);
    // Generous: the point is to catch the ~30 s / ~10 GB class of reads, not to time the CPU.
    EXPECT_LT(r.seconds, 15.0) << context;
    return r;
}

/// The damaged copies of one file: truncations at many offsets (dense in the header and grid
/// descriptors, spread over the rest), each of which must be refused, then single and multiple
/// byte changes with fixed seeds, which must be refused or read into sound values (a flip in a
/// voxel value is harmless).
void runCorpus(const std::string &source, const std::string &grid, int flips) {
    // Every sandboxed read starts a fresh process (~50 ms in Release; see runSandboxed), so the
    // flip counts are kept to what fits CI (the fuzzers explore further); under ASan, where a
    // process start costs 0.1–0.5 s, an eighth of them.
    if (builtWithAddressSanitizer()) flips /= 8;
    PolicyScope policy(corpusPolicy());
    TempDir dir;
    const std::vector<char> bytes = readBytes(source);
    ASSERT_GT(bytes.size(), 1000u) << source;
    const size_t n = bytes.size();
    const std::string name = fs::path(source).stem().string();
    int errors = 0, successes = 0, contained = 0, cases = 0;
    double slowest = 0, slowestReader = 0;
    uint64_t peak = 0;
    auto run = [&](const std::vector<char> &data, size_t size, const std::string &what) {
        const std::string path = dir.file(name + "_" + std::to_string(cases++) + ".vdb");
        writeBytes(path, data.data(), size);
        const CaseResult r = checkCase(path, grid, source + " " + what);
        errors += r.errors;
        successes += r.successes;
        contained += r.contained;
        if (r.contained) std::cout << "[          ] " << source << " " << what << ": the reader crashed or stopped\n";
        slowest = std::max(slowest, r.seconds);
        slowestReader = std::max(slowestReader, r.readerSeconds);
        peak = std::max(peak, r.readerPeak);
        fs::remove(path);
    };

    // Truncations.
    std::vector<size_t> cuts = {0, 1, 7, 8, 11, 12, 16, 20, 21, 40, 56, 57, 60, 64};
    for (size_t c = 80; c < std::min<size_t>(n, 1200); c += 53) cuts.push_back(c);
    for (int i = 1; i < 16; ++i) cuts.push_back(n * size_t(i) / 16);
    for (size_t back : {1, 2, 8, 100}) cuts.push_back(n - back);
    for (size_t c : cuts) {
        if (c >= n) continue;
        const int before = errors;
        run(bytes, c, "cut at " + std::to_string(c));
        EXPECT_EQ(errors - before, 2) << source << " cut at " << c << " was read without error";
    }

    // Byte changes (flipCases).
    flipCases(bytes, flips, [&](const std::vector<char> &data, const std::string &what) { run(data, n, what); });
    std::cout << "[          ] " << source << ": " << cases << " files, " << errors
              << " errors (" << contained << " from a crashed or stopped reader), " << successes
              << " harmless; slowest case " << slowest << " s, slowest reader process "
              << slowestReader << " s, largest reader peak " << double(peak) / double(1 << 20)
              << " MiB\n";
}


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

// ---------------------------------------------------------------------------------------------
// The sandbox
// ---------------------------------------------------------------------------------------------

TEST(ReadSandbox, ReturnsThePayload) {
    const SandboxOutcome r = runSandboxed([] { return std::string("grid\0info", 9); }, {});
    EXPECT_EQ(r.status, SandboxOutcome::Status::Ok);
    EXPECT_EQ(r.payload, std::string("grid\0info", 9));
}

TEST(ReadSandbox, ReportsTheChildsError) {
    const SandboxOutcome r = runSandboxed(
        []() -> std::string { throw Error(kExitBadInput, "f.vdb: no grid named 'x'"); }, {});
    EXPECT_EQ(r.status, SandboxOutcome::Status::Error);
    EXPECT_EQ(r.code, int(kExitBadInput));
    EXPECT_EQ(r.message, "f.vdb: no grid named 'x'");
}

TEST(ReadSandbox, SurvivesAnAbortAndKeepsItsMessage) {
    const SandboxOutcome r = runSandboxed(
        []() -> std::string {
            std::fprintf(stderr, "\nvdb_print: DelayedLoadMetadata.cc:42: getMask: Assertion failed.\n");
            std::abort();
        },
        {});
    EXPECT_EQ(r.status, SandboxOutcome::Status::Crashed);
    EXPECT_EQ(r.signal, SIGABRT);
    EXPECT_EQ(signalName(r.signal), "SIGABRT");
    EXPECT_CONTAINS(r.stderrHead, "Assertion failed");
}

TEST(ReadSandbox, BoundsMemory) {
    SandboxLimits limits;
    limits.memoryBytes = uint64_t(256) << 20;
    const auto start = std::chrono::steady_clock::now();
    const SandboxOutcome r = runSandboxed(
        [] {
            std::vector<std::unique_ptr<char[]>> blocks;
            for (int i = 0; i < 1 << 14; ++i) {  // up to 16 GiB, touched so it is resident
                blocks.emplace_back(new char[1 << 20]);
                std::memset(blocks.back().get(), 1, 1 << 20);
            }
            return std::string("allocated 16 GiB");
        },
        limits);
    EXPECT_EQ(r.status, SandboxOutcome::Status::OutOfMemory) << r.payload << r.stderrHead;
    EXPECT_LT(secondsSince(start), 10.0);
}

// Blosc does not check malloc: at the limit it decompresses into a null pointer. A crash at the
// memory limit is out of memory; a SIGKILL from outside (the system's OOM killer) too.
TEST(ReadSandbox, ACrashAtTheMemoryLimitIsOutOfMemory) {
    SandboxLimits limits;
    limits.memoryBytes = uint64_t(256) << 20;
    const SandboxOutcome r = runSandboxed(
        [] {
            std::vector<char *> blocks;
            for (int i = 0; i < 1 << 14; ++i) {  // until malloc fails (up to 16 GiB)
                char *p = static_cast<char *>(std::malloc(1 << 20));
                blocks.push_back(p);
                std::memset(p, 1, 1 << 20);  // a null p crashes here, as Blosc does
            }
            return std::string("allocated 16 GiB");
        },
        limits);
    EXPECT_EQ(r.status, SandboxOutcome::Status::OutOfMemory) << r.payload << r.stderrHead;
    const SandboxOutcome k = runSandboxed([]() -> std::string { ::raise(SIGKILL); return ""; }, {});
    EXPECT_EQ(k.status, SandboxOutcome::Status::OutOfMemory);
    EXPECT_EQ(k.signal, SIGKILL);
}

TEST(ReadSandbox, EnforcesTheDeadline) {
    SandboxLimits limits;
    limits.seconds = 0.3;
    const auto start = std::chrono::steady_clock::now();
    const SandboxOutcome r = runSandboxed(
        [] {
            std::this_thread::sleep_for(std::chrono::seconds(30));
            return std::string();
        },
        limits);
    EXPECT_EQ(r.status, SandboxOutcome::Status::TimedOut);
    EXPECT_LT(secondsSince(start), 5.0);
}

// The file readers' sandbox child is exec'd afresh (a plain forked child of a process whose TBB
// workers run can deadlock on a lock a worker held at the fork: this test once ran TBB inside a
// forked closure and timed out in a CI run). Reads while the parent's workers are running, and
// busy again between reads, must all succeed quickly.
TEST(ReadSandbox, ReadsWorkWhileTheParentsTbbWorkersRun) {
    std::atomic<int> sum{0};
    tbb::parallel_for(0, 10000, [&](int i) { sum += i % 3; });
    ASSERT_GT(sum.load(), 0);
    const std::string file = std::string(VDBP_SOURCE_DIR) + "/vdb_samples/cloud.vdb";
    for (int round = 0; round < 5; ++round) {
        const auto start = std::chrono::steady_clock::now();
        std::atomic<bool> stop{false};
        std::thread busy([&] {
            while (!stop) tbb::parallel_for(0, 10000, [&](int i) { sum += i % 3; });
        });
        std::vector<GridInfo> grids;
        EXPECT_NO_THROW(grids = readGridInfo(file));
        stop = true;
        busy.join();
        ASSERT_FALSE(grids.empty());
        EXPECT_EQ(grids[0].name, "density");
        EXPECT_LT(secondsSince(start), 10.0);
    }
}

TEST(ReadSandbox, OneLineCapsAndCleansLibraryText) {
    std::string padding(100000, ' ');
    padding[50] = '\n';
    padding[51] = '\x01';
    const std::string msg = oneLine("KeyError: Cannot read\n" + padding + "type \xff\xfe end", 200);
    EXPECT_EQ(msg, "KeyError: Cannot read type end");
    const std::string longMsg = oneLine(std::string(5000, 'x'), 200);
    EXPECT_EQ(longMsg.size(), 203u);
    EXPECT_EQ(longMsg.substr(200), "...");
}

TEST(ReadSandbox, CanBeSwitchedOff) {
    VdbReadPolicy off;
    off.sandbox = false;
    PolicyScope scope(off);
    EXPECT_FALSE(vdbReadPolicy().sandbox);
    const ScalarGrid g =
        readScalarGrid(std::string(VDBP_SOURCE_DIR) + "/vdb_samples/cloud.vdb", "density", "");
    EXPECT_GT(g.grid->activeVoxelCount(), 0u);
}

// Both paths give the same grids and summaries.
TEST(ReadSandbox, SandboxedAndDirectReadsAgree) {
    const std::string path = std::string(VDBP_SOURCE_DIR) + "/vdb_samples/fireball.vdb";
    VdbReadPolicy on, off;
    off.sandbox = false;
    std::vector<GridInfo> a, b;
    ScalarGrid ga, gb;
    {
        PolicyScope scope(on);
        a = readGridInfo(path);
        ga = readScalarGrid(path, "temperature", "");
    }
    {
        PolicyScope scope(off);
        b = readGridInfo(path);
        gb = readScalarGrid(path, "temperature", "");
    }
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
        EXPECT_EQ(a[i].name, b[i].name);
        EXPECT_EQ(a[i].type, b[i].type);
        EXPECT_EQ(a[i].gridClass, b[i].gridClass);
        EXPECT_EQ(a[i].voxelSize, b[i].voxelSize);
        EXPECT_EQ(a[i].activeIndexBBox, b[i].activeIndexBBox);
        EXPECT_EQ(a[i].worldMin, b[i].worldMin);
        EXPECT_EQ(a[i].worldMax, b[i].worldMax);
        EXPECT_EQ(a[i].valueMin, b[i].valueMin);
        EXPECT_EQ(a[i].valueMax, b[i].valueMax);
        EXPECT_EQ(a[i].background, b[i].background);
        EXPECT_EQ(a[i].activeVoxels, b[i].activeVoxels);
        EXPECT_EQ(a[i].memoryBytes, b[i].memoryBytes);
        EXPECT_EQ(a[i].savedAsHalf, b[i].savedAsHalf);
    }
    EXPECT_EQ(ga.grid->activeVoxelCount(), gb.grid->activeVoxelCount());
    EXPECT_EQ(ga.invalidValues, gb.invalidValues);
}

// ---------------------------------------------------------------------------------------------
// Crafted damage the layout check must refuse at once (each was a multi-GiB read in OpenVDB)
// ---------------------------------------------------------------------------------------------

TEST(BadVdb, CraftedHeadersAreRefusedQuickly) {
    PolicyScope policy(corpusPolicy());
    TempDir dir;
    const std::vector<char> cloud =
        readBytes(std::string(VDBP_SOURCE_DIR) + "/vdb_samples/cloud.vdb");
    ASSERT_GT(cloud.size(), 1000u);
    struct Patch {
        size_t at;
        std::vector<unsigned char> bytes;
        const char *expect;
    };
    const std::vector<Patch> patches = {
        {8, {0x00}, "format version 0 "},         // version 0 (pre-release layouts)
        {9, {0x01}, "format version 480"},        // a flipped bit in the version
        {57, {0xff, 0xff, 0xff, 0x7f}, "header"}, // huge file-metadata count
    };
    for (const Patch &p : patches) {
        std::vector<char> data = cloud;
        for (size_t k = 0; k < p.bytes.size(); ++k) data[p.at + k] = char(p.bytes[k]);
        const std::string path = dir.file("patched_" + std::to_string(p.at) + ".vdb");
        writeBytes(path, data.data(), data.size());
        const auto start = std::chrono::steady_clock::now();
        const std::string msg = inputErrorOf([&] { readScalarGrid(path, "density", ""); });
        EXPECT_CONTAINS(msg, p.expect);
        EXPECT_LT(secondsSince(start), 5.0) << msg;
    }
    // No grid offsets: OpenVDB then reads the grids as a stream; fine or a clean error.
    std::vector<char> data = cloud;
    data[20] = 0;
    const std::string path = dir.file("no_offsets.vdb");
    writeBytes(path, data.data(), data.size());
    checkCase(path, "density", "no offsets");
}

// A descriptor whose grid type is replaced by binary garbage with line breaks: OpenVDB quotes it
// in its LookupError; the message must stay one printable line.
TEST(BadVdb, LibraryMessagesBecomeOnePrintableLine) {
    PolicyScope policy(corpusPolicy());
    TempDir dir;
    std::vector<char> data = readBytes(std::string(VDBP_SOURCE_DIR) + "/vdb_samples/cloud.vdb");
    const std::string type = "Tree_float_5_4_3";
    auto at = std::search(data.begin(), data.end(), type.begin(), type.end());
    ASSERT_NE(at, data.end());
    const char garbage[] = "\n\x01\x02 \r\n\xff\xfe\tpadding\n\n\x7f ";
    std::copy(garbage, garbage + type.size(), at);
    const std::string path = dir.file("garbage_type.vdb");
    writeBytes(path, data.data(), data.size());
    for (int info = 0; info < 2; ++info) {
        try {
            if (info) readGridInfo(path);
            else readScalarGrid(path, "density", "");
            ADD_FAILURE() << "no error";
        } catch (const Error &e) {
            expectGoodMessage(e, path, "garbage type");
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The corpus: truncations and byte flips of the samples and of the real caches
// ---------------------------------------------------------------------------------------------

TEST(BadVdbCorpus, CloudSample) {
    runCorpus(std::string(VDBP_SOURCE_DIR) + "/vdb_samples/cloud.vdb", "density", 60);
}

TEST(BadVdbCorpus, FireballSample) {
    runCorpus(std::string(VDBP_SOURCE_DIR) + "/vdb_samples/fireball.vdb", "flame", 40);
}

TEST(BadVdbCorpus, SharedBlenderHalfFloatCache) {
    REQUIRE_SHARED();
    runCorpus(sharedVdb("misc/blender_halffloat_early_a.vdb"), "density", 100);
}

TEST(BadVdbCorpus, SharedBlenderFireCache) {
    REQUIRE_SHARED();
    runCorpus(sharedVdb("blender_fire_a/fluid_data_0010.vdb"), "density", 50);
}

TEST(BadVdbCorpus, SharedHoudiniAndLevelSets) {
    REQUIRE_SHARED();
    runCorpus(sharedVdb("misc/houdini_vel_vec3.vdb"), "vel", 50);
    runCorpus(sharedVdb("misc/levelset_sphere.vdb"), "", 40);
}

// A real crash of the library, contained: flip case 29 of the level set (eight changed bytes in
// its voxel data) makes Debian's OpenVDB 10.0.1 abort inside the reader process when it reads
// the grids: "corrupt VDB file (the OpenVDB reader crashed: SIGABRT: malloc(): corrupted top
// size)" (docs/robustness.md, "What fuzzing found"). The read must end in one
// clear line saying so, with exit code 3, and this process must live on. Built from
// ../shared at run time (the shared files are not copied into the project). Another OpenVDB
// may read the file without crashing (and ASan's allocator may catch the damage itself); then
// only the clear error is required.
TEST(BadVdbCorpus, SharedLevelSetFlipThatCrashesOpenVdbIsContained) {
    REQUIRE_SHARED();
    const std::vector<char> bytes = readBytes(sharedVdb("misc/levelset_sphere.vdb"));
    ASSERT_GT(bytes.size(), 1000u);
    const std::vector<char> damaged = vdbp::test::flipCase(bytes, 29);
    PolicyScope policy(corpusPolicy());
    TempDir dir;
    const std::string path = dir.file("levelset_flip29.vdb");
    writeBytes(path, damaged.data(), damaged.size());
    const CaseResult r = checkCase(path, "", "levelset_sphere.vdb flip case 29");
    EXPECT_EQ(r.successes, 0);
    EXPECT_GE(r.errors, 1);
    // Under ASan the child's heap is ASan's, which may report the damage in its own words.
    if (OPENVDB_LIBRARY_MAJOR_VERSION_NUMBER == 10 && OPENVDB_LIBRARY_MINOR_VERSION_NUMBER == 0 &&
        !builtWithAddressSanitizer()) {
        EXPECT_EQ(r.contained, 1) << "OpenVDB 10.0 crashed on this file when the test was written";
        // The info read (what `vdb_photon info` and the quick look do) reads the voxels; the
        // density read refuses the level set before it gets that far.
        std::string message;
        try {
            readGridInfo(path);
        } catch (const Error &e) {
            message = e.what();
        }
        EXPECT_NE(message.find("the OpenVDB reader crashed"), std::string::npos) << message;
        std::cout << "[          ] " << message << std::endl;
    }
}

// ---------------------------------------------------------------------------------------------
// Real files that are sound but not fog volumes: one clear line each
// ---------------------------------------------------------------------------------------------

TEST(BadVdbShared, UnsuitableGridsSayWhy) {
    REQUIRE_SHARED();
    struct Case {
        std::string file, grid, expect;
    };
    const std::vector<Case> cases = {
        {sharedVdb("misc/houdini_vel_vec3.vdb"), "vel", "grid 'vel' holds vec3s values"},
        {sharedVdb("misc/houdini_vel_vec3.vdb"), "density", "no grid named 'density' (grids: vel)"},
        {sharedVdb("misc/levelset_sphere.vdb"), "", "is a level set"},
        {sharedVdb("misc/levelset_unnamed.vdb"), "", "is a level set"},
        {sharedVdb("blender_fire_a/fluid_data_0010.vdb"), "velocity", "holds vec3s values"},
        {sharedVdb("misc/blender_halffloat_early_a.vdb"), "velocity", "holds vec3s values"},
    };
    for (const Case &c : cases) {
        try {
            readScalarGrid(c.file, c.grid, "volumes[0].density_grid");
            ADD_FAILURE() << c.file << " " << c.grid << ": no error";
        } catch (const Error &e) {
            expectGoodMessage(e, c.file, c.grid);
            EXPECT_CONTAINS(e.what(), c.expect);
            EXPECT_CONTAINS(e.what(), "volumes[0].density_grid");
        }
    }
}

TEST(BadVdbShared, HalfFloatCachesReadWithFiniteValues) {
    REQUIRE_SHARED();
    for (const char *f : {"misc/blender_halffloat_early_a.vdb", "misc/blender_halffloat_early_b.vdb"}) {
        for (const char *grid : {"density", "temperature", "flame", "shadow"}) {
            const ScalarGrid g = readScalarGrid(sharedVdb(f), grid, "");
            for (auto it = g.grid->tree().cbeginValueAll(); it; ++it)
                ASSERT_TRUE(std::isfinite(*it) && *it >= 0.0f) << f << " " << grid;
        }
    }
}
