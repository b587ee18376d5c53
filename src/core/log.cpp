#include "core/log.h"

namespace vdbp {
LogLevel &logLevel() {
    static LogLevel level = LogLevel::Normal;
    return level;
}
std::mutex &logMutex() {
    static std::mutex m;
    return m;
}
}  // namespace vdbp
