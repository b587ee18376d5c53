// vdb_photon — files that appear whole or not at all.
//
// Every output (EXR, PNG, photon-map files, compare reports) is written through
// AtomicOutputFile: the bytes go to a hidden temporary file beside the target and are renamed
// over it only once complete, so a failure (disk full, bad path, exception mid-write, a signal)
// never leaves a partial or truncated file behind.
#pragma once

#include <string>

namespace vdbp {

/// @brief A temporary file beside @p finalPath that becomes @p finalPath on commit().
///
/// The constructor creates the (empty) temporary file, `.<name>.tmp-<pid>-<n>` in the target's
/// directory, so the final rename stays on one file system and is atomic. The destructor removes
/// the temporary file unless commit() succeeded.
/// @throw vdbp::Error(kExitOutputFailure, "<finalPath>: <reason>") from the constructor and
///        commit().
class AtomicOutputFile {
public:
    explicit AtomicOutputFile(const std::string &finalPath);
    ~AtomicOutputFile();
    AtomicOutputFile(const AtomicOutputFile &) = delete;
    AtomicOutputFile &operator=(const AtomicOutputFile &) = delete;

    /// Where to write the bytes.
    const std::string &tempPath() const { return tempPath_; }
    /// Renames the temporary file to the final path.
    void commit();

private:
    std::string finalPath_, tempPath_;
    bool committed_ = false;
};

/// @brief Checks, before any work, that a file can be created beside @p path (the folder
/// exists and is writable) by creating and removing an AtomicOutputFile temporary.
/// @throw vdbp::Error(kExitOutputFailure, "<path>: <reason>").
void checkOutputPath(const std::string &path);

}  // namespace vdbp
