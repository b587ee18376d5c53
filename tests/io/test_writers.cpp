// Tests for io/exr_writer and io/png_writer: exact round trips, atomic writes, clear failures.
#include "core/error.h"
#include "film/camera.h"
#include "io/exr_writer.h"
#include "io/png_writer.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfChromaticitiesAttribute.h>
#include <OpenEXR/ImfMatrixAttribute.h>
#include <OpenEXR/ImfVecAttribute.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <Imath/half.h>
#include <gtest/gtest.h>
#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <iterator>
#include <fstream>
#include <map>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace vdbp;

namespace {

/// A fresh directory under the system temp dir, removed with everything in it.
class TempDir {
public:
    TempDir() {
        std::string tmpl = (fs::temp_directory_path() / "vdbp_writers_XXXXXX").string();
        if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
        path_ = tmpl;
    }
    ~TempDir() { std::error_code ec; fs::remove_all(path_, ec); }
    std::string file(const std::string &name) const { return (path_ / name).string(); }
    /// Names of everything in the directory (hidden temporaries included).
    std::vector<std::string> entries() const {
        std::vector<std::string> names;
        for (const auto &e : fs::directory_iterator(path_)) names.push_back(e.path().filename());
        return names;
    }
    const fs::path &path() const { return path_; }

private:
    fs::path path_;
};

/// A small image with awkward values: negatives, denormal-ish tiny, large, exact zeros.
Image testImage(int w, int h) {
    Image img(w, h);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            float *p = img.pixel(x, y);
            p[0] = float(x) * 0.37f - 0.5f;
            p[1] = std::ldexp(float(y + 1), -30);
            p[2] = float(x * y) * 1234.567f;
            p[3] = (x + y) % 2 ? 1.0f : 0.0f;
        }
    for (const char *c : {"direct.R", "direct.G", "direct.B"}) {
        auto &layer = img.aovs[c];
        layer.resize(size_t(w) * h);
        for (size_t i = 0; i < layer.size(); ++i) layer[i] = float(i) * 0.125f + float(c[7]);
    }
    return img;
}

void expectOutputError(const std::function<void()> &f, const std::string &pathPrefix) {
    try {
        f();
        FAIL() << "no error thrown";
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), kExitOutputFailure);
        EXPECT_EQ(std::string(e.what()).rfind(pathPrefix + ": ", 0), 0u) << e.what();
    }
}

/// Every channel of the EXR at @p path as float planes (half channels converted by OpenEXR).
std::map<std::string, std::vector<float>> readChannels(const std::string &path) {
    Imf::InputFile in(path.c_str());
    const Imath::Box2i dw = in.header().dataWindow();
    const int w = dw.max.x - dw.min.x + 1, h = dw.max.y - dw.min.y + 1;
    std::map<std::string, std::vector<float>> planes;
    Imf::FrameBuffer fb;
    for (auto c = in.header().channels().begin(); c != in.header().channels().end(); ++c) {
        auto &p = planes[c.name()];
        p.assign(size_t(w) * h, -1.0f);
        fb.insert(c.name(), Imf::Slice(Imf::FLOAT, reinterpret_cast<char *>(p.data()),
                                       sizeof(float), sizeof(float) * w));
    }
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    return planes;
}

/// The value of channel @p name of pixel @p i in @p img.
float sourceValue(const Image &img, const std::string &name, size_t i) {
    static const std::string rgba = "RGBA";
    if (name.size() == 1 && rgba.find(name) != std::string::npos)
        return img.rgba[i * 4 + rgba.find(name)];
    return img.aovs.at(name)[i];
}

}  // namespace

