// Tests for color/color_manager: choosing and loading the config, the bundled config's names,
// conversions equal to OpenColorIO's own processor, chromaticities, XYZ matrices, previews.
#include "color/color_manager.h"
#include "core/error.h"

#include <OpenColorIO/OpenColorIO.h>
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <optional>

namespace OCIO = OCIO_NAMESPACE;
namespace fs = std::filesystem;
using namespace vdbp;

namespace {

/// Unsets (or sets) $OCIO for one test, restoring it afterwards.
class ScopedOcioEnv {
public:
    explicit ScopedOcioEnv(const char *value) {
        if (const char *old = std::getenv("OCIO")) old_ = old;
        if (value) ::setenv("OCIO", value, 1);
        else ::unsetenv("OCIO");
    }
    ~ScopedOcioEnv() {
        if (old_) ::setenv("OCIO", old_->c_str(), 1);
        else ::unsetenv("OCIO");
    }

private:
    std::optional<std::string> old_;
};

/// The bundled config, found from the vdb_photon binary of this build tree.
ColorManager bundled() {
    ScopedOcioEnv env(nullptr);
    return ColorManager::load("", VDBP_BINARY);
}

std::string tempFile(const std::string &name, const std::string &content) {
    const fs::path p =
        fs::temp_directory_path() / ("vdbp_cm_" + std::to_string(::getpid()) + "_" + name);
    std::ofstream(p) << content;
    return p.string();
}

std::string errorOf(const std::function<void()> &f, ExitCode expected = kExitBadInput) {
    try {
        f();
    } catch (const Error &e) {
        EXPECT_EQ(e.code(), expected) << e.what();
        return e.what();
    }
    ADD_FAILURE() << "no error thrown";
    return "";
}

bool startsWith(const std::string &s, const std::string &prefix) {
    return s.rfind(prefix, 0) == 0;
}

void expectChromaticities(const Chromaticities &got, const Chromaticities &want, double tol) {
    const std::pair<Xy, Xy> pairs[] = {{got.red, want.red}, {got.green, want.green},
                                       {got.blue, want.blue}, {got.white, want.white}};
    for (const auto &[g, w] : pairs) {
        EXPECT_NEAR(g.x, w.x, tol);
        EXPECT_NEAR(g.y, w.y, tol);
    }
}

}  // namespace

TEST(ColorManager, BundledConfigIsFoundBesideTheBinary) {
    const ColorManager cm = bundled();
    EXPECT_EQ(cm.source(), ColorConfigSource::Bundled);
    EXPECT_TRUE(fs::is_regular_file(cm.configPath())) << cm.configPath();
    EXPECT_EQ(fs::path(cm.configPath()).filename(), "config.ocio");
    EXPECT_NE(cm.describe().find("bundled"), std::string::npos) << cm.describe();
    EXPECT_NE(cm.describe().find(cm.configPath()), std::string::npos);

    // Build tree first, then the installed layout.
    const auto c = bundledConfigCandidates("/opt/vdbp/bin/vdb_photon");
    ASSERT_EQ(c.size(), 2u);
    EXPECT_EQ(c[0], "/opt/vdbp/bin/share/vdb_photon/ocio/config.ocio");
    EXPECT_EQ(c[1], "/opt/vdbp/share/vdb_photon/ocio/config.ocio");
}

TEST(ColorManager, BundledConfigHasTheAcesNamesAndAliases) {
    const ColorManager cm = bundled();
    const std::pair<const char *, const char *> names[] = {
        {"ACEScg", "ACEScg"},
        {"lin_ap1", "ACEScg"},
        {"ACES2065-1", "ACES2065-1"},
        {"lin_ap0", "ACES2065-1"},
        {"Linear Rec.709 (sRGB)", "Linear Rec.709 (sRGB)"},
        {"lin_rec709", "Linear Rec.709 (sRGB)"},
        {"sRGB - Texture", "sRGB - Texture"},
        {"srgb_tx", "sRGB - Texture"},
        {"Raw", "Raw"},
        {"raw", "Raw"},
        {"CIE-XYZ-D65", "CIE-XYZ-D65"},
        // roles
        {"scene_linear", "ACEScg"},
        {"rendering", "ACEScg"},
        {"default", "ACEScg"},
        {"data", "Raw"},
        {"color_picking", "sRGB - Texture"},
        {"compositing_log", "ACEScct"},
        {"aces_interchange", "ACES2065-1"},
        {"cie_xyz_d65_interchange", "CIE-XYZ-D65"},
    };
    for (const auto &[alias, canonical] : names)
        EXPECT_EQ(cm.requireColorSpace(alias, "test"), canonical) << alias;

    EXPECT_EQ(cm.defaultDisplay(), "sRGB");
    EXPECT_EQ(cm.defaultView("sRGB"), "ACES 1.0 - SDR Video");
    for (const char *view : {"ACES 1.0 - SDR Video", "Un-tone-mapped", "Raw"})
        EXPECT_NO_THROW(cm.requireDisplayView("sRGB", view, "test")) << view;
    EXPECT_NE(errorOf([&] { cm.requireDisplayView("P3", "Raw", "--display"); }).find(
                  "--display: unknown display 'P3'"),
              std::string::npos);
    EXPECT_NE(errorOf([&] { cm.requireDisplayView("sRGB", "Filmic", "--view"); }).find(
                  "--view: display 'sRGB' has no view 'Filmic'"),
              std::string::npos);
    EXPECT_EQ(cm.requireRenderingSpace(kDefaultRenderingSpace, "test"), "ACEScg");
}

