// vdb_photon — writing the rendered image as an OpenEXR file.
//
// Every output file in io/ is written through detail::AtomicOutputFile: the bytes go to a hidden
// temporary file beside the target and are renamed over it only once complete, so a failure (disk
// full, bad path, exception mid-write) never leaves a partial or truncated file behind.
#pragma once

#include "film/image.h"

#include <string>

namespace vdbp {

/// @brief Writes @p img as a scan-line OpenEXR file, ZIP compressed, 32-bit float channels.
///
/// Channels: R, G, B, A, plus one channel per entry of `img.aovs` under its own name
/// (e.g. `direct.R`). Every entry of @p meta becomes a string attribute of the header.
/// Pixel (0,0) of the image is the top-left pixel of the file (data window origin).
/// @throw vdbp::Error(kExitOutputFailure, "<path>: <reason>") on any failure; the file at
///        @p path is then left as it was (absent, or its previous content).
/// @warning The caller guarantees finite values; debug builds assert on NaN/Inf.
void writeExr(const std::string &path, const Image &img, const ImageMetadata &meta);

namespace detail {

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

/// @brief Throws Error(kExitOutputFailure) when @p img is empty or its buffers (RGBA, AOVs) do
/// not hold width*height pixels; shared by the writers.
void checkImageLayout(const std::string &path, const Image &img);

/// True when every RGBA and AOV value is finite (the writers assert this in debug builds).
bool isAllFinite(const Image &img);

}  // namespace detail
}  // namespace vdbp