TEST(ExrWriter, RoundTripIsExact) {
    TempDir dir;
    const Image img = testImage(7, 5);
    const ImageMetadata meta = {{"vdbp/scene", "vdb_samples/cloud.json"}, {"vdbp/seed", "42"}};
    const std::string path = dir.file("out.exr");
    writeExr(path, img, meta);

    Imf::InputFile in(path.c_str());
    const Imf::Header &h = in.header();
    EXPECT_EQ(h.compression(), Imf::ZIP_COMPRESSION);
    const Imath::Box2i dw = h.dataWindow();
    ASSERT_EQ(dw.max.x - dw.min.x + 1, 7);
    ASSERT_EQ(dw.max.y - dw.min.y + 1, 5);
    for (const auto &[key, value] : meta) {
        const auto *attr = h.findTypedAttribute<Imf::StringAttribute>(key);
        ASSERT_NE(attr, nullptr) << key;
        EXPECT_EQ(attr->value(), value);
    }
    int channels = 0;
    for (auto c = h.channels().begin(); c != h.channels().end(); ++c, ++channels)
        EXPECT_EQ(c.channel().type, Imf::FLOAT) << c.name();
    EXPECT_EQ(channels, 4 + 3);

    // Read every channel back into planar buffers and compare bit for bit.
    const size_t n = 7 * 5;
    std::vector<std::string> names = {"R", "G", "B", "A", "direct.R", "direct.G", "direct.B"};
    std::vector<std::vector<float>> planes(names.size(), std::vector<float>(n, -1.0f));
    Imf::FrameBuffer fb;
    for (size_t c = 0; c < names.size(); ++c)
        fb.insert(names[c], Imf::Slice(Imf::FLOAT, reinterpret_cast<char *>(planes[c].data()),
                                       sizeof(float), sizeof(float) * 7));
    in.setFrameBuffer(fb);
    in.readPixels(dw.min.y, dw.max.y);
    for (size_t i = 0; i < n; ++i) {
        for (int c = 0; c < 4; ++c)
            EXPECT_EQ(std::memcmp(&planes[c][i], &img.rgba[i * 4 + c], sizeof(float)), 0)
                << names[c] << " pixel " << i;
        for (int c = 4; c < 7; ++c)
            EXPECT_EQ(planes[c][i], img.aovs.at(names[c])[i]) << names[c] << " pixel " << i;
    }
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"out.exr"});  // no temporary left
}

TEST(ExrWriter, TheSameBytesOnOneThreadAndOnFour) {
    // A frame large enough for many ZIP blocks (16 scan lines each), in float and half.
    TempDir dir;
    const Image img = testImage(321, 243);
    for (bool half : {false, true}) {
        std::string bytes[2];
        for (int t = 0; t < 2; ++t) {
            ExrWriteOptions o;
            o.half = half;
            o.metadata = {{"vdbp/seed", "1"}};
            o.threads = t == 0 ? 0 : 4;
            const std::string path = dir.file("t" + std::to_string(t) + ".exr");
            writeExr(path, img, o);
            std::ifstream f(path, std::ios::binary);
            bytes[t].assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
        }
        ASSERT_GT(bytes[0].size(), 1000u);
        EXPECT_TRUE(bytes[0] == bytes[1]) << (half ? "half" : "float");
        if (!half) {
            EXPECT_EQ(readChannels(dir.file("t1.exr")).at("R")[5], sourceValue(img, "R", 5));
        }
    }
}