TEST(ColorManager, AConfigThatFailsToLoadIsAnErrorNamingThePath) {
    ScopedOcioEnv env(nullptr);
    const std::string missing = "/no/such/dir/config.ocio";
    std::string msg = errorOf([&] { ColorManager::load(missing, VDBP_BINARY); });
    EXPECT_TRUE(startsWith(msg, missing + ": cannot load OpenColorIO config: ")) << msg;

    const std::string broken = tempFile("broken.ocio", "ocio_profile_version: 2.1\nroles: [\n");
    msg = errorOf([&] { ColorManager::load(broken, VDBP_BINARY); });
    EXPECT_TRUE(startsWith(msg, broken + ": cannot load OpenColorIO config: ")) << msg;
    EXPECT_GT(msg.size(), broken.size() + 40) << "OpenColorIO's reason is missing: " << msg;

    // A role naming a missing colour space: loads, but fails validation.
    const std::string invalid = tempFile(
        "invalid.ocio", "ocio_profile_version: 2\nroles:\n  scene_linear: nope\n  default: nope\n"
                        "colorspaces:\n  - !<ColorSpace> {name: a}\n");
    msg = errorOf([&] { ColorManager::load(invalid, VDBP_BINARY); });
    EXPECT_TRUE(startsWith(msg, invalid + ": cannot load OpenColorIO config: ")) << msg;
    fs::remove(broken);
    fs::remove(invalid);
}

TEST(ColorManager, FlagThenEnvironmentThenBundledAndNeverAFallback) {
    const std::string path = bundled().configPath();
    const std::string copy = tempFile("copy.ocio", "");
    fs::copy_file(path, copy, fs::copy_options::overwrite_existing);
    {
        ScopedOcioEnv env(copy.c_str());
        const ColorManager fromEnv = ColorManager::load("", VDBP_BINARY);
        EXPECT_EQ(fromEnv.source(), ColorConfigSource::Environment);
        EXPECT_EQ(fromEnv.configPath(), copy);
        const ColorManager fromFlag = ColorManager::load(path, VDBP_BINARY);
        EXPECT_EQ(fromFlag.source(), ColorConfigSource::Flag);
        EXPECT_EQ(fromFlag.configPath(), path);
    }
    {
        ScopedOcioEnv env("/no/such/ocio.ocio");  // a bad $OCIO does not fall back to bundled
        const std::string msg = errorOf([&] { ColorManager::load("", VDBP_BINARY); });
        EXPECT_TRUE(startsWith(msg, "/no/such/ocio.ocio: cannot load OpenColorIO config"));
        EXPECT_NE(msg.find("$OCIO"), std::string::npos) << msg;
    }
    {
        ScopedOcioEnv env("");  // empty counts as unset
        EXPECT_EQ(ColorManager::load("", VDBP_BINARY).source(), ColorConfigSource::Bundled);
        const std::string msg =
            errorOf([&] { ColorManager::load("", "/nonexistent/bin/vdb_photon"); });
        EXPECT_TRUE(startsWith(msg, "no OpenColorIO config")) << msg;
    }
    fs::remove(copy);
}

TEST(ColorManager, RenderingSpaceMustBeSceneLinear) {
    const ColorManager cm = bundled();
    EXPECT_EQ(cm.requireRenderingSpace("lin_ap1", "--rendering-space"), "ACEScg");
    EXPECT_EQ(cm.requireRenderingSpace("lin_rec709", "--rendering-space"),
              "Linear Rec.709 (sRGB)");
    EXPECT_EQ(cm.requireRenderingSpace("ACES2065-1", "--rendering-space"), "ACES2065-1");
    const std::string where = "scene.json: color.rendering_space";
    auto msg = [&](const char *name) {
        return errorOf([&] { cm.requireRenderingSpace(name, where); });
    };
    EXPECT_TRUE(startsWith(msg("nope"), where + ": unknown colour space 'nope'"));
    EXPECT_NE(msg("nope").find("ACEScg"), std::string::npos) << "lists the known names";
    EXPECT_TRUE(startsWith(msg("srgb_tx"), where + ": colour space 'srgb_tx' cannot be"));
    EXPECT_NE(msg("srgb_tx").find("encoding is 'sdr-video'"), std::string::npos);
    EXPECT_NE(msg("ACEScct").find("encoding is 'log'"), std::string::npos);
    EXPECT_NE(msg("Raw").find("data"), std::string::npos);
    EXPECT_NE(msg("CIE-XYZ-D65").find("display-referred"), std::string::npos);
}

