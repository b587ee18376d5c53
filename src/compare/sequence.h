// vdb_photon — frame patterns on disk for `vdb_photon compare` (`fluid_data_####.vdb`).
#pragma once

#include <string>
#include <vector>

namespace vdbp {

/// True when @p path holds a frame pattern that substituteFrame() replaces (`####`, `%04d`,
/// `$F4`, ...).
bool isFramePattern(const std::string &path);

/// @brief The frames for which a file matching @p pattern exists, ascending: every entry of
/// the pattern's folder whose name is substituteFrame(name pattern, f) for some frame f
/// (padding included: `####` matches `0040`, not `40`). The folder part must not hold a
/// pattern. An unreadable or missing folder gives no frames.
std::vector<int> framesOnDisk(const std::string &pattern);

}  // namespace vdbp
