// vdb_photon — running an untrusted read in a child process (see read_sandbox.h).
#include "io/read_sandbox.h"

#include "core/cancel.h"
#include "core/error.h"

#include <tbb/global_control.h>

#include <dirent.h>
#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

extern char **environ;

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <new>

#if defined(__SANITIZE_ADDRESS__)
#define VDBP_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define VDBP_ASAN 1
#endif
#endif

// Present only in sanitizer builds; lets the child drop libFuzzer's "dump the input" callback.
extern "C" void __sanitizer_set_death_callback(void (*callback)(void)) __attribute__((weak));

namespace vdbp {

namespace {

constexpr char kTagOk = 'O', kTagError = 'E', kTagNoMemory = 'M';
constexpr size_t kMaxPayload = size_t(256) << 20;  // far above any summary a child returns
constexpr size_t kMaxStderr = 8192;                // kept for the crash message; the rest is read and dropped

bool writeAll(int fd, const char *data, size_t n) {
    while (n > 0) {
        const ssize_t w = ::write(fd, data, n);
        if (w < 0 && errno == EINTR) continue;
        if (w <= 0) return false;
        data += w;
        n -= size_t(w);
    }
    return true;
}

/// Field @p index (0 = total size, 1 = resident) of /proc/<pid>/statm, in bytes; 0 if unknown.
uint64_t statmBytes(const char *pidText, int index) {
    char path[64];
    std::snprintf(path, sizeof(path), "/proc/%s/statm", pidText);
    FILE *f = std::fopen(path, "r");
    if (!f) return 0;
    unsigned long long fields[2] = {0, 0};
    const int n = std::fscanf(f, "%llu %llu", &fields[0], &fields[1]);
    std::fclose(f);
    if (n != 2) return 0;
    return uint64_t(fields[index]) * uint64_t(::sysconf(_SC_PAGESIZE));
}

// Out of memory that shows as a crash. Some libraries do not check malloc's result (Blosc 1.21,
// which OpenVDB decompresses with, prints "Error allocating memory!" to stdout and decompresses
// into a null pointer: SIGSEGV), and std::terminate on a std::bad_alloc thrown where no exception
// may pass aborts. A child that dies on SIGSEGV, SIGBUS or SIGABRT with its address space within
// a margin of its RLIMIT_AS reports out of memory instead, from the signal handler below.
struct CrashAtLimit {
    uint64_t limit = 0;   ///< RLIMIT_AS in bytes; 0 = not set (ASan), no handler
    uint64_t margin = 0;  ///< "near the limit": within this many bytes of it
    uint64_t pageSize = 4096;
    int resultFd = -1;
};
CrashAtLimit gCrashAtLimit;  // set in the child before its work; read by the handler only

/// The child's address space in bytes, from /proc/self/statm, with async-signal-safe calls only.
uint64_t addressSpaceInHandler() {
    const int fd = ::open("/proc/self/statm", O_RDONLY);
    if (fd < 0) return 0;
    char buf[64];
    const ssize_t n = ::read(fd, buf, sizeof(buf));
    ::close(fd);
    uint64_t pages = 0;
    for (ssize_t i = 0; i < n && buf[i] >= '0' && buf[i] <= '9'; ++i) pages = pages * 10 + uint64_t(buf[i] - '0');
    return pages * gCrashAtLimit.pageSize;
}

/// SIGSEGV / SIGBUS / SIGABRT in the child (installed with SA_RESETHAND): at the memory limit,
/// report out of memory and exit; otherwise return with the default disposition restored, so
/// that the fault repeats (or abort() raises again) and the child dies of it as before.
void crashHandler(int) {
    const CrashAtLimit &c = gCrashAtLimit;
    if (c.resultFd < 0 || addressSpaceInHandler() + c.margin < c.limit) return;
    const char header[5] = {kTagNoMemory, 0, 0, 0, 0};
    if (::write(c.resultFd, header, sizeof(header)) == ssize_t(sizeof(header))) ::_exit(0);
    ::_exit(1);
}

/// Child set-up: default signal dispositions (the parent's may be libFuzzer's or our cancel
/// handler), no core files, the memory limit, stdout to /dev/null, stderr into the parent's pipe
/// (@p errFd < 0: already there, as in an exec'd child).
void childSetup(int errFd, uint64_t memoryBytes) {
    for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGINT, SIGTERM, SIGPIPE})
        ::signal(sig, SIG_DFL);
    if (__sanitizer_set_death_callback) __sanitizer_set_death_callback(nullptr);
    struct rlimit noCore {0, 0};
    ::setrlimit(RLIMIT_CORE, &noCore);
    if (!builtWithAddressSanitizer()) {
        const uint64_t base = statmBytes("self", 0);
        struct rlimit as {};
        as.rlim_cur = as.rlim_max = rlim_t(base + memoryBytes);
        if (::setrlimit(RLIMIT_AS, &as) == 0) {
            gCrashAtLimit.limit = base + memoryBytes;
            gCrashAtLimit.margin = std::max(uint64_t(8) << 20, memoryBytes / 16);
            gCrashAtLimit.pageSize = uint64_t(::sysconf(_SC_PAGESIZE));
        }
    }
    const int devNull = ::open("/dev/null", O_WRONLY);
    if (devNull >= 0) ::dup2(devNull, STDOUT_FILENO);
    if (errFd >= 0) ::dup2(errFd, STDERR_FILENO);
}

