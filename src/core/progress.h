// vdb_photon — progress on stderr for long passes.
//
// On a terminal: a bar with percent and ETA, redrawn in place. Otherwise (logs, farms):
// one `Progress: N%` line per whole percent, which render-farm wrappers parse.
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace vdbp {

class Progress {
public:
    /// `enabled` = false prints nothing (quiet mode, tests).
    Progress(std::string label, uint64_t total, bool enabled = true);
    ~Progress();
    /// Thread-safe; cheap when the percentage did not change.
    void update(uint64_t done);
    void finish();

private:
    void draw(int percent, uint64_t done);
    std::string label_;
    uint64_t total_;
    bool enabled_, tty_, finished_ = false;
    std::atomic<int> lastPercent_{-1};
    std::mutex mutex_;
    std::chrono::steady_clock::time_point start_;
};

/// Whether progress output is on (the front end turns it off for -q).
bool &progressEnabled();

}  // namespace vdbp
