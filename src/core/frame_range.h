// vdb_photon — frame lists in OpenCue / render-farm syntax: `1-100`, `1-100x2`, `1,5,10-20`.
//
// Written for `vdb_photon compare --frames`; the `render --frames` parser (another branch) is to
// be folded into this one pair at merge time.
#pragma once

#include <string>
#include <vector>

namespace vdbp {

/// @brief Parses a frame list: comma-separated items, each `F` (one frame), `A-B` (A to B,
/// inclusive; B < A counts down), or `A-BxN` (every Nth frame from A, N >= 1). Frames may be
/// negative (`-5--1`, `-3`). Spaces around items are ignored. Frames keep the order given;
/// a frame listed twice is kept once (first place).
/// @param where names the option in errors ("--frames").
/// @throw vdbp::Error(kExitUsage, "<where> <text>: ...") naming the bad item, for an empty
///        list or item, a non-number, a step < 1, or more than kMaxFrames frames.
std::vector<int> parseFrameRange(const std::string &text, const std::string &where = "--frames");

/// The most frames one list may expand to.
constexpr long long kMaxFrames = 1000000;

}  // namespace vdbp