/// The child's work, on this thread only (in a forked child the parent's TBB workers do not
/// exist), then the report: tag, code, body; then _exit (no atexit handlers, no static
/// destructors, no flushing of stdio buffers copied from the parent).
[[noreturn]] void childRun(int resultFd, const std::function<std::string()> &work) {
    if (gCrashAtLimit.limit) {
        gCrashAtLimit.resultFd = resultFd;
        struct sigaction sa {};
        sa.sa_handler = crashHandler;
        sa.sa_flags = SA_RESETHAND;
        sigemptyset(&sa.sa_mask);
        for (int sig : {SIGSEGV, SIGBUS, SIGABRT}) ::sigaction(sig, &sa, nullptr);
    }
    char tag = kTagOk;
    int32_t code = 0;
    std::string body;
    try {
        tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
        body = work();
    } catch (const Error &e) {
        tag = kTagError;
        code = e.code();
        body = oneLine(e.what(), 2000);
    } catch (const std::bad_alloc &) {
        tag = kTagNoMemory;
    } catch (const std::exception &e) {
        tag = kTagError;
        code = kExitBadInput;
        body = oneLine(e.what(), 2000);
    } catch (...) {
        tag = kTagError;
        code = kExitBadInput;
        body = "unknown exception";
    }
    char header[5];
    header[0] = tag;
    std::memcpy(header + 1, &code, sizeof(code));
    const bool ok = writeAll(resultFd, header, sizeof(header)) &&
                    writeAll(resultFd, body.data(), body.size());
    ::_exit(ok ? 0 : 1);
}

// The request of an exec'd child travels in its environment, each argument hex-encoded.
constexpr const char *kEnvRequest = "VDBP_SANDBOX_REQUEST";
constexpr const char *kEnvFd = "VDBP_SANDBOX_FD";
constexpr const char *kEnvMemory = "VDBP_SANDBOX_MEMORY";

std::string hexEncode(const std::vector<std::string> &args) {
    static const char *digits = "0123456789abcdef";
    std::string out;
    for (const std::string &a : args) {
        if (!out.empty()) out += ',';
        for (unsigned char c : a) out += {digits[c >> 4], digits[c & 15]};
    }
    return out;
}

std::vector<std::string> hexDecode(const std::string &text) {
    std::vector<std::string> args(1);
    auto value = [](char c) { return c <= '9' ? c - '0' : c - 'a' + 10; };
    for (size_t i = 0; i < text.size(); ++i) {
        if (text[i] == ',') {
            args.emplace_back();
        } else if (i + 1 < text.size()) {
            args.back() += char(value(text[i]) * 16 + value(text[i + 1]));
            ++i;
        }
    }
    return args;
}

/// The first informative line of the child's stderr ("prog: File.cc:12: f: Assertion `x'
/// failed.", "==12==ERROR: AddressSanitizer: ..."), without the sanitizer's "==pid==" prefix.
std::string firstInformativeLine(const std::string &text) {
    size_t start = 0;
    while (start < text.size()) {
        size_t end = text.find('\n', start);
        if (end == std::string::npos) end = text.size();
        std::string line = text.substr(start, end - start);
        start = end + 1;
        if (line.size() > 2 && line[0] == '=' && line[1] == '=') {
            const size_t close = line.find("==", 2);
            if (close != std::string::npos) line = line.substr(close + 2);
        }
        const bool hasWord = std::any_of(line.begin(), line.end(),
                                         [](unsigned char c) { return std::isalpha(c); });
        if (hasWord) return oneLine(line, 160);
    }
    return "";
}

