// vdb_photon — OpenEXR output (see exr_writer.h).
#include "io/exr_writer.h"

#include "core/error.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfStringAttribute.h>

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cassert>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <exception>

namespace vdbp {
namespace detail {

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

void checkImageLayout(const std::string &path, const Image &img) {
    if (img.width <= 0 || img.height <= 0)
        throw outputError(path, "the image is empty (" + std::to_string(img.width) + "x" +
                                    std::to_string(img.height) + ")");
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

void writeExr(const std::string &path, const Image &img, const ImageMetadata &meta) {
    detail::checkImageLayout(path, img);
    assert(detail::isAllFinite(img) && "writeExr: the caller must pass finite pixels");

    // Header: channels, compression, string attributes.
    Imf::Header header(img.width, img.height);
    header.compression() = Imf::ZIP_COMPRESSION;
    for (const char *c : {"R", "G", "B", "A"})
        header.channels().insert(c, Imf::Channel(Imf::FLOAT));
    for (const auto &aov : img.aovs) {
        if (header.channels().findChannel(aov.first))
            throw Error(kExitOutputFailure,
                        path + ": AOV channel '" + aov.first + "' clashes with a colour channel");
        header.channels().insert(aov.first, Imf::Channel(Imf::FLOAT));
    }

    detail::AtomicOutputFile out(path);
    try {
        for (const auto &[key, value] : meta) {
            // A key naming a predefined attribute of another type (e.g. "compression") throws here.
            header.insert(key, Imf::StringAttribute(value));
        }

        // Frame buffer: RGBA interleaved, each AOV a planar buffer. OpenEXR only reads from them.
        Imf::FrameBuffer fb;
        const size_t px = sizeof(float) * 4, row = px * size_t(img.width);
        char *base = reinterpret_cast<char *>(const_cast<float *>(img.rgba.data()));
        const char *names[4] = {"R", "G", "B", "A"};
        for (int c = 0; c < 4; ++c)
            fb.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), px, row));
        for (const auto &aov : img.aovs) {
            char *p = reinterpret_cast<char *>(const_cast<float *>(aov.second.data()));
            fb.insert(aov.first, Imf::Slice(Imf::FLOAT, p, sizeof(float),
                                            sizeof(float) * size_t(img.width)));
        }

        // The OutputFile must be closed (destroyed) before the rename.
        {
            Imf::OutputFile file(out.tempPath().c_str(), header);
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

}  // namespace vdbp
