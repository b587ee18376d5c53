// vdb_photon — comparing two renders for `vdb_photon compare --scene` (see compare.h).
#pragma once

#include <cstdint>
#include <vector>

#include "compare/compare.h"
#include "film/image.h"

namespace vdbp {

/// @brief relMSE, MSE, PSNR, largest difference and the fraction of pixels over @p threshold
/// of image @p b against the reference @p a (beauty RGB only; alpha and AOVs are ignored).
/// See ImageMetrics for the definitions.
/// @throw vdbp::Error(kExitRenderFailure) when the sizes differ or an image is empty.
ImageMetrics measureImages(const Image &a, const Image &b, double threshold);

/// B − A per channel (RGBA), the same size, for the signed-difference EXR.
Image signedDifference(const Image &a, const Image &b);

/// 8-bit RGB, 3 bytes a pixel, row-major from the top left.
struct Rgb8Image {
    int width = 0, height = 0;
    std::vector<uint8_t> rgb;
};

/// @brief A heatmap of the difference image @p diff (B − A): the mean of its RGB mapped to a
/// diverging blue–white–red scale (blue: B darker, white: equal, red: B brighter) whose ends
/// are ±@p scale, with the colour scale as a strip under the image (ticks at −scale, 0,
/// +scale). Values beyond ±scale take the end colours.
Rgb8Image differenceHeatmap(const Image &diff, double scale);

/// The heatmap's default scale: the 99th percentile of |mean RGB| of @p diff over its pixels
/// (so that a few outliers do not wash out the rest), else its maximum; 0 for a zero image.
double heatmapScale(const Image &diff);

/// @p a and @p b next to each other, a 4-pixel grey gap between (heights may differ: the
/// shorter is padded with grey at the bottom).
Rgb8Image sideBySide(const Rgb8Image &a, const Rgb8Image &b);

}  // namespace vdbp
