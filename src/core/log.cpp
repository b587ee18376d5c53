#include "core/log.h"

#include <cmath>
#include <cstdio>

namespace vdbp {
std::string formatSeconds(double seconds) {
    if (seconds == 0) return "0 s";
    if (!std::isfinite(seconds)) return std::to_string(seconds) + " s";
    const double a = std::abs(seconds);
    const bool whole = a >= 0.9995;  // rounds to 1.00 s or more
    const char *unit = whole ? "s" : "ms";
    const double v = whole ? seconds : seconds * 1e3;
    // Three significant figures with their trailing zeros ("29.0 ms"), no decimals from 100 on
    // (so that 1234 s keeps its digits, where %.3g would write 1.23e+03), %.3g below 1 ms.
    const double m = std::abs(v);
    const int decimals = m >= 99.95 ? 0 : m >= 9.995 ? 1 : m >= 0.9995 ? 2 : -1;
    char buf[48];
    if (decimals >= 0) std::snprintf(buf, sizeof buf, "%.*f %s", decimals, v, unit);
    else std::snprintf(buf, sizeof buf, "%.3g %s", v, unit);
    return buf;
}

LogLevel &logLevel() {
    static LogLevel level = LogLevel::Normal;
    return level;
}
std::mutex &logMutex() {
    static std::mutex m;
    return m;
}
}  // namespace vdbp
