// vdb_photon tests — running the vdb_photon binary (VDBP_BINARY) end to end, and reading back
// the EXRs it writes.
#pragma once

#include "support/test_scenes.h"

#include <map>
#include <string>
#include <vector>

namespace vdbp::test {

struct RunResult {
    int exitCode = -1;
    std::string out, err;
};

/// Shorthand for shellQuote in command lines.
inline std::string q(const std::string &s);

/// The file's bytes ("" when it cannot be read).
std::string slurp(const std::string &path);
/// @p s quoted for /bin/sh.
std::string shellQuote(const std::string &s);
/// Runs `vdb_photon ARGS` (ARGS already quoted as needed), stdout and stderr captured through
/// files in @p dir (removed afterwards).
RunResult runBinary(const TempDir &dir, const std::string &args);
/// The names in @p dir, hidden temporaries included, sorted.
std::vector<std::string> dirEntries(const std::string &dir);

/// @brief An EXR read back: windows, every channel as float planes over the data window, the
/// string attributes.
struct ExrContents {
    int dataX0 = 0, dataY0 = 0, dataX1 = 0, dataY1 = 0;      ///< inclusive, as OpenEXR
    int displayX1 = 0, displayY1 = 0;                          ///< display window max (min is 0,0)
    std::map<std::string, std::vector<float>> channels;
    std::map<std::string, std::string> attributes;
    int width() const { return dataX1 - dataX0 + 1; }
    int height() const { return dataY1 - dataY0 + 1; }
};
ExrContents readExr(const std::string &path);
/// Channel name → "half", "float" or "uint".
std::map<std::string, std::string> readExrChannelTypes(const std::string &path);

inline std::string q(const std::string &s) { return shellQuote(s); }

}  // namespace vdbp::test

/// EXPECT that `haystack` contains `needle`, printing the haystack when not.
#ifndef EXPECT_CONTAINS
#define EXPECT_CONTAINS(haystack, needle) \
    EXPECT_NE(std::string(haystack).find(needle), std::string::npos) << (haystack)
#endif
