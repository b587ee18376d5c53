#include "core/cancel.h"

#include "core/error.h"

#include <csignal>

namespace vdbp {

std::atomic<int> &cancelSignal() {
    static std::atomic<int> sig{0};
    return sig;
}

namespace {
extern "C" void onSignal(int sig) { cancelSignal().store(sig); }
}  // namespace

void installCancelHandlers() {
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, nullptr);
    sigaction(SIGTERM, &sa, nullptr);
}

int cancelExitCode() {
    const int sig = cancelSignal().load();
    return sig == 0 ? 0 : sig == SIGTERM ? 143 : int(kExitInterrupted);
}

void throwIfCancelled() {
    const int sig = cancelSignal().load();
    if (sig == 0) return;
    throw Error(sig == SIGTERM ? ExitCode(143) : kExitInterrupted,
                std::string("interrupted by ") + (sig == SIGTERM ? "SIGTERM" : "SIGINT") +
                    "; no output written");
}

}  // namespace vdbp
