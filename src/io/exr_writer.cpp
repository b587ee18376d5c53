// vdb_photon — OpenEXR output (see exr_writer.h).
#include "io/exr_writer.h"

#include "core/error.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfStandardAttributes.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <Imath/half.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>
#include <vector>

namespace vdbp {
namespace detail {

namespace {

Error outputError(const std::string &path, const std::string &reason) {
    return Error(kExitOutputFailure, path + ": " + reason);
}

}  // namespace

void checkImageLayout(const std::string &path, const Image &img) {
    if (img.width <= 0 || img.height <= 0)
        throw outputError(path, "the image is empty (" + std::to_string(img.width) + "x" +
                                    std::to_string(img.height) + ")");
    if (img.displayWidth > 0 || img.displayHeight > 0) {
        if (img.originX < 0 || img.originY < 0 || img.originX + img.width > img.displayWidth ||
            img.originY + img.height > img.displayHeight)
            throw outputError(path, "internal error: the " + std::to_string(img.width) + "x" +
                                        std::to_string(img.height) + " window at " +
                                        std::to_string(img.originX) + "," + std::to_string(img.originY) +
                                        " is outside the " + std::to_string(img.displayWidth) + "x" +
                                        std::to_string(img.displayHeight) + " frame");
    } else if (img.originX != 0 || img.originY != 0) {
        throw outputError(path, "internal error: an image origin without a display size");
    }
    const size_t pixels = size_t(img.width) * size_t(img.height);
    if (img.rgba.size() != pixels * 4)
        throw outputError(path, "internal error: RGBA buffer holds " +
                                    std::to_string(img.rgba.size()) + " floats, expected " +
                                    std::to_string(pixels * 4));
    for (const auto &[name, values] : img.aovs) {
        if (name.empty()) throw outputError(path, "internal error: an AOV channel has no name");
        if (values.size() != pixels)
            throw outputError(path, "internal error: AOV '" + name + "' holds " +
                                        std::to_string(values.size()) + " floats, expected " +
                                        std::to_string(pixels));
    }
}

bool isAllFinite(const Image &img) {
    for (float v : img.rgba)
        if (!std::isfinite(v)) return false;
    for (const auto &aov : img.aovs)
        for (float v : aov.second)
            if (!std::isfinite(v)) return false;
    return true;
}

}  // namespace detail

std::optional<ExrCompression> parseExrCompression(const std::string &name) {
    if (name == "none") return ExrCompression::None;
    if (name == "zip") return ExrCompression::Zip;
    if (name == "piz") return ExrCompression::Piz;
    if (name == "dwaa") return ExrCompression::Dwaa;
    return std::nullopt;
}

const char *toString(ExrCompression c) {
    switch (c) {
    case ExrCompression::None: return "none";
    case ExrCompression::Zip: return "zip";
    case ExrCompression::Piz: return "piz";
    case ExrCompression::Dwaa: return "dwaa";
    }
    return "?";
}

namespace {

Imf::Compression imfCompression(ExrCompression c) {
    switch (c) {
    case ExrCompression::None: return Imf::NO_COMPRESSION;
    case ExrCompression::Zip: return Imf::ZIP_COMPRESSION;
    case ExrCompression::Piz: return Imf::PIZ_COMPRESSION;
    case ExrCompression::Dwaa: return Imf::DWAA_COMPRESSION;
    }
    return Imf::ZIP_COMPRESSION;
}

/// The largest finite half (65504).
constexpr float kHalfMax = 65504.0f;

/// Depth channels keep 32 bits even in a half file: half has 11 bits of mantissa.
bool isDepthChannel(const std::string &name) {
    return name == "Z" || (name.size() > 2 && name.compare(name.size() - 2, 2, ".Z") == 0);
}

/// One channel to write: its name, pixel type, and where its pixels are.
struct ChannelSource {
    std::string name;
    Imf::PixelType type;
    const float *data;  ///< first value
    size_t stride;      ///< floats between consecutive pixels
};

}  // namespace

void writeExr(const std::string &path, const Image &img, const ExrWriteOptions &options) {
    detail::checkImageLayout(path, img);
    assert(detail::isAllFinite(img) && "writeExr: the caller must pass finite pixels");

    // Step 1: the channel list. Beauty first, then the AOVs in name order.
    std::vector<ChannelSource> channels;
    const Imf::PixelType colourType = options.half ? Imf::HALF : Imf::FLOAT;
    const char *rgba[4] = {"R", "G", "B", "A"};
    for (int c = 0; c < 4; ++c) channels.push_back({rgba[c], colourType, img.rgba.data() + c, 4});
    for (const auto &[name, values] : img.aovs) {
        for (const char *c : rgba)
            if (name == c)
                throw Error(kExitOutputFailure,
                            path + ": AOV channel '" + name + "' clashes with a colour channel");
        channels.push_back(
            {name, isDepthChannel(name) ? Imf::FLOAT : colourType, values.data(), 1});
    }

    // Step 2: the header. A crop or tile: the data window is its place in the display window.
    const int dispW = img.displayWidth > 0 ? img.displayWidth : img.width;
    const int dispH = img.displayHeight > 0 ? img.displayHeight : img.height;
    const Imath::Box2i displayWindow(Imath::V2i(0, 0), Imath::V2i(dispW - 1, dispH - 1));
    const Imath::Box2i dataWindow(Imath::V2i(img.originX, img.originY),
                                  Imath::V2i(img.originX + img.width - 1, img.originY + img.height - 1));
    Imf::Header header(displayWindow, dataWindow);
    header.compression() = imfCompression(options.compression);
    for (const ChannelSource &c : channels) header.channels().insert(c.name, Imf::Channel(c.type));

    AtomicOutputFile out(path);
    try {
        for (const auto &[key, value] : options.metadata) {
            // A key naming a predefined attribute of another type (e.g. "compression") throws.
            header.insert(key, Imf::StringAttribute(value));
        }
        if (options.chromaticities) {
            const Chromaticities &c = *options.chromaticities;
            auto v2 = [](const Xy &p) { return Imath::V2f(float(p.x), float(p.y)); };
            Imf::addChromaticities(header, Imf::Chromaticities(v2(c.red), v2(c.green),
                                                               v2(c.blue), v2(c.white)));
            Imf::addAdoptedNeutral(header, v2(c.white));
        }
        if (options.worldToCamera) Imf::addWorldToCamera(header, *options.worldToCamera);
        if (options.worldToNDC) Imf::addWorldToNDC(header, *options.worldToNDC);

        // Step 3: the frame buffer. Float channels are read in place; half channels from a
        // planar copy clamped to the half range.
        const size_t n = size_t(img.width) * size_t(img.height);
        std::vector<std::vector<half>> halves;
        halves.reserve(channels.size());
        Imf::FrameBuffer fb;
        // OpenEXR addresses a slice by absolute pixel coordinates: shift the base so that the
        // data window's top-left pixel lands on the first value.
        const ptrdiff_t origin = ptrdiff_t(img.originY) * img.width + img.originX;
        for (const ChannelSource &c : channels) {
            if (c.type == Imf::FLOAT) {
                char *base = reinterpret_cast<char *>(const_cast<float *>(c.data)) -
                             origin * ptrdiff_t(sizeof(float) * c.stride);
                fb.insert(c.name, Imf::Slice(Imf::FLOAT, base, sizeof(float) * c.stride,
                                             sizeof(float) * c.stride * size_t(img.width)));
                continue;
            }
            std::vector<half> &h = halves.emplace_back(n);
            for (size_t i = 0; i < n; ++i)
                h[i] = half(std::clamp(c.data[i * c.stride], -kHalfMax, kHalfMax));
            fb.insert(c.name, Imf::Slice(Imf::HALF, reinterpret_cast<char *>(h.data()) - origin * ptrdiff_t(sizeof(half)),
                                         sizeof(half), sizeof(half) * size_t(img.width)));
        }

        // Step 4: write. The OutputFile must be closed (destroyed) before the rename.
        {
            const int threads = std::max(0, options.threads);
            if (threads > 1 && Imf::globalThreadCount() != threads) Imf::setGlobalThreadCount(threads);
            Imf::OutputFile file(out.tempPath().c_str(), header, threads > 1 ? threads : 0);
            file.setFrameBuffer(fb);
            file.writePixels(img.height);
        }
    } catch (const Error &) {
        throw;
    } catch (const std::exception &e) {
        throw Error(kExitOutputFailure, path + ": cannot write OpenEXR file: " + e.what());
    }
    out.commit();
}

void writeExr(const std::string &path, const Image &img, const ImageMetadata &meta) {
    ExrWriteOptions options;
    options.metadata = meta;
    writeExr(path, img, options);
}

ExrCameraMatrices exrCameraMatrices(const Vec3 &eye, const Vec3 &forward, const Vec3 &up,
                                    double fovYDeg, int width, int height) {
    // Camera basis as film/camera builds it.
    Vec3 f = forward;
    f.normalize();
    Vec3 r = f.cross(up);
    r.normalize();
    const Vec3 u = r.cross(f);

    // worldToCamera, row-vector convention: rows 0-2 hold the axes as columns, row 3 the
    // translation that takes the eye to the origin.
    ExrCameraMatrices m;
    Imath::M44f &w2c = m.worldToCamera;
    w2c.makeIdentity();
    for (int i = 0; i < 3; ++i) {
        w2c[i][0] = float(r[i]);
        w2c[i][1] = float(u[i]);
        w2c[i][2] = float(f[i]);
    }
    w2c[3][0] = float(-r.dot(eye));
    w2c[3][1] = float(-u.dot(eye));
    w2c[3][2] = float(-f.dot(eye));

    // Camera → NDC: x_ndc = 0.5 + 0.5 x/(z tanHalf aspect), y_ndc = 0.5 - 0.5 y/(z tanHalf);
    // z through a perspective with near n and far f (0 at n, -> f/(f-n) at infinity).
    const double tanHalf = std::tan(0.5 * fovYDeg * kPi / 180.0);
    const double aspect = double(width) / double(height);
    const double n = 1e-2, fa = 1000.0;
    Imath::M44f c2n(0.0f);
    c2n[0][0] = float(0.5 / (tanHalf * aspect));
    c2n[1][1] = float(-0.5 / tanHalf);
    c2n[2][0] = 0.5f;
    c2n[2][1] = 0.5f;
    c2n[2][2] = float(fa / (fa - n));
    c2n[2][3] = 1.0f;
    c2n[3][2] = float(-fa * n / (fa - n));
    m.worldToNDC = w2c * c2n;
    for (Imath::M44f *mat : {&m.worldToCamera, &m.worldToNDC})
        for (int i = 0; i < 4; ++i)
            for (int j = 0; j < 4; ++j) (*mat)[i][j] += 0.0f;  // -0 → +0, for tidy headers
    return m;
}

}  // namespace vdbp