/// True when this process has exactly one thread (counted in /proc/self/task; false when that
/// cannot be read). Only this thread could start another, so the answer holds until it does.
bool isSingleThreaded() {
    DIR *dir = ::opendir("/proc/self/task");
    if (!dir) return false;
    int threads = 0;
    while (const struct dirent *e = ::readdir(dir))
        if (e->d_name[0] != '.') ++threads;
    ::closedir(dir);
    return threads == 1;
}

double secondsSince(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

}  // namespace

void stopIdleLibraryThreads() {
    // log4cplus::shutdownThreadPool() (log4cplus 2.0) resets the default context's pool, joining
    // its threads, idle at this point. The pool serves only appenders configured with
    // AsyncAppend, which nothing in this program configures (OpenVDB logs synchronously).
    using Fn = void (*)();
    if (auto fn = reinterpret_cast<Fn>(::dlsym(RTLD_DEFAULT, "_ZN9log4cplus18shutdownThreadPoolEv")))
        fn();
}

bool sandboxChildRequest(std::vector<std::string> &request) {
    const char *text = std::getenv(kEnvRequest);
    if (!text || !std::getenv(kEnvFd)) return false;
    request = hexDecode(text);
    return true;
}

void runSandboxChild(const std::function<std::string()> &work) {
    inSandboxChild() = true;
    const int fd = std::atoi(std::getenv(kEnvFd));
    const char *memory = std::getenv(kEnvMemory);
    childSetup(-1, memory ? std::strtoull(memory, nullptr, 10) : (uint64_t(4) << 30));
    childRun(fd, work);
}

bool builtWithAddressSanitizer() {
#ifdef VDBP_ASAN
    return true;
#else
    return false;
#endif
}

std::shared_mutex &forkGuard() {
    static std::shared_mutex m;
    return m;
}

bool &inSandboxChild() {
    static bool inChild = false;
    return inChild;
}

std::string signalName(int sig) {
    if (const char *abbrev = ::sigabbrev_np(sig)) return std::string("SIG") + abbrev;
    return "signal " + std::to_string(sig);
}

std::string oneLine(const std::string &text, size_t maxChars) {
    std::string out;
    out.reserve(std::min(text.size(), maxChars + 3));
    bool space = false;
    for (unsigned char c : text) {
        if (c < 0x20 || c >= 0x7f || c == ' ') {
            space = !out.empty();
            continue;
        }
        if (space) out += ' ';
        space = false;
        out += char(c);
        if (out.size() >= maxChars) return out + "...";
    }
    return out;
}