TEST(ExrWriter, OverwritesAnExistingFile) {
    TempDir dir;
    const std::string path = dir.file("out.exr");
    { std::ofstream(path) << "old content"; }
    writeExr(path, testImage(3, 2), ImageMetadata{});
    Imf::InputFile in(path.c_str());
    EXPECT_EQ(in.header().dataWindow().max.x, 2);
    EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(ExrWriter, MissingDirectoryIsAnOutputError) {
    TempDir dir;
    const std::string path = dir.file("no/such/dir/out.exr");
    expectOutputError([&] { writeExr(path, testImage(2, 2), ImageMetadata{}); }, path);
    EXPECT_TRUE(dir.entries().empty());
}

TEST(ExrWriter, FailureLeavesNoPartialFile) {
    TempDir dir;
    // The target is a directory: the rename fails after the file was written.
    const std::string path = dir.file("taken");
    fs::create_directory(path);
    expectOutputError([&] { writeExr(path, testImage(4, 4), ImageMetadata{}); }, path);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken"});

    // An attribute name OpenEXR reserves with another type fails mid-way.
    const std::string path2 = dir.file("bad_meta.exr");
    expectOutputError([&] { writeExr(path2, testImage(4, 4), {{"compression", "zip"}}); }, path2);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken"});
}

TEST(ExrWriter, RejectsBadLayouts) {
    TempDir dir;
    const std::string path = dir.file("x.exr");
    expectOutputError([&] { writeExr(path, Image(), ImageMetadata{}); }, path);
    Image img = testImage(3, 3);
    img.aovs["direct.R"].pop_back();
    expectOutputError([&] { writeExr(path, img, ImageMetadata{}); }, path);
    Image clash = testImage(3, 3);
    clash.aovs["R"] = std::vector<float>(9, 0.0f);
    expectOutputError([&] { writeExr(path, clash, ImageMetadata{}); }, path);
    EXPECT_TRUE(dir.entries().empty());
}

TEST(PngWriter, SrgbEncodingAndExposure) {
    EXPECT_DOUBLE_EQ(srgbEncode(0.0), 0.0);
    EXPECT_NEAR(srgbEncode(1.0), 1.0, 1e-12);
    EXPECT_NEAR(srgbEncode(0.0031308), 12.92 * 0.0031308, 1e-6);  // continuous at the knee
    EXPECT_NEAR(srgbEncode(0.0031309), 12.92 * 0.0031308, 1e-5);

    TempDir dir;
    Image img(4, 2);
    const float linear[4] = {0.0f, 0.5f, 1.0f, 4.0f};
    for (int x = 0; x < 4; ++x)
        for (int y = 0; y < 2; ++y) {
            float *p = img.pixel(x, y);
            p[0] = p[1] = p[2] = linear[x] * (y == 0 ? 1.0f : -1.0f);
            p[3] = 0.25f;  // alpha is ignored
        }
    const std::string path = dir.file("preview.png");
    writePngPreview(path, img, /*exposure=*/-1.0);  // halves every value

    png_image pi;
    std::memset(&pi, 0, sizeof(pi));
    pi.version = PNG_IMAGE_VERSION;
    ASSERT_TRUE(png_image_begin_read_from_file(&pi, path.c_str())) << pi.message;
    EXPECT_EQ(pi.width, 4u);
    EXPECT_EQ(pi.height, 2u);
    EXPECT_EQ(pi.format & PNG_FORMAT_FLAG_ALPHA, 0u);
    pi.format = PNG_FORMAT_RGB;
    std::vector<png_byte> px(PNG_IMAGE_SIZE(pi));
    ASSERT_TRUE(png_image_finish_read(&pi, nullptr, px.data(), 0, nullptr)) << pi.message;
    for (int x = 0; x < 4; ++x) {
        const int expected = int(std::lround(std::min(1.0, srgbEncode(linear[x] * 0.5)) * 255));
        EXPECT_EQ(px[size_t(x) * 3], expected) << x;
        EXPECT_EQ(px[(4 + size_t(x)) * 3], 0) << "negative values clamp to black";
    }
    EXPECT_EQ(px[3], 137);  // 0.25 linear -> sRGB 0.5371
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"preview.png"});
}

TEST(PngWriter, UnwritablePathIsAnOutputError) {
    TempDir dir;
    const std::string path = dir.file("missing/preview.png");
    expectOutputError([&] { writePngPreview(path, testImage(2, 2)); }, path);
    const std::string taken = dir.file("taken.png");
    fs::create_directory(taken);
    expectOutputError([&] { writePngPreview(taken, testImage(2, 2)); }, taken);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken.png"});
}

TEST(ExrWriter, CompressionNames) {
    for (const char *name : {"none", "zip", "piz", "dwaa"})
        EXPECT_STREQ(toString(*parseExrCompression(name)), name);
    EXPECT_FALSE(parseExrCompression("ZIP").has_value());
    EXPECT_FALSE(parseExrCompression("b44").has_value());
}

