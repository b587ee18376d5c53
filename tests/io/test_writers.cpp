// Tests for io/exr_writer and io/png_writer: exact round trips, atomic writes, clear failures.
#include "core/error.h"
#include "io/exr_writer.h"
#include "io/png_writer.h"

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputFile.h>
#include <OpenEXR/ImfStringAttribute.h>
#include <gtest/gtest.h>
#include <png.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <functional>
#include <fstream>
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

TEST(ExrWriter, OverwritesAnExistingFile) {
    TempDir dir;
    const std::string path = dir.file("out.exr");
    { std::ofstream(path) << "old content"; }
    writeExr(path, testImage(3, 2), {});
    Imf::InputFile in(path.c_str());
    EXPECT_EQ(in.header().dataWindow().max.x, 2);
    EXPECT_EQ(dir.entries().size(), 1u);
}

TEST(ExrWriter, MissingDirectoryIsAnOutputError) {
    TempDir dir;
    const std::string path = dir.file("no/such/dir/out.exr");
    expectOutputError([&] { writeExr(path, testImage(2, 2), {}); }, path);
    EXPECT_TRUE(dir.entries().empty());
}

TEST(ExrWriter, FailureLeavesNoPartialFile) {
    TempDir dir;
    // The target is a directory: the rename fails after the file was written.
    const std::string path = dir.file("taken");
    fs::create_directory(path);
    expectOutputError([&] { writeExr(path, testImage(4, 4), {}); }, path);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken"});

    // An attribute name OpenEXR reserves with another type fails mid-way.
    const std::string path2 = dir.file("bad_meta.exr");
    expectOutputError([&] { writeExr(path2, testImage(4, 4), {{"compression", "zip"}}); }, path2);
    EXPECT_EQ(dir.entries(), std::vector<std::string>{"taken"});
}

TEST(ExrWriter, RejectsBadLayouts) {
    TempDir dir;
    const std::string path = dir.file("x.exr");
    expectOutputError([&] { writeExr(path, Image(), {}); }, path);
    Image img = testImage(3, 3);
    img.aovs["direct.R"].pop_back();
    expectOutputError([&] { writeExr(path, img, {}); }, path);
    Image clash = testImage(3, 3);
    clash.aovs["R"] = std::vector<float>(9, 0.0f);
    expectOutputError([&] { writeExr(path, clash, {}); }, path);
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
