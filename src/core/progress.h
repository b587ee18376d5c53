// vdb_photon — progress on stderr for long passes.
//
// On a terminal: a bar with percent and ETA, redrawn in place. Otherwise (logs, farms):
// one `Progress: N% (label)` line per whole percent, which render-farm wrappers parse. A pass
// that is only part of a frame maps its own 0..100% onto [from, to] of the frame, so a frame's
// percentages only ever go up (docs/farm.md).
#pragma once

#include <atomic>
#include <chrono>
#include <mutex>
#include <string>

namespace vdbp {

class Progress {
public:
    /// `enabled` = false prints nothing (quiet mode, tests).
    /// The pass reports `from` + (`to` − `from`)·done/total percent.
    Progress(std::string label, uint64_t total, bool enabled = true, int from = 0, int to = 100);
    ~Progress();
    /// Thread-safe; cheap when the percentage did not change.
    void update(uint64_t done);
    /// A pass that learns its size once it starts (pass 1 emits what its pilot decides):
    /// thread-safe, before or between updates.
    void setTotal(uint64_t total) { total_.store(total, std::memory_order_relaxed); }
    void finish();

private:
    void draw(int percent, uint64_t done);
    std::string label_;
    std::atomic<uint64_t> total_;
    bool enabled_, tty_, finished_ = false;
    int from_, to_;
    std::atomic<int> lastPercent_{-1};
    std::mutex mutex_;
    std::chrono::steady_clock::time_point start_;
};

/// Whether progress output is on (the front end turns it off for -q).
bool &progressEnabled();

}  // namespace vdbp
