// vdb_photon — frame lists in OpenCue's frame-range syntax (`--frames`), see docs/farm.md.
//
// | form      | frames                                                          |
// |-----------|-----------------------------------------------------------------|
// | `7`       | 7 (negative numbers allowed: `-3`)                              |
// | `1-10`    | 1, 2, ..., 10; `10-1` counts down                               |
// | `1-10x3`  | every 3rd from the start: 1, 4, 7, 10                           |
// | `1-10y3`  | the complement of `x3` inside the range: 2, 3, 5, 6, 8, 9       |
// | `1-10:3`  | staggered: x3, then x2, then x1, each frame once: 1,4,7,10,3,5,9,2,6,8 |
// | `a,b,...` | the parts in order; a frame listed twice is rendered once (first place) |
#pragma once

#include <string>
#include <vector>

namespace vdbp {

/// Largest number of frames one --frames list may name (a typo like 1-1000000000 is refused).
constexpr size_t kMaxFramesInRange = 1000000;

/// @brief Expands a frame range ("1-100x2,150") into frames in render order.
/// @throw vdbp::Error(kExitUsage) naming the part that does not parse.
std::vector<int> parseFrameRange(const std::string &spec);

}  // namespace vdbp