SandboxOutcome runSandboxed(const std::function<std::string()> &work, const SandboxLimits &limits,
                            const std::vector<std::string> &execRequest) {
    // Step 1: the pipes and the child. The fork happens under an exclusive forkGuard(), so no
    // thread of ours is inside OpenVDB (holding one of its locks) at that moment.
    int resultPipe[2], errPipe[2];
    if (::pipe2(resultPipe, O_CLOEXEC) != 0)
        throw Error(kExitRenderFailure, std::string("cannot create a pipe: ") + std::strerror(errno));
    if (::pipe2(errPipe, O_CLOEXEC) != 0) {
        const int e = errno;
        ::close(resultPipe[0]);
        ::close(resultPipe[1]);
        throw Error(kExitRenderFailure, std::string("cannot create a pipe: ") + std::strerror(e));
    }
    // Exec mode: the environment of the new image, built before fork() (only async-signal-safe
    // calls may follow it in the child of a multi-threaded process). A process with one thread
    // forks without exec: no other thread can hold a lock the child would need, and the child
    // is spared loading the program's libraries again (~35 ms, most of it libopenvdb's
    // relocations: a preview's read cost twice vdb_render's start-up).
    const bool execMode = !execRequest.empty() && !isSingleThreaded();
    // Under ASan the child's resident memory is watched instead of RLIMIT_AS; a forked child
    // starts out sharing this process's pages, so its limit counts from what this process holds.
    const uint64_t residentBase =
        builtWithAddressSanitizer() && !execMode ? statmBytes("self", 1) : 0;
    std::vector<std::string> envText;
    std::vector<char *> envp;
    if (execMode) {
        for (char **e = environ; *e; ++e)
            if (std::strncmp(*e, "VDBP_SANDBOX_", 13) != 0) envText.emplace_back(*e);
        envText.push_back(std::string(kEnvRequest) + "=" + hexEncode(execRequest));
        envText.push_back(std::string(kEnvFd) + "=" + std::to_string(resultPipe[1]));
        envText.push_back(std::string(kEnvMemory) + "=" + std::to_string(limits.memoryBytes));
        for (std::string &e : envText) envp.push_back(e.data());
        envp.push_back(nullptr);
    }
    char exe[] = "/proc/self/exe";
    char *argv[] = {exe, nullptr};
    pid_t pid;
    {
        std::unique_lock<std::shared_mutex> lock(forkGuard());
        pid = ::fork();
        if (pid == 0 && execMode) {
            // The result pipe must survive exec; stderr goes to the parent's pipe.
            ::dup2(errPipe[1], STDERR_FILENO);
            ::fcntl(resultPipe[1], F_SETFD, 0);
            ::execve(exe, argv, envp.data());
            ::_exit(127);
        }
        if (pid == 0) {
            inSandboxChild() = true;
            ::close(resultPipe[0]);
            ::close(errPipe[0]);
            childSetup(errPipe[1], limits.memoryBytes);
            childRun(resultPipe[1], work);
        }
    }
    const int forkErrno = errno;
    ::close(resultPipe[1]);
    ::close(errPipe[1]);
    if (pid < 0) {
        ::close(resultPipe[0]);
        ::close(errPipe[0]);
        throw Error(kExitRenderFailure,
                    std::string("cannot start the reader process: ") + std::strerror(forkErrno));
    }

    // Step 2: collect the report and stderr until both pipes close, watching the deadline, the
    // child's memory (under ASan, where RLIMIT_AS is not set) and the user's Ctrl-C.
    SandboxOutcome out;
    std::string result, errText;
    const auto start = std::chrono::steady_clock::now();
    const std::string pidText = std::to_string(pid);
    bool timedOut = false, tooBig = false, interrupted = false;
    struct pollfd fds[2] = {{resultPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
    int open = 2;
    char buf[65536];
    while (open > 0) {
        const int n = ::poll(fds, 2, 50);
        if (n < 0 && errno != EINTR) break;
        for (int i = 0; i < 2 && n > 0; ++i) {
            if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
            const ssize_t r = ::read(fds[i].fd, buf, sizeof(buf));
            if (r < 0 && errno == EINTR) continue;
            if (r <= 0) {
                ::close(fds[i].fd);
                fds[i].fd = -1;
                --open;
                continue;
            }
            std::string &sink = i == 0 ? result : errText;
            const size_t cap = i == 0 ? kMaxPayload : kMaxStderr;
            if (sink.size() < cap) sink.append(buf, std::min(size_t(r), cap - sink.size()));
        }
        if (cancelled()) interrupted = true;
        else if (secondsSince(start) > limits.seconds) timedOut = true;
        else if (builtWithAddressSanitizer() &&
                 statmBytes(pidText.c_str(), 1) > residentBase + limits.memoryBytes)
            tooBig = true;
        if (interrupted || timedOut || tooBig) {
            ::kill(pid, SIGKILL);
            break;
        }
    }
    for (auto &fd : fds)
        if (fd.fd >= 0) ::close(fd.fd);
    int status = 0;
    struct rusage usage {};
    while (::wait4(pid, &status, 0, &usage) < 0 && errno == EINTR) {
    }
    out.peakBytes = uint64_t(usage.ru_maxrss) * 1024;  // Linux: kibibytes
    out.stderrHead = firstInformativeLine(errText);
    out.execd = execMode;
    out.seconds = secondsSince(start);

    // Step 3: what happened.
    using S = SandboxOutcome::Status;
    if (interrupted) {
        out.status = S::Interrupted;
        out.signal = cancelSignal().load();
    } else if (timedOut) {
        out.status = S::TimedOut;
    } else if (tooBig) {
        out.status = S::OutOfMemory;
    } else if (WIFSIGNALED(status)) {
        // We send SIGKILL only for the reasons above; from anyone else it is most likely the
        // system's OOM killer. (A crash at the memory limit reports itself: see crashHandler.)
        const int sig = WTERMSIG(status);
        out.status = sig == SIGINT || sig == SIGTERM ? S::Interrupted
                     : sig == SIGKILL                ? S::OutOfMemory
                                                     : S::Crashed;
        out.signal = sig;
    } else if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && result.size() >= 5) {
        int32_t code = 0;
        std::memcpy(&code, result.data() + 1, sizeof(code));
        if (result[0] == kTagOk) {
            out.status = S::Ok;
            out.payload = result.substr(5);
        } else if (result[0] == kTagError) {
            out.status = S::Error;
            out.code = code;
            out.message = result.substr(5);
        } else {
            out.status = S::OutOfMemory;
        }
    } else {
        out.status = S::Crashed;
        out.exitStatus = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    }
    return out;
}

}  // namespace vdbp