// --half with each --compression: lossless ones give back exactly half(value); DWAA is lossy on
// R, G, B and *.R/G/B (alpha stays exact), checked on smooth values: 3 % per value, 0.5 % on
// average.
TEST(ExrWriter, HalfRoundTripsWithEveryCompression) {
    TempDir dir;
    const Imf::Compression expected[] = {Imf::NO_COMPRESSION, Imf::ZIP_COMPRESSION,
                                         Imf::PIZ_COMPRESSION, Imf::DWAA_COMPRESSION};
    const ExrCompression modes[] = {ExrCompression::None, ExrCompression::Zip,
                                    ExrCompression::Piz, ExrCompression::Dwaa};
    for (int m = 0; m < 4; ++m) {
        const bool lossy = modes[m] == ExrCompression::Dwaa;
        Image img = testImage(37, 41);  // more than one 32-line DWA block
        if (lossy)
            for (size_t i = 0; i < img.rgba.size(); ++i)
                img.rgba[i] = i % 4 == 3 ? 1.0f : 0.5f + 0.4f * std::sin(0.01f * float(i));
        img.aovs["depth.Z"] = std::vector<float>(37 * 41, 12345.678f);
        ExrWriteOptions o;
        o.half = true;
        o.compression = modes[m];
        const std::string path = dir.file(std::string(toString(modes[m])) + ".exr");
        writeExr(path, img, o);

        Imf::InputFile in(path.c_str());
        EXPECT_EQ(in.header().compression(), expected[m]) << toString(modes[m]);
        for (auto c = in.header().channels().begin(); c != in.header().channels().end(); ++c)
            EXPECT_EQ(c.channel().type, std::string(c.name()) == "depth.Z" ? Imf::FLOAT : Imf::HALF)
                << c.name();
        const auto planes = readChannels(path);
        EXPECT_EQ(planes.size(), 4u + 3u + 1u);
        double lossyError = 0;
        size_t lossyCount = 0;
        for (const auto &[name, values] : planes)
            for (size_t i = 0; i < values.size(); ++i) {
                const float src = sourceValue(img, name, i);
                const float asHalf = float(half(std::clamp(src, -65504.0f, 65504.0f)));
                if (name == "depth.Z") {
                    EXPECT_EQ(values[i], src) << "depth stays float";
                } else if (!lossy || name == "A") {
                    EXPECT_EQ(values[i], asHalf) << toString(modes[m]) << " " << name;
                } else {
                    // DWAA quantises 8x8 DCT blocks: a few percent per pixel, less on average.
                    EXPECT_NEAR(values[i], src, 0.03f * std::abs(src) + 1e-3f) << name << " " << i;
                    lossyError += std::abs(values[i] - src) / std::abs(src);
                    ++lossyCount;
                }
            }
        if (lossy) {
            EXPECT_LT(lossyError / double(lossyCount), 0.005);
        }
    }
    EXPECT_EQ(dir.entries().size(), 4u);
}

TEST(ExrWriter, HalfClampsToTheHalfRange) {
    TempDir dir;
    Image img(2, 1);
    img.rgba = {1e6f, -1e6f, 65504.0f, 1.0f, 70000.0f, 0.5f, 1e-3f, 0.0f};
    ExrWriteOptions o;
    o.half = true;
    const std::string path = dir.file("clamp.exr");
    writeExr(path, img, o);
    const auto planes = readChannels(path);
    EXPECT_EQ(planes.at("R")[0], 65504.0f);
    EXPECT_EQ(planes.at("G")[0], -65504.0f);
    EXPECT_EQ(planes.at("R")[1], 65504.0f);
    EXPECT_EQ(planes.at("G")[1], 0.5f);
}

TEST(ExrWriter, HeaderCarriesChromaticitiesMetadataAndCameraMatrices) {
    TempDir dir;
    ExrWriteOptions o;
    o.chromaticities = kChromaticitiesAp1;
    o.metadata = {{"vdbp/ocio/config", "/x/config.ocio"}, {"vdbp/colorspace", "ACEScg"}};
    const ExrCameraMatrices cam = exrCameraMatrices({1, 2, 3}, {0, 0, -1}, {0, 1, 0}, 40, 7, 5);
    o.worldToCamera = cam.worldToCamera;
    o.worldToNDC = cam.worldToNDC;
    const std::string path = dir.file("attrs.exr");
    writeExr(path, testImage(7, 5), o);

    // findTypedAttribute, not Imf::chromaticities(h) & co.: those throw Iex exceptions, and the
    // tests do not link Iex directly.
    Imf::InputFile in(path.c_str());
    const Imf::Header &h = in.header();
    const auto *chroma = h.findTypedAttribute<Imf::ChromaticitiesAttribute>("chromaticities");
    ASSERT_NE(chroma, nullptr);
    const Imf::Chromaticities &c = chroma->value();
    const Chromaticities &want = kChromaticitiesAp1;
    EXPECT_EQ(c.red, Imath::V2f(float(want.red.x), float(want.red.y)));
    EXPECT_EQ(c.green, Imath::V2f(float(want.green.x), float(want.green.y)));
    EXPECT_EQ(c.blue, Imath::V2f(float(want.blue.x), float(want.blue.y)));
    EXPECT_EQ(c.white, Imath::V2f(0.32168f, 0.33767f));
    const auto *neutral = h.findTypedAttribute<Imf::V2fAttribute>("adoptedNeutral");
    ASSERT_NE(neutral, nullptr);
    EXPECT_EQ(neutral->value(), c.white);
    for (const auto &[key, value] : o.metadata) {
        const auto *attr = h.findTypedAttribute<Imf::StringAttribute>(key);
        ASSERT_NE(attr, nullptr) << key;
        EXPECT_EQ(attr->value(), value);
    }
    const auto *w2c = h.findTypedAttribute<Imf::M44fAttribute>("worldToCamera");
    const auto *w2n = h.findTypedAttribute<Imf::M44fAttribute>("worldToNDC");
    ASSERT_NE(w2c, nullptr);
    ASSERT_NE(w2n, nullptr);
    EXPECT_EQ(w2c->value(), cam.worldToCamera);
    EXPECT_EQ(w2n->value(), cam.worldToNDC);

    // Without options nothing colour- or camera-related is written.
    writeExr(path, testImage(2, 2), ExrWriteOptions{});
    Imf::InputFile plain(path.c_str());
    EXPECT_EQ(plain.header().find("chromaticities"), plain.header().end());
    EXPECT_EQ(plain.header().find("worldToCamera"), plain.header().end());
}

