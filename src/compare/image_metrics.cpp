// vdb_photon — image metrics and difference images (see image_metrics.h).
#include "compare/image_metrics.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"

namespace vdbp {

namespace {

/// The regulariser of relMSE: (x − ref)² / (ref² + kRelEps).
constexpr double kRelEps = 0.01;

void checkSameSize(const Image &a, const Image &b) {
    if (a.width <= 0 || a.height <= 0 || a.width != b.width || a.height != b.height ||
        a.rgba.size() != b.rgba.size() || a.rgba.size() != size_t(a.width) * a.height * 4)
        throw Error(kExitRenderFailure,
                    "compare: the two renders differ in size (" + std::to_string(a.width) + "x" +
                        std::to_string(a.height) + " and " + std::to_string(b.width) + "x" +
                        std::to_string(b.height) + ")");
}

/// ColorBrewer RdBu (7 classes), from blue (−1) through white (0) to red (+1).
constexpr uint8_t kDiverging[7][3] = {{33, 102, 172},  {103, 169, 207}, {209, 229, 240},
                                      {247, 247, 247}, {253, 219, 199}, {239, 138, 98},
                                      {178, 24, 43}};

void divergingColour(double t, uint8_t *out) {
    const double x = (std::clamp(t, -1.0, 1.0) + 1.0) * 3.0;  // 0..6
    const int i = std::min(5, int(x));
    const double f = x - i;
    for (int c = 0; c < 3; ++c)
        out[c] = uint8_t(std::lround(kDiverging[i][c] * (1 - f) + kDiverging[i + 1][c] * f));
}

double meanRgb(const float *px) {
    return (double(px[0]) + px[1] + px[2]) / 3.0;
}

}  // namespace

ImageMetrics measureImages(const Image &a, const Image &b, double threshold) {
    checkSameSize(a, b);
    ImageMetrics m;
    m.width = a.width, m.height = a.height, m.threshold = threshold;
    const size_t pixels = size_t(a.width) * a.height;
    double rel = 0, sq = 0, peak = 0;
    uint64_t over = 0;
    for (size_t p = 0; p < pixels; ++p) {
        bool pixelOver = false;
        for (int c = 0; c < 3; ++c) {
            const double ref = a.rgba[p * 4 + c], x = b.rgba[p * 4 + c], d = x - ref;
            const double denom = ref * ref + kRelEps;
            rel += d * d / denom;
            sq += d * d;
            peak = std::max(peak, ref);
            m.maxAbs = std::max(m.maxAbs, std::abs(d));
            pixelOver = pixelOver || std::abs(d) > threshold * std::sqrt(denom);
        }
        over += pixelOver;
    }
    const double samples = double(pixels) * 3.0;
    m.relMse = rel / samples;
    m.mse = sq / samples;
    if (m.mse > 0) m.psnr = 10.0 * std::log10(std::max(peak, 1e-6) * std::max(peak, 1e-6) / m.mse);
    m.overThreshold = double(over) / double(pixels);
    return m;
}

Image signedDifference(const Image &a, const Image &b) {
    checkSameSize(a, b);
    Image d(a.width, a.height);
    for (size_t i = 0; i < d.rgba.size(); ++i) d.rgba[i] = b.rgba[i] - a.rgba[i];
    return d;
}

double heatmapScale(const Image &diff) {
    const size_t pixels = size_t(diff.width) * diff.height;
    if (pixels == 0) return 0;
    std::vector<double> mags(pixels);
    for (size_t p = 0; p < pixels; ++p) mags[p] = std::abs(meanRgb(&diff.rgba[p * 4]));
    const size_t k = std::min(pixels - 1, size_t(std::floor(0.99 * double(pixels - 1))));
    std::nth_element(mags.begin(), mags.begin() + long(k), mags.end());
    const double p99 = mags[k];
    return p99 > 0 ? p99 : *std::max_element(mags.begin(), mags.end());
}

Rgb8Image differenceHeatmap(const Image &diff, double scale) {
    const int w = diff.width, h = diff.height;
    const int gap = 3, strip = std::max(8, h / 12), tick = std::max(3, strip / 3);
    Rgb8Image out;
    out.width = w;
    out.height = h + gap + strip + tick;
    out.rgb.assign(size_t(out.width) * out.height * 3, 255);

    // Step 1: the image.
    const double inv = scale > 0 ? 1.0 / scale : 0.0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            divergingColour(meanRgb(diff.pixel(x, y)) * inv, &out.rgb[(size_t(y) * w + x) * 3]);

    // Step 2: the colour scale, left −scale, middle 0, right +scale, with black ticks below.
    for (int y = h + gap; y < h + gap + strip; ++y)
        for (int x = 0; x < w; ++x)
            divergingColour(w > 1 ? 2.0 * x / (w - 1) - 1.0 : 0.0,
                            &out.rgb[(size_t(y) * w + x) * 3]);
    for (int x : {0, 1, w / 2 - 1, w / 2, w - 2, w - 1}) {
        if (x < 0 || x >= w) continue;
        for (int y = h + gap + strip; y < out.height; ++y) {
            uint8_t *px = &out.rgb[(size_t(y) * w + x) * 3];
            px[0] = px[1] = px[2] = 0;
        }
    }
    return out;
}

Rgb8Image sideBySide(const Rgb8Image &a, const Rgb8Image &b) {
    constexpr int kGap = 4;
    Rgb8Image out;
    out.width = a.width + kGap + b.width;
    out.height = std::max(a.height, b.height);
    out.rgb.assign(size_t(out.width) * out.height * 3, 128);
    const auto blit = [&](const Rgb8Image &src, int x0) {
        for (int y = 0; y < src.height; ++y)
            std::copy_n(&src.rgb[size_t(y) * src.width * 3], size_t(src.width) * 3,
                        &out.rgb[(size_t(y) * out.width + x0) * 3]);
    };
    blit(a, 0);
    blit(b, a.width + kGap);
    return out;
}

}  // namespace vdbp