// A config that does not state encodings: linearity is checked numerically.
TEST(ColorManager, RenderingSpaceLinearityIsCheckedWithoutEncodings) {
    const std::string path = tempFile("noenc.ocio", R"(ocio_profile_version: 2
roles:
  scene_linear: lin
  default: lin
displays:
  sRGB:
    - !<View> {name: Raw, colorspace: lin}
colorspaces:
  - !<ColorSpace>
    name: lin
  - !<ColorSpace>
    name: curved
    to_scene_reference: !<ExponentTransform> {value: 2.2}
)");
    const ColorManager cm = ColorManager::fromFile(path);
    EXPECT_EQ(cm.requireRenderingSpace("lin", "x"), "lin");
    EXPECT_NE(errorOf([&] { cm.requireRenderingSpace("curved", "x"); }).find("not linear"),
              std::string::npos);
    // Neither XYZ nor ACES role: no chromaticities, and no XYZ matrix for blackbody.
    EXPECT_FALSE(cm.chromaticities("lin").has_value());
    EXPECT_NE(errorOf([&] { cm.xyzTo("lin"); }).find("aces_interchange"), std::string::npos);
    fs::remove(path);
}

// --output-colorspace: our conversion equals OpenColorIO's own processor applied directly.
TEST(ColorManager, ConvertImageMatchesOcioProcessor) {
    const ColorManager cm = bundled();
    Image img(5, 3);
    for (size_t i = 0; i < img.rgba.size(); ++i)
        img.rgba[i] = float(std::sin(0.7 * double(i))) * 3.0f + 1.0f;
    const size_t n = 15;
    for (const char *c : {"direct.R", "direct.G", "direct.B", "emission.R", "emission.G",
                          "emission.B", "depth.Z"}) {
        auto &v = img.aovs[c];
        v.resize(n);
        for (size_t i = 0; i < n; ++i) v[i] = float(i) * 0.3f + float(c[0]) * 0.01f;
    }
    const Image before = img;
    cm.convertImage(img, "ACEScg", "lin_rec709", {"emission"});

    auto cfg = OCIO::Config::CreateFromFile(cm.configPath().c_str());
    auto cpu = cfg->getProcessor("ACEScg", "Linear Rec.709 (sRGB)")->getDefaultCPUProcessor();
    for (size_t i = 0; i < n; ++i) {
        float want[3] = {before.rgba[i * 4], before.rgba[i * 4 + 1], before.rgba[i * 4 + 2]};
        cpu->applyRGB(want);
        for (int c = 0; c < 3; ++c) EXPECT_NEAR(img.rgba[i * 4 + c], want[c], 1e-5) << i;
        EXPECT_EQ(img.rgba[i * 4 + 3], before.rgba[i * 4 + 3]) << "alpha untouched";

        float d[3] = {before.aovs.at("direct.R")[i], before.aovs.at("direct.G")[i],
                      before.aovs.at("direct.B")[i]};
        cpu->applyRGB(d);
        EXPECT_NEAR(img.aovs.at("direct.R")[i], d[0], 1e-5);
        EXPECT_NEAR(img.aovs.at("direct.G")[i], d[1], 1e-5);
        EXPECT_NEAR(img.aovs.at("direct.B")[i], d[2], 1e-5);
    }
    EXPECT_EQ(img.aovs.at("depth.Z"), before.aovs.at("depth.Z"));
    EXPECT_EQ(img.aovs.at("emission.R"), before.aovs.at("emission.R")) << "kept on request";

    // The same space under two names: nothing changes.
    Image same = before;
    cm.convertImage(same, "lin_ap1", "ACEScg");
    EXPECT_EQ(same.rgba, before.rgba);
}

