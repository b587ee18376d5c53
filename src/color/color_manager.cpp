// vdb_photon — colour management through OpenColorIO (see color_manager.h).
#include "color/color_manager.h"

#include "core/error.h"

#include <OpenColorIO/OpenColorIO.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

namespace OCIO = OCIO_NAMESPACE;
namespace fs = std::filesystem;

namespace vdbp {

struct ColorManager::Impl {
    OCIO::ConstConfigRcPtr config;
    std::string path;
    ColorConfigSource source = ColorConfigSource::Bundled;
};

namespace {

constexpr const char *kXyzRole = "cie_xyz_d65_interchange";
constexpr const char *kAcesRole = "aces_interchange";

const char *sourceText(ColorConfigSource s) {
    switch (s) {
    case ColorConfigSource::Flag: return "--ocio";
    case ColorConfigSource::Environment: return "$OCIO";
    case ColorConfigSource::Bundled: return "the bundled config";
    }
    return "";
}

std::string joinNames(const std::vector<std::string> &names) {
    std::string s;
    for (const auto &n : names) s += (s.empty() ? "" : ", ") + n;
    return s;
}

/// A CPU processor applied to one pixel.
RGB applyOne(const OCIO::ConstCPUProcessorRcPtr &cpu, const RGB &c) {
    float v[3] = {float(c.r), float(c.g), float(c.b)};
    cpu->applyRGB(v);
    return {v[0], v[1], v[2]};
}

/// @brief The affine probe of a processor: columns p(e_i) − p(0). For a matrix these are its
/// columns; for one curve shared by the channels followed by a matrix they are the matrix
/// columns times a common factor (enough for chromaticities).
Mat3 probeColumns(const OCIO::ConstCPUProcessorRcPtr &cpu, RGB *offset = nullptr) {
    const RGB zero = applyOne(cpu, RGB(0.0));
    if (offset) *offset = zero;
    return Mat3::fromColumns(applyOne(cpu, {1, 0, 0}) - zero, applyOne(cpu, {0, 1, 0}) - zero,
                             applyOne(cpu, {0, 0, 1}) - zero);
}

/// True when @p cpu is (to float precision) the linear map @p m.
bool isLinear(const OCIO::ConstCPUProcessorRcPtr &cpu, const Mat3 &m, const RGB &offset) {
    const RGB probes[] = {{0.18, 0.02, 0.9}, {3.0, 7.0, 0.5}, {0.001, 0.004, 0.0025},
                          {40.0, 12.0, 90.0}};
    for (int c = 0; c < 3; ++c)
        if (std::abs(offset[c]) > 1e-6) return false;
    for (const RGB &v : probes) {
        const RGB got = applyOne(cpu, v), want = m * v;
        const double scale = std::max({std::abs(want.r), std::abs(want.g), std::abs(want.b), 1.0});
        for (int c = 0; c < 3; ++c)
            if (std::abs(got[c] - want[c]) > 1e-4 * scale) return false;
    }
    return true;
}

/// Chromaticities of the columns of an RGB → XYZ map.
Chromaticities chromaticitiesOfColumns(const Mat3 &m) {
    return {xyOf(m.column(0)), xyOf(m.column(1)), xyOf(m.column(2)),
            xyOf(m.column(0) + m.column(1) + m.column(2))};
}

double maxXyDiff(const Chromaticities &a, const Chromaticities &b) {
    double d = 0;
    for (auto [p, q] : {std::pair{a.red, b.red}, {a.green, b.green}, {a.blue, b.blue},
                        {a.white, b.white}})
        d = std::max({d, std::abs(p.x - q.x), std::abs(p.y - q.y)});
    return d;
}

/// Wraps an OpenColorIO failure (processor creation, bad transform) with what we were doing.
template <class F> auto ocioCall(const std::string &what, F &&f) -> decltype(f()) {
    try {
        return f();
    } catch (const OCIO::Exception &e) {
        throw Error(kExitBadInput, what + ": " + e.what());
    }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Choosing and loading the config
// ---------------------------------------------------------------------------------------------

std::vector<std::string> bundledConfigCandidates(const std::string &exePath) {
    std::error_code ec;
    fs::path exe = exePath.empty() ? fs::read_symlink("/proc/self/exe", ec)
                                   : fs::weakly_canonical(fs::absolute(exePath, ec), ec);
    if (exe.empty()) return {};
    const fs::path dir = exe.parent_path();
    const fs::path rel = fs::path("share") / "vdb_photon" / "ocio" / "config.ocio";
    return {(dir / rel).string(), (dir.parent_path() / rel).string()};
}

ColorManager ColorManager::load(const std::string &ocioFlag, const std::string &exePath) {
    if (!ocioFlag.empty()) return fromFile(ocioFlag, ColorConfigSource::Flag);
    const char *env = std::getenv("OCIO");
    if (env && *env) return fromFile(env, ColorConfigSource::Environment);
    const std::vector<std::string> candidates = bundledConfigCandidates(exePath);
    for (const std::string &c : candidates) {
        std::error_code ec;
        if (fs::is_regular_file(c, ec)) return fromFile(c, ColorConfigSource::Bundled);
    }
    throw Error(kExitBadInput,
                "no OpenColorIO config: --ocio is not given, $OCIO is not set, and the bundled "
                "config is missing (looked for " +
                    (candidates.empty() ? std::string("it beside the executable")
                                        : joinNames(candidates)) +
                    ")");
}

ColorManager ColorManager::fromFile(const std::string &path, ColorConfigSource source) {
    auto impl = std::make_shared<Impl>();
    impl->source = source;
    std::error_code ec;
    const fs::path abs = fs::absolute(path, ec);
    impl->path = ec ? path : abs.lexically_normal().string();
    const std::string prefix = path + ": cannot load OpenColorIO config: ";
    const std::string from = source == ColorConfigSource::Bundled
                                 ? " (the bundled config)"
                                 : std::string(" (named by ") + sourceText(source) + ")";
    if (!fs::exists(path, ec)) throw Error(kExitBadInput, prefix + "no such file" + from);
    if (fs::is_directory(path, ec))
        throw Error(kExitBadInput, prefix + "is a directory, not a .ocio file" + from);
    try {
        OCIO::ConstConfigRcPtr config = OCIO::Config::CreateFromFile(path.c_str());
        config->validate();
        impl->config = config;
    } catch (const OCIO::Exception &e) {
        throw Error(kExitBadInput, prefix + e.what() + from);
    }
    return ColorManager(std::move(impl));
}

const std::string &ColorManager::configPath() const { return impl_->path; }
ColorConfigSource ColorManager::source() const { return impl_->source; }
std::string ColorManager::configName() const { return impl_->config->getName(); }

std::string ColorManager::describe() const {
    std::string s = std::string("OpenColorIO ") + OCIO::GetVersion() + " config '" + impl_->path +
                    "'";
    if (!configName().empty()) s += " (" + configName() + ")";
    switch (impl_->source) {
    case ColorConfigSource::Flag: s += ", from --ocio"; break;
    case ColorConfigSource::Environment: s += ", from $OCIO"; break;
    case ColorConfigSource::Bundled: s += ", bundled (neither --ocio nor $OCIO given)"; break;
    }
    return s;
}

// ---------------------------------------------------------------------------------------------
// Names
// ---------------------------------------------------------------------------------------------

std::vector<std::string> ColorManager::colorSpaceNames() const {
    std::vector<std::string> names;
    const auto &cfg = impl_->config;
    const int n = cfg->getNumColorSpaces(OCIO::SEARCH_REFERENCE_SPACE_ALL, OCIO::COLORSPACE_ALL);
    for (int i = 0; i < n; ++i)
        names.push_back(cfg->getColorSpaceNameByIndex(OCIO::SEARCH_REFERENCE_SPACE_ALL,
                                                      OCIO::COLORSPACE_ALL, i));
    return names;
}

std::string ColorManager::requireColorSpace(const std::string &name,
                                            const std::string &where) const {
    OCIO::ConstColorSpaceRcPtr cs = impl_->config->getColorSpace(name.c_str());
    if (!cs)
        throw Error(kExitBadInput, where + ": unknown colour space '" + name +
                                       "' in OpenColorIO config '" + impl_->path +
                                       "' (known: " + joinNames(colorSpaceNames()) + ")");
    return cs->getName();
}

std::string ColorManager::requireRenderingSpace(const std::string &name,
                                                const std::string &where) const {
    const std::string canonical = requireColorSpace(name, where);
    const auto &cfg = impl_->config;
    OCIO::ConstColorSpaceRcPtr cs = cfg->getColorSpace(canonical.c_str());
    const std::string bad = where + ": colour space '" + name + "' cannot be the rendering space: ";
    if (cs->isData()) throw Error(kExitBadInput, bad + "it holds data, not colour");
    if (cs->getReferenceSpaceType() == OCIO::REFERENCE_SPACE_DISPLAY)
        throw Error(kExitBadInput, bad + "it is display-referred; it must be scene-linear");
    std::string encoding = cs->getEncoding();
    std::transform(encoding.begin(), encoding.end(), encoding.begin(), ::tolower);
    if (!encoding.empty() && encoding != "scene-linear")
        throw Error(kExitBadInput,
                    bad + "its encoding is '" + encoding + "'; it must be scene-linear");

    // The config may not state encodings: check linearity against scene_linear numerically.
    if (cfg->hasRole(OCIO::ROLE_SCENE_LINEAR)) {
        auto cpu = ocioCall(bad.substr(0, bad.size() - 2), [&] {
            return cfg->getProcessor(canonical.c_str(), OCIO::ROLE_SCENE_LINEAR)
                ->getDefaultCPUProcessor();
        });
        RGB offset;
        const Mat3 m = probeColumns(cpu, &offset);
        if (!isLinear(cpu, m, offset))
            throw Error(kExitBadInput, bad + "its values are not linear in the scene_linear "
                                             "role's space; it must be scene-linear");
    }
    return canonical;
}

std::string ColorManager::defaultDisplay() const { return impl_->config->getDefaultDisplay(); }

std::string ColorManager::defaultView(const std::string &display) const {
    return impl_->config->getDefaultView(display.c_str());
}

void ColorManager::requireDisplayView(const std::string &display, const std::string &view,
                                      const std::string &where) const {
    const auto &cfg = impl_->config;
    std::vector<std::string> displays, views;
    for (int i = 0; i < cfg->getNumDisplays(); ++i) displays.push_back(cfg->getDisplay(i));
    if (std::find(displays.begin(), displays.end(), display) == displays.end())
        throw Error(kExitBadInput, where + ": unknown display '" + display +
                                       "' in OpenColorIO config '" + impl_->path +
                                       "' (known: " + joinNames(displays) + ")");
    for (int i = 0; i < cfg->getNumViews(display.c_str()); ++i)
        views.push_back(cfg->getView(display.c_str(), i));
    if (std::find(views.begin(), views.end(), view) == views.end())
        throw Error(kExitBadInput, where + ": display '" + display + "' has no view '" + view +
                                       "' (known: " + joinNames(views) + ")");
}

// ---------------------------------------------------------------------------------------------
// Pixels
// ---------------------------------------------------------------------------------------------

namespace {

/// Throws Error(kExitRenderFailure) when the RGBA buffer of @p img is not width*height*4.
void checkRgba(const Image &img, const char *what) {
    if (img.rgba.size() != size_t(std::max(img.width, 0)) * size_t(std::max(img.height, 0)) * 4)
        throw Error(kExitRenderFailure, std::string(what) + ": internal error: the RGBA buffer "
                                                            "does not match the image size");
}

/// Applies @p cpu to @p n RGB triples spaced @p strideFloats apart, in place.
void applyStrided(const OCIO::ConstCPUProcessorRcPtr &cpu, float *data, long width, long height,
                  long strideFloats) {
    OCIO::PackedImageDesc desc(data, width, height, OCIO::CHANNEL_ORDERING_RGB,
                               OCIO::BIT_DEPTH_F32, sizeof(float), strideFloats * sizeof(float),
                               strideFloats * sizeof(float) * width);
    cpu->apply(desc);
}

}  // namespace

void ColorManager::convertImage(Image &img, const std::string &from, const std::string &to,
                                const std::set<std::string> &keepLayers) const {
    checkRgba(img, "colour conversion");
    const std::string src = requireColorSpace(from, "colour conversion source");
    const std::string dst = requireColorSpace(to, "colour conversion target");
    if (src == dst || img.width <= 0 || img.height <= 0) return;
    const std::string what = "cannot convert from '" + src + "' to '" + dst + "'";
    auto cpu = ocioCall(what, [&] {
        return impl_->config->getProcessor(src.c_str(), dst.c_str())->getDefaultCPUProcessor();
    });
    try {
        // Beauty: RGB of the interleaved RGBA buffer; alpha is skipped by the stride.
        applyStrided(cpu, img.rgba.data(), img.width, img.height, 4);

        // AOV triples X.R, X.G, X.B: gathered into one interleaved buffer, converted, scattered.
        const size_t n = size_t(img.width) * size_t(img.height);
        std::vector<float> rgb(n * 3);
        for (const auto &entry : img.aovs) {
            const std::string &name = entry.first;
            if (name.size() < 3 || name.compare(name.size() - 2, 2, ".R") != 0) continue;
            const std::string layer = name.substr(0, name.size() - 2);
            if (keepLayers.count(layer)) continue;
            auto g = img.aovs.find(layer + ".G"), b = img.aovs.find(layer + ".B");
            if (g == img.aovs.end() || b == img.aovs.end()) continue;
            std::vector<float> *planes[3] = {&img.aovs[name], &g->second, &b->second};
            if (planes[0]->size() != n || planes[1]->size() != n || planes[2]->size() != n)
                throw Error(kExitRenderFailure, "AOV layer '" + layer + "' is not " +
                                                    std::to_string(img.width) + "x" +
                                                    std::to_string(img.height));
            for (size_t i = 0; i < n; ++i)
                for (int c = 0; c < 3; ++c) rgb[i * 3 + c] = (*planes[c])[i];
            applyStrided(cpu, rgb.data(), img.width, img.height, 3);
            for (size_t i = 0; i < n; ++i)
                for (int c = 0; c < 3; ++c) (*planes[c])[i] = rgb[i * 3 + c];
        }
    } catch (const OCIO::Exception &e) {
        throw Error(kExitRenderFailure, what + ": " + e.what());
    }
}

std::vector<uint8_t> ColorManager::toDisplay8(const Image &img, const std::string &from,
                                              const std::string &display, const std::string &view,
                                              double exposure) const {
    checkRgba(img, "preview");
    const std::string src = requireColorSpace(from, "preview source");
    requireDisplayView(display, view, "preview");
    auto cpu = ocioCall("cannot make the preview transform", [&] {
        return impl_->config
            ->getProcessor(src.c_str(), display.c_str(), view.c_str(), OCIO::TRANSFORM_DIR_FORWARD)
            ->getDefaultCPUProcessor();
    });
    const size_t n = size_t(std::max(img.width, 0)) * size_t(std::max(img.height, 0));
    if (n == 0) return {};
    const float gain = float(std::exp2(exposure));
    std::vector<float> rgb(n * 3);
    for (size_t i = 0; i < n; ++i)
        for (int c = 0; c < 3; ++c) rgb[i * 3 + c] = img.rgba[i * 4 + c] * gain;
    ocioCall("cannot apply the preview transform",
             [&] { applyStrided(cpu, rgb.data(), img.width, img.height, 3); });
    std::vector<uint8_t> out(n * 3);
    for (size_t i = 0; i < out.size(); ++i) {
        const float v = std::isnan(rgb[i]) ? 0.0f : std::clamp(rgb[i], 0.0f, 1.0f);
        out[i] = uint8_t(std::lround(v * 255.0f));
    }
    return out;
}

// ---------------------------------------------------------------------------------------------
// Primaries
// ---------------------------------------------------------------------------------------------

namespace {

/// Processor colour space @p space → CIE XYZ (D65), or nullptr when the config cannot say.
OCIO::ConstProcessorRcPtr toXyzProcessor(const OCIO::ConstConfigRcPtr &cfg,
                                         const std::string &space) {
    if (cfg->hasRole(kXyzRole)) return cfg->getProcessor(space.c_str(), kXyzRole);
    if (!cfg->hasRole(kAcesRole)) return nullptr;
    auto group = OCIO::GroupTransform::Create();
    auto toAces = OCIO::ColorSpaceTransform::Create();
    toAces->setSrc(space.c_str());
    toAces->setDst(kAcesRole);
    group->appendTransform(toAces);
    auto toXyz = OCIO::BuiltinTransform::Create();
    toXyz->setStyle("UTILITY - ACES-AP0_to_CIE-XYZ-D65_BFD");
    group->appendTransform(toXyz);
    return cfg->getProcessor(group);
}

/// The known space (ACES AP0, AP1, Rec.709, Rec.2020, P3-D65) whose primaries, Bradford adapted
/// to D65 as OpenColorIO's XYZ is, are @p derived (to 2e-4 in xy); std::nullopt otherwise.
std::optional<Chromaticities> knownSpaceOf(const Chromaticities &derived) {
    for (const Chromaticities &known : {kChromaticitiesAp1, kChromaticitiesAp0,
                                        kChromaticitiesRec709, kChromaticitiesRec2020,
                                        kChromaticitiesP3D65}) {
        const Mat3 adapted = bradfordAdaptation(known.white, kWhiteD65) * rgbToXyzMatrix(known);
        if (maxXyDiff(chromaticitiesOfColumns(adapted), derived) < 2e-4) return known;
    }
    return std::nullopt;
}

}  // namespace

std::optional<Chromaticities> ColorManager::chromaticities(const std::string &space) const {
    const std::string canonical = requireColorSpace(space, "chromaticities");
    const auto &cfg = impl_->config;
    if (cfg->getColorSpace(canonical.c_str())->isData()) return std::nullopt;
    auto proc = ocioCall("colour space '" + canonical + "'",
                         [&] { return toXyzProcessor(cfg, canonical); });
    if (!proc) return std::nullopt;
    const Mat3 m = probeColumns(proc->getDefaultCPUProcessor());
    for (int c = 0; c < 3; ++c) {
        const RGB col = m.column(c);
        if (!(std::abs(col.r + col.g + col.b) > 1e-9)) return std::nullopt;
    }
    const Chromaticities derived = chromaticitiesOfColumns(m);
    // OpenColorIO's XYZ is adapted to D65: recognise known spaces and restore their own white.
    return knownSpaceOf(derived).value_or(derived);
}

Mat3 ColorManager::xyzTo(const std::string &space) const {
    const std::string canonical = requireColorSpace(space, "blackbody colour space");
    const auto &cfg = impl_->config;
    const std::string where = impl_->path + ": colour space '" + canonical + "'";
    auto proc = ocioCall(where, [&] { return toXyzProcessor(cfg, canonical); });
    if (!proc)
        throw Error(kExitBadInput, impl_->path + ": cannot convert CIE XYZ to '" + canonical +
                                       "': the config has neither a '" + kXyzRole +
                                       "' nor an '" + kAcesRole + "' role");
    auto cpu = proc->getDefaultCPUProcessor();
    RGB offset;
    const Mat3 m = probeColumns(cpu, &offset);
    if (!isLinear(cpu, m, offset) || !(std::abs(m.determinant()) > 1e-12))
        throw Error(kExitBadInput, where + " is not linear in CIE XYZ; blackbody emission needs "
                                           "a scene-linear rendering space");
    // A known space by its own primaries and white, without the config's adaptation to D65: the
    // matrix of the `chromaticities` the EXR carries, so a reader that decodes the pixels by them
    // gets the blackbody's own xy (ACEScg's white is not D65: through the adapted matrix a
    // 3000 K blackbody read back 0.0075 off the locus). Any other space: the config's matrix,
    // which its derived chromaticities (with the D65 white) describe exactly.
    if (const auto known = knownSpaceOf(chromaticitiesOfColumns(m)))
        return rgbToXyzMatrix(*known).inverse();
    return m.inverse();
}

}  // namespace vdbp
