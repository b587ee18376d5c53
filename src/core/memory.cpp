#include "core/memory.h"

#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

namespace vdbp {

namespace {

/// A "Key:   123 kB" line of /proc/self/status, in bytes (0 if absent).
uint64_t procStatusBytes(const char *key) {
    std::ifstream f("/proc/self/status");
    std::string line;
    const std::string prefix = std::string(key) + ":";
    while (std::getline(f, line)) {
        if (line.rfind(prefix, 0) == 0) {
            std::istringstream is(line.substr(prefix.size()));
            uint64_t kb = 0;
            is >> kb;
            return kb * 1024;
        }
    }
    return 0;
}

/// The first number in a file (cgroup limits), 0 when the file is absent or says "max".
uint64_t fileNumber(const char *path) {
    std::ifstream f(path);
    unsigned long long v = 0;
    if (!(f >> v)) return 0;
    return uint64_t(v);
}

std::atomic<uint64_t> &limitStore() {
    static std::atomic<uint64_t> v{0};
    return v;
}
std::atomic<uint64_t> &reservedStore() {
    static std::atomic<uint64_t> v{0};
    return v;
}

}  // namespace

uint64_t peakMemoryBytes() { return procStatusBytes("VmHWM"); }
uint64_t residentMemoryBytes() { return procStatusBytes("VmRSS"); }

uint64_t machineMemoryBytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), pageSize = ::sysconf(_SC_PAGESIZE);
    uint64_t bytes = pages > 0 && pageSize > 0 ? uint64_t(pages) * uint64_t(pageSize) : 0;
    // A container's limit (v1 reports a huge number when there is none).
    for (const char *path : {"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory/memory.limit_in_bytes"}) {
        const uint64_t cg = fileNumber(path);
        if (cg > 0 && (bytes == 0 || cg < bytes)) bytes = cg;
    }
    return bytes;
}

std::string formatBytes(uint64_t bytes) {
    char buf[64];
    const double b = double(bytes);
    if (b >= 1024.0 * 1024 * 1024) std::snprintf(buf, sizeof buf, "%.2f GiB", b / (1024.0 * 1024 * 1024));
    else if (b >= 1024.0 * 1024) std::snprintf(buf, sizeof buf, "%.1f MiB", b / (1024.0 * 1024));
    else if (bytes >= 1024) std::snprintf(buf, sizeof buf, "%.1f KiB", b / 1024.0);
    else std::snprintf(buf, sizeof buf, "%llu B", (unsigned long long)bytes);
    return buf;
}

std::optional<uint64_t> parseByteSize(const std::string &text) {
    // Step 1: the number (digits with at most one point; no sign, exponent or spaces).
    size_t i = 0;
    bool digits = false, point = false;
    for (; i < text.size(); ++i) {
        const char c = text[i];
        if (std::isdigit(static_cast<unsigned char>(c))) digits = true;
        else if (c == '.' && !point) point = true;
        else break;
    }
    if (!digits) return std::nullopt;
    const double number = std::strtod(text.substr(0, i).c_str(), nullptr);

    // Step 2: the unit.
    std::string unit;
    for (size_t j = i; j < text.size(); ++j) unit += char(std::tolower(static_cast<unsigned char>(text[j])));
    double scale = 0;
    const char *prefixes = "kmgt";
    if (unit.empty() || unit == "b") scale = 1;
    for (int p = 0; p < 4 && scale == 0; ++p) {
        const std::string k(1, prefixes[p]);
        if (unit == k || unit == k + "b" || unit == k + "ib") scale = std::ldexp(1.0, 10 * (p + 1));
    }
    if (scale == 0) return std::nullopt;
    const double bytes = std::floor(number * scale);
    if (!(bytes >= 1) || bytes > std::ldexp(1.0, 62)) return std::nullopt;
    return uint64_t(bytes);
}

void setMemoryLimit(uint64_t bytes) {
    limitStore().store(bytes);
    reservedStore().store(0);
}

uint64_t memoryLimitBytes() {
    const uint64_t set = limitStore().load();
    if (set) return set;
    const uint64_t machine = machineMemoryBytes();
    return machine ? machine : std::numeric_limits<uint64_t>::max();
}

bool memoryLimitIsUsers() { return limitStore().load() != 0; }

std::string memoryLimitText() {
    return memoryLimitIsUsers() ? "--max-memory " + formatBytes(memoryLimitBytes())
                                : "the machine's memory (" + formatBytes(memoryLimitBytes()) + ")";
}

void reserveMemory(uint64_t bytes) { reservedStore().store(bytes); }
uint64_t reservedMemoryBytes() { return reservedStore().load(); }

uint64_t availableMemoryBytes() {
    const uint64_t limit = memoryLimitBytes(), used = residentMemoryBytes() + reservedMemoryBytes();
    return limit > used ? limit - used : 0;
}

namespace {
std::atomic<const char *> gStage{""};
}  // namespace

void setMemoryStage(const char *stage) { gStage.store(stage ? stage : "", std::memory_order_relaxed); }

std::string outOfMemoryMessage() noexcept {
    try {
        const std::string stage = gStage.load(std::memory_order_relaxed);
        std::string msg = "vdb_photon: error: out of memory";
        if (!stage.empty()) msg += " during " + stage;
        // The budget checks passed, so the machine (or an address-space ulimit) ran out first.
        msg += ": the system refused an allocation (resident " + formatBytes(residentMemoryBytes()) +
               ", peak " + formatBytes(peakMemoryBytes()) + ", budget " + memoryLimitText() +
               "); lower --photons or the resolution, or free memory on the machine";
        return msg;
    } catch (...) {
        return "vdb_photon: error: out of memory";
    }
}

}  // namespace vdbp
