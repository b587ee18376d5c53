// vdb_photon — process memory figures for the end-of-run summary.
#pragma once

#include <cstdint>
#include <string>

namespace vdbp {

/// Peak resident set size of this process in bytes (VmHWM), 0 if unknown.
uint64_t peakMemoryBytes();
/// "123.4 MiB"
std::string formatBytes(uint64_t bytes);

}  // namespace vdbp
