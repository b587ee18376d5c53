// vdb_photon tests — the real caches in ../shared/vdb (read-only; absent on a fresh clone, where
// the tests that need them skip). VDBP_SHARED_DIR is set by tests/CMakeLists.txt.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace vdbp::test {

/// `relative` under ../shared/vdb.
inline std::string sharedVdb(const std::string &relative) { return std::string(VDBP_SHARED_DIR) + "/vdb/" + relative; }
inline bool haveShared() { return std::filesystem::is_directory(std::string(VDBP_SHARED_DIR) + "/vdb"); }

}  // namespace vdbp::test

/// In a test body: skip the test, saying why, when ../shared/vdb is absent.
#define REQUIRE_SHARED() \
    if (!::vdbp::test::haveShared()) GTEST_SKIP() << "no " VDBP_SHARED_DIR "/vdb (fresh clone)"