TEST(ColorManager, ChromaticitiesOfKnownSpaces) {
    const ColorManager cm = bundled();
    // ACEScg: AP1 primaries with the ACES white (0.32168, 0.33767), not D65.
    const auto ap1 = cm.chromaticities("ACEScg");
    ASSERT_TRUE(ap1.has_value());
    expectChromaticities(*ap1, {{0.713, 0.293}, {0.165, 0.830}, {0.128, 0.044}, {0.32168, 0.33767}},
                         1e-4);
    const auto rec709 = cm.chromaticities("lin_rec709");
    ASSERT_TRUE(rec709.has_value());
    expectChromaticities(*rec709, {{0.64, 0.33}, {0.30, 0.60}, {0.15, 0.06}, {0.3127, 0.3290}},
                         1e-4);
    const auto ap0 = cm.chromaticities("ACES2065-1");
    ASSERT_TRUE(ap0.has_value());
    expectChromaticities(*ap0, kChromaticitiesAp0, 1e-4);
    // An encoded space has the primaries of its linear form.
    const auto tx = cm.chromaticities("srgb_tx");
    ASSERT_TRUE(tx.has_value());
    expectChromaticities(*tx, kChromaticitiesRec709, 1e-4);
    // XYZ is its own "RGB".
    const auto xyz = cm.chromaticities("CIE-XYZ-D65");
    ASSERT_TRUE(xyz.has_value());
    expectChromaticities(*xyz, {{1, 0}, {0, 1}, {0, 0}, {1.0 / 3, 1.0 / 3}}, 1e-6);
    EXPECT_FALSE(cm.chromaticities("Raw").has_value());
}

// The hand-copied matrices of the OCIO-free path equal what the bundled config computes, and
// both are the matrices of the chromaticities an EXR in that space states.
TEST(ColorManager, XyzMatricesMatchTheDefaultPath) {
    const ColorManager cm = bundled();
    EXPECT_LT(cm.xyzTo("ACEScg").maxAbsDiff(kXyzToAcescg), 1e-5);
    EXPECT_LT(cm.xyzTo("lin_rec709").maxAbsDiff(kXyzToRec709), 1e-5);
    for (const char *space : {"ACEScg", "lin_rec709", "ACES2065-1"}) {
        const auto c = cm.chromaticities(space);
        ASSERT_TRUE(c.has_value()) << space;
        EXPECT_LT((cm.xyzTo(space) * rgbToXyzMatrix(*c)).maxAbsDiff(Mat3::identity()), 1e-9) << space;
    }
    // ACEScg's own white (not D65) is its grey: no adaptation on the way from XYZ.
    const RGB aces{kWhiteAces.x / kWhiteAces.y, 1.0, (1 - kWhiteAces.x - kWhiteAces.y) / kWhiteAces.y};
    const RGB g = cm.xyzTo("ACEScg") * aces;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(g[c], 1.0, 1e-9);
    EXPECT_NE(errorOf([&] { cm.xyzTo("ACEScct"); }).find("not linear"), std::string::npos);
}

TEST(ColorManager, DisplayPreviewMatchesOcioDisplayView) {
    const ColorManager cm = bundled();
    Image img(4, 1);
    const float v[4] = {0.0f, 0.18f, 1.0f, 8.0f};
    for (int x = 0; x < 4; ++x) {
        float *p = img.pixel(x, 0);
        p[0] = v[x];
        p[1] = v[x] * 0.5f;
        p[2] = v[x] * 0.25f;
        p[3] = 1.0f;
    }
    const auto bytes = cm.toDisplay8(img, "ACEScg", "sRGB", "ACES 1.0 - SDR Video", 1.0);
    ASSERT_EQ(bytes.size(), 12u);
    auto cfg = OCIO::Config::CreateFromFile(cm.configPath().c_str());
    auto cpu = cfg->getProcessor("ACEScg", "sRGB", "ACES 1.0 - SDR Video",
                                 OCIO::TRANSFORM_DIR_FORWARD)
                   ->getDefaultCPUProcessor();
    for (int x = 0; x < 4; ++x) {
        float want[3] = {v[x] * 2.0f, v[x], v[x] * 0.5f};  // exposure +1
        cpu->applyRGB(want);
        for (int c = 0; c < 3; ++c)
            EXPECT_EQ(int(bytes[x * 3 + c]),
                      int(std::lround(std::clamp(want[c], 0.0f, 1.0f) * 255.0f)))
                << x << " " << c;
    }
    EXPECT_EQ(bytes[0], 0);
    // Mid grey lands mid-screen through the ACES tone curve, not at sRGB(0.36) = 161.
    Image midGrey(1, 1);
    for (int c = 0; c < 3; ++c) midGrey.rgba[c] = 0.18f;
    const auto grey = cm.toDisplay8(midGrey, "ACEScg", "sRGB", "ACES 1.0 - SDR Video");
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(int(grey[c]), 91, 2);
    // Raw passes the values through, clamped.
    const auto raw = cm.toDisplay8(img, "ACEScg", "sRGB", "Raw");
    EXPECT_EQ(raw[6], 255);
    EXPECT_EQ(raw[3], std::lround(0.18f * 255.0f));
}
