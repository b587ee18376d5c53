// A render killed by SIGTERM / SIGINT stops, exits 143 / 130 and leaves no output and no
// temporary file (end to end through the binary); the CPU budget --threads 0 uses.
#include "core/cpu_count.h"
#include "support/run_binary.h"
#include "support/test_scenes.h"

#include <gtest/gtest.h>

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <thread>

namespace fs = std::filesystem;
using namespace vdbp;
using namespace vdbp::test;

namespace {

/// Starts `vdb_photon args...` with stderr into `errPath`; returns the child's pid.
pid_t spawn(const std::vector<std::string> &args, const std::string &errPath) {
    const pid_t pid = fork();
    if (pid == 0) {
        const int fd = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, STDERR_FILENO);
        const int devnull = ::open("/dev/null", O_WRONLY);
        dup2(devnull, STDOUT_FILENO);
        std::vector<char *> argv{const_cast<char *>(VDBP_BINARY)};
        for (const std::string &a : args) argv.push_back(const_cast<char *>(a.c_str()));
        argv.push_back(nullptr);
        execv(VDBP_BINARY, argv.data());
        _exit(127);
    }
    return pid;
}

/// Waits for the child at most `seconds` (then kills it: the test fails); its exit code, or
/// -1 when it did not exit normally.
int waitFor(pid_t pid, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int status = 0;
    while (waitpid(pid, &status, WNOHANG) == 0) {
        if (std::chrono::steady_clock::now() > end) {
            kill(pid, SIGKILL);
            waitpid(pid, &status, 0);
            ADD_FAILURE() << "the render did not stop within " << seconds << " s of the signal";
            return -1;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// Renders a scene big enough to be caught mid-render, signals it once pass 2 has reported
/// progress, and checks the exit code and that `out/` holds nothing.
void killMidRender(int sig, int expectedCode) {
    TempDir dir;
    writeVdb(dir.file("cube.vdb"), {makeCubeGrid("density", 16, 1.0 / 16, 0.8f)});
    std::ofstream(dir.file("scene.json")) << R"({
  "camera": {"position": [0.4, 0.3, 3], "look_at": [0, 0, 0], "fov": 30, "resolution": [320, 240]},
  "volumes": [{"file": "cube.vdb", "sigma_a": 0.5, "sigma_s": 4}],
  "lights": [{"type": "directional", "direction": [-1, -1, -0.5], "irradiance": 2}],
  "render": {"photons": 2360, "spp": 256, "gather_k": 8}
})";
    fs::create_directory(dir.file("out"));
    const std::string err = dir.file("stderr.txt");
    const pid_t pid = spawn({"render", dir.file("scene.json"), "--aov", "direct", "-o", dir.file("out/f.####.exr"),
                             "--frames", "1-2", "--preview", dir.file("out/f.####.png")},
                            err);
    ASSERT_GT(pid, 0);
    // Wait until pass 2 is under way (its progress starts after pass 1's 25%).
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    bool rendering = false;
    while (!rendering && std::chrono::steady_clock::now() < end) {
        rendering = slurp(err).find(" render)") != std::string::npos;
        if (!rendering) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ASSERT_TRUE(rendering) << slurp(err);
    kill(pid, sig);
    const int code = waitFor(pid, 30);
    EXPECT_EQ(code, expectedCode) << slurp(err);
    EXPECT_NE(slurp(err).find("interrupted"), std::string::npos) << slurp(err);
    EXPECT_TRUE(dirEntries(dir.file("out")).empty()) << dirEntries(dir.file("out")).front();
}

}  // namespace

TEST(Signals, SigtermStopsARenderLeavingNothing) { killMidRender(SIGTERM, 143); }
TEST(Signals, SigintStopsARenderLeavingNothing) { killMidRender(SIGINT, 130); }

TEST(Cpus, CgroupQuotaParsing) {
    EXPECT_EQ(cpusFromCgroupMax("max 100000"), 0);
    EXPECT_EQ(cpusFromCgroupMax("200000 100000"), 2);
    EXPECT_EQ(cpusFromCgroupMax("150000 100000"), 2);  // 1.5 CPUs: two threads
    EXPECT_EQ(cpusFromCgroupMax("50000 100000"), 1);
    EXPECT_EQ(cpusFromCgroupMax(""), 0);
    EXPECT_EQ(cpusFromCgroupMax("junk"), 0);
    EXPECT_EQ(cpusFromCfsQuota(-1, 100000), 0);
    EXPECT_EQ(cpusFromCfsQuota(400000, 100000), 4);
}

TEST(Cpus, BudgetFollowsTheAffinityMask) {
    cpu_set_t set;
    ASSERT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
    const CpuBudget b = cpuBudget();
    EXPECT_EQ(b.affinity, CPU_COUNT(&set));
    EXPECT_GE(availableCpus(), 1);
    EXPECT_LE(availableCpus(), CPU_COUNT(&set));
    // A child pinned to one CPU sees one.
    const pid_t pid = fork();
    if (pid == 0) {
        cpu_set_t one;
        CPU_ZERO(&one);
        for (int c = 0; c < CPU_SETSIZE; ++c)
            if (CPU_ISSET(c, &set)) { CPU_SET(c, &one); break; }
        sched_setaffinity(0, sizeof one, &one);
        _exit(availableCpus() == 1 ? 0 : 1);
    }
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
}
