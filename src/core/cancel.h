// vdb_photon — cooperative cancellation (SIGINT / SIGTERM).
//
// The front end installs handlers that record the signal; long loops (photon blocks, pixel
// tiles) poll cancelled() and stop; the front end then throws, so no output is written and the
// process exits 130 (SIGINT) or 143 (SIGTERM).
#pragma once

#include <atomic>

namespace vdbp {

/// The signal that asked us to stop, or 0.
std::atomic<int> &cancelSignal();
inline bool cancelled() { return cancelSignal().load(std::memory_order_relaxed) != 0; }
/// Installs SIGINT/SIGTERM handlers that set cancelSignal(). They reset themselves
/// (SA_RESETHAND): a second signal ends the process at once, as a user pressing Ctrl-C twice
/// expects (temporary files may then stay behind).
void installCancelHandlers();
/// 130 (SIGINT) or 143 (SIGTERM) once a signal arrived, else 0.
int cancelExitCode();
/// Throws vdbp::Error(130 or 143) when a signal arrived.
void throwIfCancelled();

}  // namespace vdbp
