// vdb_photon — running an untrusted read in a child process, under a memory and a time limit.
//
// OpenVDB 10 trusts its input: on crafted or corrupt files it can abort on an assertion, allocate
// many gigabytes before throwing, or spin for a long time. A forked child runs the read first
// (setrlimit(RLIMIT_AS), a wall-clock deadline, core dumps off, TBB limited to one thread) and
// reports success, a vdbp::Error, or how it died, through a pipe; the parent only repeats the read
// once the child succeeded. See docs/robustness.md.
#pragma once

#include <cstdint>
#include <functional>
#include <shared_mutex>
#include <string>
#include <vector>

namespace vdbp {

/// @brief Limits for one sandboxed call.
struct SandboxLimits {
    uint64_t memoryBytes = 4ull << 30;  ///< extra address space (or resident memory) allowed
    double seconds = 60.0;              ///< wall-clock time allowed
};

/// @brief How the child ended.
struct SandboxOutcome {
    enum class Status {
        Ok,           ///< the work returned; `payload` holds what it returned
        Error,        ///< the work threw; `code` and `message` hold the error
        OutOfMemory,  ///< std::bad_alloc; a crash (SIGSEGV/SIGBUS/SIGABRT) at the memory
                      ///< limit (a library that does not check malloc); killed for exceeding
                      ///< the limit (ASan); or killed by SIGKILL from outside (`signal`:
                      ///< most likely the system's OOM killer)
        TimedOut,     ///< killed at the deadline
        Crashed,      ///< died on a signal (`signal`) or exited without a report (`exitStatus`)
        Interrupted,  ///< the user interrupted (SIGINT/SIGTERM); `signal` says which
    };
    Status status = Status::Crashed;
    std::string payload;        ///< Ok: the bytes the work returned
    int code = 0;               ///< Error: the vdbp::ExitCode (or kExitBadInput for others)
    std::string message;        ///< Error: the error's text
    int signal = 0;             ///< Crashed / Interrupted / OutOfMemory: the signal, else 0
    int exitStatus = 0;         ///< Crashed without a signal: the exit status
    std::string stderrHead;     ///< the first line of what the child wrote to stderr, one line
    bool execd = false;         ///< the child exec'd this program afresh (else: forked only)
    double seconds = 0.0;       ///< wall time from the fork to the child's end
    uint64_t peakBytes = 0;     ///< the child's peak resident memory (ru_maxrss; a forked
                                ///< child counts the parent's pages it maps)
};

/// @brief Runs @p work in a forked child and reports how it went.
///
/// The child runs @p work with TBB limited to one thread, stdout closed, stderr captured (its
/// first line is kept for crash reports), SIGINT/SIGTERM and crash signals at their defaults and
/// core dumps off. The memory limit is RLIMIT_AS on top of the address space the process
/// already has (a SIGSEGV, SIGBUS or SIGABRT within a margin of it is reported as OutOfMemory:
/// Blosc does not check malloc); under AddressSanitizer (which reserves terabytes of address space) the parent
/// instead kills a child whose resident memory grows by more than it. A SIGINT/SIGTERM seen by the parent
/// while it waits kills the child and reports Interrupted.
///
/// @warning Only code that is safe after fork() in a multi-threaded process may run in @p work:
/// here, OpenVDB's readers and this project's own code. The caller must make sure no other thread
/// holds a lock that @p work needs (vdb_reader.cpp serialises forks against its own reads).
///
/// With a non-empty @p execRequest, in a process that has more than one thread, the child does
/// not run @p work but execs this program afresh (/proc/self/exe) with the request in its
/// environment; a constructor of the program (see vdb_reader.cpp) sees sandboxChildRequest() and
/// calls runSandboxChild() before main. The file readers always pass one: a plain forked child
/// of a multi-threaded process can deadlock on a lock another thread held at the fork (seen with
/// ASan's allocator and, once in CI, in Release). A process with one thread (a render's first
/// read, before any worker thread exists) forks and runs @p work, which must then do what the
/// request asks: the exec costs ~35 ms of library loading.
/// @throw vdbp::Error(kExitRenderFailure) when the pipe or the child cannot be created.
SandboxOutcome runSandboxed(const std::function<std::string()> &work, const SandboxLimits &limits,
                            const std::vector<std::string> &execRequest = {});

/// Stops the idle worker threads a linked library starts before main and never needs here
/// (log4cplus, through libopenvdb, starts a pool of 4 for asynchronous appenders, which OpenVDB's
/// synchronous logging does not use), so that a program's first sandboxed read finds it with
/// one thread and forks without exec. Looked up with dlsym: a no-op where the library is absent.
/// Call it at the start of main, before any other thread is started.
void stopIdleLibraryThreads();

/// In a child exec'd by runSandboxed(): true, with the request it was given.
bool sandboxChildRequest(std::vector<std::string> &request);

/// In a child exec'd by runSandboxed(): set up the process, run @p work, report it; never returns.
[[noreturn]] void runSandboxChild(const std::function<std::string()> &work);

/// @brief Held shared by code that runs library code a sandboxed child may also run (the VDB
/// readers); runSandboxed() holds it exclusively across fork(), so that no thread of ours is
/// inside OpenVDB, holding one of its locks, when the child is made.
std::shared_mutex &forkGuard();

/// True in a sandbox child: it must not take forkGuard() (its copy is locked by the fork).
bool &inSandboxChild();

/// "SIGABRT", "SIGSEGV", ..., or "signal N".
std::string signalName(int sig);

/// @brief @p text as one printable line of at most @p maxChars characters: control characters
/// and bytes outside printable ASCII become spaces, runs of spaces collapse, and a cut ends in
/// "...". Used for every library message quoted in an error.
std::string oneLine(const std::string &text, size_t maxChars = 200);

/// True in a build with AddressSanitizer, where RLIMIT_AS cannot be used.
bool builtWithAddressSanitizer();

}  // namespace vdbp
