// vdb_photon — logging to stderr (stdout stays free for data a caller asked for).
#pragma once

#include <iostream>
#include <mutex>
#include <sstream>
#include <string>

namespace vdbp {

enum class LogLevel { Quiet = 0, Normal = 1, Verbose = 2 };

/// Global verbosity; set once by the front end before any work starts.
LogLevel &logLevel();
std::mutex &logMutex();

template <class... Args>
void logLine(LogLevel level, const Args &...args) {
    if (int(logLevel()) < int(level)) return;
    std::ostringstream os;
    (os << ... << args);
    std::lock_guard<std::mutex> lock(logMutex());
    std::cerr << os.str() << '\n';
}
template <class... Args> void info(const Args &...a) { logLine(LogLevel::Normal, a...); }
template <class... Args> void verbose(const Args &...a) { logLine(LogLevel::Verbose, a...); }
template <class... Args> void warn(const Args &...a) { logLine(LogLevel::Quiet, "warning: ", a...); }

/// A duration for people: three significant figures with its unit, "1.23 s", "21.7 ms" below a
/// second, "0.0812 ms" below a millisecond; every digit of the whole seconds from 1000 s on
/// ("1234 s"); "0 s" for 0.
std::string formatSeconds(double seconds);

}  // namespace vdbp