// worldToCamera / worldToNDC agree with the rays film/camera shoots: a point along the ray
// through pixel position (px, py) lands at NDC (px/W, py/H), in front of the camera (+z).
TEST(ExrWriter, CameraMatricesFollowTheCamera) {
    CameraDesc d;
    d.position = {1.5, -2.0, 4.0};
    d.lookAt = {0.2, 0.3, -1.0};
    d.up = {0.1, 1.0, 0.0};
    d.fovDeg = 35;
    d.width = 320;
    d.height = 200;
    const Camera camera(d);
    const ExrCameraMatrices m =
        exrCameraMatrices(d.position, d.lookAt - d.position, d.up, d.fovDeg, d.width, d.height);
    for (auto [px, py] : {std::pair{0.0, 0.0}, {320.0, 200.0}, {100.5, 37.25}, {160.0, 100.0}}) {
        const Ray r = camera.generateRay(px, py);
        const Vec3 q = r.at(7.5);
        const Imath::V3f pw{float(q[0]), float(q[1]), float(q[2])};
        Imath::V3f pc, ndc;
        m.worldToCamera.multVecMatrix(pw, pc);
        m.worldToNDC.multVecMatrix(pw, ndc);
        EXPECT_NEAR(pc.length(), 7.5, 1e-4);
        EXPECT_GT(pc.z, 0.0f);
        EXPECT_NEAR(ndc.x, px / d.width, 1e-5) << px;
        EXPECT_NEAR(ndc.y, py / d.height, 1e-5) << py;
        if (px > 160) {
            EXPECT_GT(pc.x, 0.0f) << "+x is right";
        }
        if (py < 100) {
            EXPECT_GT(pc.y, 0.0f) << "+y is up";
        }
    }
}

TEST(ExrWriter, CheckOutputPathBeforeRendering) {
    TempDir dir;
    EXPECT_NO_THROW(checkOutputPath(dir.file("out.exr")));
    EXPECT_TRUE(dir.entries().empty()) << "the probe leaves nothing behind";
    const std::string missing = dir.file("missing/out.exr");
    expectOutputError([&] { checkOutputPath(missing); }, missing);
}

TEST(PngWriter, WritesDisplayEncodedBytes) {
    TempDir dir;
    const std::vector<uint8_t> rgb = {0, 10, 20, 30, 40, 50, 255, 128, 1, 2, 3, 4};
    const std::string path = dir.file("display.png");
    writePng(path, 2, 2, rgb);
    png_image pi;
    std::memset(&pi, 0, sizeof(pi));
    pi.version = PNG_IMAGE_VERSION;
    ASSERT_TRUE(png_image_begin_read_from_file(&pi, path.c_str())) << pi.message;
    pi.format = PNG_FORMAT_RGB;
    std::vector<png_byte> px(PNG_IMAGE_SIZE(pi));
    ASSERT_TRUE(png_image_finish_read(&pi, nullptr, px.data(), 0, nullptr)) << pi.message;
    EXPECT_EQ(std::vector<uint8_t>(px.begin(), px.end()), rgb);

    expectOutputError([&] { writePng(path, 2, 3, rgb); }, path);
    expectOutputError([&] { writePng(path, 0, 0, {}); }, path);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"display.png"});
}
