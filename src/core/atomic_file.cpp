#include "core/atomic_file.h"

#include "core/error.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>

namespace vdbp {

namespace {

Error outputError(const std::string &path, const std::string &reason) {
    return Error(kExitOutputFailure, path + ": " + reason);
}

/// Directory part of @p path ("." when there is none), and the file name.
void splitPath(const std::string &path, std::string &dir, std::string &name) {
    const size_t slash = path.find_last_of('/');
    if (slash == std::string::npos) {
        dir = ".";
        name = path;
    } else {
        dir = slash == 0 ? "/" : path.substr(0, slash);
        name = path.substr(slash + 1);
    }
}

}  // namespace

AtomicOutputFile::AtomicOutputFile(const std::string &finalPath) : finalPath_(finalPath) {
    std::string dir, name;
    splitPath(finalPath, dir, name);
    if (name.empty() || name == "." || name == "..")
        throw outputError(finalPath, "not a file name");

    // A name unique to this process and call; O_EXCL makes sure we never reuse someone's file.
    static std::atomic<unsigned> counter{0};
    for (int attempt = 0; attempt < 100; ++attempt) {
        const std::string candidate = (dir == "/" ? std::string() : dir) + "/." + name +
                                      ".tmp-" + std::to_string(::getpid()) + "-" +
                                      std::to_string(counter++);
        const int fd = ::open(candidate.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
        if (fd >= 0) {
            ::close(fd);
            tempPath_ = candidate;
            return;
        }
        if (errno != EEXIST)
            throw outputError(finalPath, "cannot create a file in '" + dir +
                                             "': " + std::strerror(errno));
    }
    throw outputError(finalPath, "cannot find a free temporary file name in '" + dir + "'");
}

AtomicOutputFile::~AtomicOutputFile() {
    if (!committed_ && !tempPath_.empty()) std::remove(tempPath_.c_str());
}

void AtomicOutputFile::commit() {
    if (std::rename(tempPath_.c_str(), finalPath_.c_str()) != 0)
        throw outputError(finalPath_, std::string("cannot rename the finished file into place: ") +
                                          std::strerror(errno));
    committed_ = true;
}

void checkOutputPath(const std::string &path) { AtomicOutputFile probe(path); }

}  // namespace vdbp
