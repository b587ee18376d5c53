// vdb_photon — an 8-bit sRGB PNG preview of the rendered image.
#pragma once

#include "film/image.h"

#include <string>

namespace vdbp {

/// @brief Writes the RGB channels of @p img as an 8-bit sRGB PNG (no alpha, nothing composited).
///
/// Each linear value is scaled by 2^@p exposure, encoded with the sRGB OETF, clamped to [0, 1]
/// and rounded to 8 bits. The file carries an sRGB chunk. AOVs are ignored.
/// Written through a temporary file and a rename like writeExr(): a failure never leaves a
/// partial file.
/// @throw vdbp::Error(kExitOutputFailure, "<path>: <reason>") on any failure.
/// @warning The caller guarantees finite values; debug builds assert on NaN/Inf.
void writePngPreview(const std::string &path, const Image &img, double exposure = 0.0);

/// The sRGB opto-electronic transfer function (IEC 61966-2-1) for linear @p v in [0, 1].
double srgbEncode(double v);

}  // namespace vdbp
