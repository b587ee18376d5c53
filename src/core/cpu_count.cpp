#include "core/cpu_count.h"

#include <sched.h>
#include <unistd.h>

#include <fstream>
#include <sstream>
#include <thread>
#include <vector>

namespace vdbp {

namespace {

std::string readFirstLine(const std::string &path) {
    std::ifstream f(path);
    std::string line;
    std::getline(f, line);
    return line;
}

/// The process's cgroup path for the v2 hierarchy (`0::/path`) or, with @p controller, for the
/// v1 hierarchy holding that controller (`4:cpu,cpuacct:/path`); "/" when not found.
std::string cgroupPath(const std::string &controller = "") {
    std::ifstream f("/proc/self/cgroup");
    for (std::string line; std::getline(f, line);) {
        const size_t a = line.find(':'), b = line.find(':', a + 1);
        if (a == std::string::npos || b == std::string::npos) continue;
        const std::string list = "," + line.substr(a + 1, b - a - 1) + ",", path = line.substr(b + 1);
        if (controller.empty() ? line.rfind("0::", 0) == 0 : list.find("," + controller + ",") != std::string::npos)
            return path.empty() ? "/" : path;
    }
    return "/";
}

/// @p rel and each of its ancestors up to "/", in that order.
std::vector<std::string> selfAndAncestors(std::string rel) {
    std::vector<std::string> out;
    for (;;) {
        out.push_back(rel == "/" ? std::string() : rel);
        if (rel == "/" || rel.empty()) break;
        const size_t slash = rel.find_last_of('/');
        rel = slash == 0 || slash == std::string::npos ? "/" : rel.substr(0, slash);
    }
    return out;
}

/// The tightest quota of the process's cgroup and its ancestors (0 = none).
int cgroupQuotaCpus() {
    int best = 0;
    auto take = [&best](int n) {
        if (n > 0 && (best == 0 || n < best)) best = n;
    };
    // cgroup v2: from the process's group up to the root of the mount.
    for (const std::string &rel : selfAndAncestors(cgroupPath()))
        take(cpusFromCgroupMax(readFirstLine("/sys/fs/cgroup" + rel + "/cpu.max")));
    // cgroup v1: the cpu controller's hierarchy (a container sees its own group as the root).
    for (const std::string &rel : selfAndAncestors(cgroupPath("cpu")))
        for (const char *mount : {"/sys/fs/cgroup/cpu", "/sys/fs/cgroup/cpu,cpuacct"}) {
            const std::string dir = mount + rel;
            const std::string q = readFirstLine(dir + "/cpu.cfs_quota_us");
            const std::string p = readFirstLine(dir + "/cpu.cfs_period_us");
            if (!q.empty() && !p.empty()) take(cpusFromCfsQuota(std::atoll(q.c_str()), std::atoll(p.c_str())));
        }
    return best;
}

}  // namespace

int cpusFromCfsQuota(long long quotaUs, long long periodUs) {
    if (quotaUs <= 0 || periodUs <= 0) return 0;
    return int((quotaUs + periodUs - 1) / periodUs);
}

int cpusFromCgroupMax(const std::string &text) {
    std::istringstream in(text);
    std::string quota;
    long long period = 0;
    if (!(in >> quota) || quota == "max") return 0;
    if (!(in >> period)) period = 100000;  // the kernel's default period
    char *end = nullptr;
    const long long q = std::strtoll(quota.c_str(), &end, 10);
    if (end == quota.c_str() || *end != '\0') return 0;
    return cpusFromCfsQuota(q, period);
}

std::string CpuBudget::describe() const {
    std::string s = std::to_string(cpus()) + " CPUs (affinity mask " + std::to_string(affinity);
    s += quota > 0 ? ", cgroup CPU quota " + std::to_string(quota) + ")" : ", no cgroup CPU quota)";
    return s;
}

CpuBudget cpuBudget() {
    CpuBudget b;
    cpu_set_t set;
    CPU_ZERO(&set);
    if (sched_getaffinity(0, sizeof set, &set) == 0) b.affinity = CPU_COUNT(&set);
    if (b.affinity <= 0) b.affinity = int(std::max(1u, std::thread::hardware_concurrency()));
    b.quota = cgroupQuotaCpus();
    return b;
}

int availableCpus() { return std::max(1, cpuBudget().cpus()); }

}  // namespace vdbp
