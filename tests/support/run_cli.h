// vdb_photon tests — running the vdb_photon binary (VDBP_BINARY) and capturing what it prints.
// (tests/cli/test_cli.cpp has its own copy of these from before; they can share this one.)
#pragma once

#include <string>

#include "support/test_scenes.h"

namespace vdbp::test {

struct CliResult {
    int exitCode = -1;
    std::string out, err;
};

/// @p s in single quotes for /bin/sh.
std::string shellQuote(const std::string &s);

/// Runs the binary with @p args (already quoted as needed), stdout and stderr captured through
/// files in @p dir (removed afterwards).
CliResult runCli(const TempDir &dir, const std::string &args);

}  // namespace vdbp::test
