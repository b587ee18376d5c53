// vdb_photon — errors and the documented exit codes.
//
// Library code throws vdbp::Error with an exit code and one line naming the file, grid or key it
// came from; cli/main.cpp is the single place that catches, prints and exits.
#pragma once

#include <stdexcept>
#include <string>

namespace vdbp {

/// Exit codes (documented in README.md and `vdb_photon --help`).
enum ExitCode : int {
    kExitOk = 0,
    kExitUsage = 2,        ///< bad command line
    kExitBadInput = 3,     ///< missing/corrupt file, bad scene, wrong grid type, bad value
    kExitRenderFailure = 4,///< internal failure while rendering
    kExitOutputFailure = 5,///< the output could not be written
    kExitOutOfMemory = 6,  ///< the work would exceed --max-memory, or allocation failed
    kExitThresholdExceeded = 7,  ///< compare: a --fail-above limit was exceeded
    kExitInterrupted = 130,///< SIGINT (143 for SIGTERM)
};

class Error : public std::runtime_error {
public:
    Error(ExitCode code, const std::string &msg) : std::runtime_error(msg), code_(code) {}
    ExitCode code() const { return code_; }

private:
    ExitCode code_;
};

/// A problem with the user's input; `where` is a file, "file: grid 'x'", or a key path.
inline Error inputError(const std::string &where, const std::string &what) {
    return Error(kExitBadInput, where + ": " + what);
}

}  // namespace vdbp
