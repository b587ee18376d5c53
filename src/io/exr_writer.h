// vdb_photon — writing the rendered image as an OpenEXR file.
//
// Every output file is written through AtomicOutputFile (core/atomic_file.h): never a partial or
// truncated file behind a failure.
#pragma once

#include "color/mat3.h"
#include "core/atomic_file.h"
#include "core/math.h"
#include "film/image.h"

#include <Imath/ImathMatrix.h>

#include <optional>
#include <string>

namespace vdbp {

/// Pixel compression of the EXR file.
enum class ExrCompression { None, Zip, Piz, Dwaa };

/// "none", "zip", "piz", "dwaa" → the compression; std::nullopt for anything else.
std::optional<ExrCompression> parseExrCompression(const std::string &name);
const char *toString(ExrCompression c);

/// @brief How writeExr() lays out the file and what the header carries.
struct ExrWriteOptions {
    /// 16-bit half channels instead of 32-bit float. Values beyond ±65504 are clamped to ±65504
    /// (never written as infinity). Depth channels (`Z`, `*.Z`) always stay 32-bit float.
    bool half = false;
    ExrCompression compression = ExrCompression::Zip;
    /// Primaries and white of the written pixels: the standard `chromaticities` attribute, and
    /// `adoptedNeutral` = the white. Absent: neither attribute is written.
    std::optional<Chromaticities> chromaticities;
    /// String attributes (key → value); a key naming a standard attribute of another type
    /// (e.g. "compression") is an error.
    ImageMetadata metadata;
    /// Standard `worldToCamera` / `worldToNDC` attributes (Imath row-vector convention: a
    /// point p transforms as p · M). See exrCameraMatrices().
    std::optional<Imath::M44f> worldToCamera, worldToNDC;
    /// Threads that compress the scan-line blocks (OpenEXR's global thread pool, resized to
    /// this when it differs); 0 or 1: all on the calling thread. The file is the same bytes
    /// whatever the count.
    int threads = 0;
};

/// @brief Writes @p img as a scan-line OpenEXR file laid out as @p options says.
///
/// Channels: R, G, B, A (beauty), plus one channel per entry of `img.aovs` under its own name
/// (`direct.R`, `depth.Z`, ...). Pixel (0,0) of the image is the top-left pixel of the file's
/// data window, which is (originX, originY) of a display window of displayWidth × displayHeight
/// (the image itself when those are 0): a crop or tile (docs/farm.md).
/// Written through AtomicOutputFile (core/atomic_file.h).
/// @throw vdbp::Error(kExitOutputFailure, "<path>: <reason>") on any failure; the file at
///        @p path is then left as it was (absent, or its previous content).
/// @warning The caller guarantees finite values; debug builds assert on NaN/Inf.
void writeExr(const std::string &path, const Image &img, const ExrWriteOptions &options);

/// The original interface: 32-bit float, ZIP, @p meta as string attributes, nothing else.
void writeExr(const std::string &path, const Image &img, const ImageMetadata &meta);

/// The two standard camera attributes of an EXR header.
struct ExrCameraMatrices {
    Imath::M44f worldToCamera, worldToNDC;
};

/// @brief worldToCamera and worldToNDC for a pinhole camera at @p eye looking along
/// @p forward (any length) with @p up as the up hint (right = forward × up, as film/camera),
/// vertical field of view @p fovYDeg, image @p width × @p height.
///
/// OpenEXR conventions: camera space is left-handed, +x right, +y up, +z the viewing
/// direction; NDC (0,0) is the top-left and (1,1) the bottom-right corner of the display
/// window, reached by p · worldToNDC with the homogeneous divide. NDC z is 0 at 0.01 world
/// units and tends to 1 far away (pbrt-v4's perspective with near 1e-2 and far 1000).
ExrCameraMatrices exrCameraMatrices(const Vec3 &eye, const Vec3 &forward, const Vec3 &up,
                                    double fovYDeg, int width, int height);

namespace detail {

/// @brief Throws Error(kExitOutputFailure) when @p img is empty or its buffers (RGBA, AOVs) do
/// not hold width*height pixels; shared by the writers.
void checkImageLayout(const std::string &path, const Image &img);

/// True when every RGBA and AOV value is finite (the writers assert this in debug builds).
bool isAllFinite(const Image &img);

}  // namespace detail
}  // namespace vdbp
