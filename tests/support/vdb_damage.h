// vdb_photon tests — damaged copies of a file's bytes, the same ones on every run (the bad-VDB
// corpus, and the cases it found that other tests rebuild from ../shared).
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace vdbp::test {

/// @brief The corpus's byte changes of @p bytes, cases 0 … count − 1, each given to @p fn with
/// its description: half in the first 4 KiB (header, metadata, descriptors, topology), half
/// anywhere; every third case changes eight bytes at once. Fixed seeds: case i is always the
/// same file.
void flipCases(const std::vector<char> &bytes, int count,
               const std::function<void(const std::vector<char> &, const std::string &)> &fn);

/// Case @p index of flipCases(@p bytes, ...).
std::vector<char> flipCase(const std::vector<char> &bytes, int index);

}  // namespace vdbp::test
