#include "core/progress.h"

#include "core/log.h"

#include <algorithm>
#include <cstdio>
#include <unistd.h>

namespace vdbp {

bool &progressEnabled() {
    static bool on = true;
    return on;
}

Progress::Progress(std::string label, uint64_t total, bool enabled, int from, int to)
    : label_(std::move(label)), total_(total), enabled_(enabled && progressEnabled()),
      tty_(isatty(STDERR_FILENO) != 0), from_(std::clamp(from, 0, 100)),
      to_(std::clamp(to, from_, 100)), start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

void Progress::update(uint64_t done) {
    const uint64_t total = total_.load(std::memory_order_relaxed);
    if (!enabled_ || total == 0) return;
    const int percent =
        from_ + int(std::min<uint64_t>(100, done * 100 / total)) * (to_ - from_) / 100;
    int last = lastPercent_.load();
    if (percent <= last) return;
    if (!lastPercent_.compare_exchange_strong(last, percent)) return;
    draw(percent, done);
}

void Progress::draw(int percent, uint64_t done) {
    std::lock_guard<std::mutex> lock(logMutex());
    if (!tty_) {
        std::fprintf(stderr, "Progress: %d%% (%s)\n", percent, label_.c_str());
        return;
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    // The ETA is the pass's own, not the frame's.
    const uint64_t total = total_.load(std::memory_order_relaxed);
    const double eta =
        done > 0 ? elapsed * double(total - std::min(done, total)) / double(done) : 0;
    constexpr int kWidth = 30;
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < percent * kWidth / 100 ? '#' : '-';
    bar[kWidth] = 0;
    std::fprintf(stderr, "\r%-16s [%s] %3d%%  ETA %5.0fs ", label_.c_str(), bar, percent, eta);
    if (done >= total) std::fprintf(stderr, "\n");
    std::fflush(stderr);
}

void Progress::finish() {
    if (finished_) return;
    finished_ = true;
    const uint64_t total = total_.load(std::memory_order_relaxed);
    if (enabled_ && total > 0 && lastPercent_.load() < to_) draw(to_, total);
}

}  // namespace vdbp
