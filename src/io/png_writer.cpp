// vdb_photon — PNG preview output (see png_writer.h).
#include "io/png_writer.h"

#include "core/error.h"
#include "io/exr_writer.h"

#include <png.h>

#include <algorithm>
#include <cassert>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

namespace vdbp {

double srgbEncode(double v) {
    return v <= 0.0031308 ? 12.92 * v : 1.055 * std::pow(v, 1.0 / 2.4) - 0.055;
}

namespace {

/// libpng reports errors through a callback that must not return; it records the message
/// here and longjmps back to writeRows().
struct PngErrorState {
    std::jmp_buf jump;
    char message[256] = "unknown libpng error";
};

extern "C" void pngError(png_structp png, png_const_charp msg) {
    auto *state = static_cast<PngErrorState *>(png_get_error_ptr(png));
    std::snprintf(state->message, sizeof(state->message), "%s", msg ? msg : "libpng error");
    std::longjmp(state->jump, 1);
}
extern "C" void pngWarning(png_structp, png_const_charp) {}

/// Writes 8-bit RGB rows to @p fp. C-style on purpose: no object with a destructor lives in
/// this frame, so the longjmp from pngError() is safe. Returns false with @p state.message set.
bool writeRows(std::FILE *fp, int width, int height, png_bytep *rows, bool tagSrgb,
               PngErrorState &state) {
    png_structp png =
        png_create_write_struct(PNG_LIBPNG_VER_STRING, &state, pngError, pngWarning);
    if (!png) {
        std::snprintf(state.message, sizeof(state.message), "cannot initialise libpng");
        return false;
    }
    png_infop info = png_create_info_struct(png);
    if (!info) {
        png_destroy_write_struct(&png, nullptr);
        std::snprintf(state.message, sizeof(state.message), "cannot initialise libpng");
        return false;
    }
    if (setjmp(state.jump)) {
        png_destroy_write_struct(&png, &info);
        return false;
    }
    png_init_io(png, fp);
    png_set_IHDR(png, info, png_uint_32(width), png_uint_32(height), 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    if (tagSrgb) png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    png_write_image(png, rows);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return true;
}

}  // namespace

void writePng(const std::string &path, int width, int height, const std::vector<uint8_t> &rgb,
              bool tagSrgb) {
    if (width <= 0 || height <= 0)
        throw Error(kExitOutputFailure, path + ": the image is empty (" + std::to_string(width) +
                                            "x" + std::to_string(height) + ")");
    if (rgb.size() != size_t(width) * size_t(height) * 3)
        throw Error(kExitOutputFailure, path + ": internal error: RGB buffer holds " +
                                            std::to_string(rgb.size()) + " bytes, expected " +
                                            std::to_string(size_t(width) * size_t(height) * 3));
    std::vector<png_bytep> rows(static_cast<size_t>(height));
    for (int y = 0; y < height; ++y)
        rows[y] = const_cast<png_bytep>(&rgb[size_t(y) * size_t(width) * 3]);

    // Write the temporary file, then move it into place.
    AtomicOutputFile out(path);
    std::FILE *fp = std::fopen(out.tempPath().c_str(), "wb");
    if (!fp)
        throw Error(kExitOutputFailure,
                    path + ": cannot open for writing: " + std::strerror(errno));
    PngErrorState state;
    const bool ok = writeRows(fp, width, height, rows.data(), tagSrgb, state);
    const bool flushed = std::fflush(fp) == 0 && !std::ferror(fp);
    const int flushErrno = errno;
    const bool closed = std::fclose(fp) == 0;
    if (!ok) throw Error(kExitOutputFailure, path + ": cannot write PNG file: " + state.message);
    if (!flushed || !closed)
        throw Error(kExitOutputFailure, path + ": cannot write PNG file: " +
                                            std::strerror(flushed ? errno : flushErrno));
    out.commit();
}

void writePngPreview(const std::string &path, const Image &img, double exposure) {
    detail::checkImageLayout(path, img);
    assert(detail::isAllFinite(img) && "writePngPreview: the caller must pass finite pixels");

    // Encode to 8-bit sRGB, then write.
    const double gain = std::exp2(exposure);
    std::vector<uint8_t> pixels(size_t(img.width) * size_t(img.height) * 3);
    for (size_t i = 0, n = size_t(img.width) * size_t(img.height); i < n; ++i) {
        for (int c = 0; c < 3; ++c) {
            const double v = std::clamp(srgbEncode(std::max(0.0, img.rgba[i * 4 + c] * gain)),
                                        0.0, 1.0);
            pixels[i * 3 + c] = uint8_t(std::lround(v * 255.0));
        }
    }
    writePng(path, img.width, img.height, pixels);
}

}  // namespace vdbp
