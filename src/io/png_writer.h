// vdb_photon — an 8-bit sRGB PNG preview of the rendered image.
#pragma once

#include "film/image.h"

#include <cstdint>
#include <string>
#include <vector>

namespace vdbp {

/// @brief Writes the RGB channels of @p img as an 8-bit sRGB PNG (no alpha, nothing composited).
///
/// Not colour managed: it assumes linear Rec.709 pixels. A colour-managed preview is
/// `writePng(path, w, h, colorManager.toDisplay8(img, space, display, view, exposure))`.
///
/// Each linear value is scaled by 2^@p exposure, encoded with the sRGB OETF, clamped to [0, 1]
/// and rounded to 8 bits. The file carries an sRGB chunk. AOVs are ignored.
/// Written through a temporary file and a rename like writeExr(): a failure never leaves a
/// partial file.
/// @throw vdbp::Error(kExitOutputFailure, "<path>: <reason>") on any failure.
/// @warning The caller guarantees finite values; debug builds assert on NaN/Inf.
void writePngPreview(const std::string &path, const Image &img, double exposure = 0.0);

/// @brief Writes already display-encoded 8-bit RGB (3 bytes per pixel, row-major from the top
/// left; e.g. ColorManager::toDisplay8()) as a PNG, through a temporary file and a rename.
/// @p tagSrgb adds the sRGB/gAMA/cHRM chunks (say false when the display is not sRGB).
/// @throw vdbp::Error(kExitOutputFailure, "<path>: <reason>") on any failure, including a
///        buffer that does not hold width*height*3 bytes.
void writePng(const std::string &path, int width, int height, const std::vector<uint8_t> &rgb,
              bool tagSrgb = true);

/// The sRGB opto-electronic transfer function (IEC 61966-2-1) for linear @p v in [0, 1].
double srgbEncode(double v);

}  // namespace vdbp
