#include "core/progress.h"

#include "core/log.h"

#include <cstdio>
#include <unistd.h>

namespace vdbp {

bool &progressEnabled() {
    static bool on = true;
    return on;
}

Progress::Progress(std::string label, uint64_t total, bool enabled)
    : label_(std::move(label)), total_(total), enabled_(enabled && progressEnabled()),
      tty_(isatty(STDERR_FILENO) != 0), start_(std::chrono::steady_clock::now()) {}

Progress::~Progress() { finish(); }

void Progress::update(uint64_t done) {
    if (!enabled_ || total_ == 0) return;
    const int percent = int(std::min<uint64_t>(100, done * 100 / total_));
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
    const double eta = done > 0 ? elapsed * double(total_ - std::min(done, total_)) / double(done) : 0;
    constexpr int kWidth = 30;
    char bar[kWidth + 1];
    for (int i = 0; i < kWidth; ++i) bar[i] = i < percent * kWidth / 100 ? '#' : '-';
    bar[kWidth] = 0;
    std::fprintf(stderr, "\r%-16s [%s] %3d%%  ETA %5.0fs ", label_.c_str(), bar, percent, eta);
    if (percent >= 100) std::fprintf(stderr, "\n");
    std::fflush(stderr);
}

void Progress::finish() {
    if (finished_) return;
    finished_ = true;
    if (enabled_ && total_ > 0 && lastPercent_.load() < 100) draw(100, total_);
}

}  // namespace vdbp
