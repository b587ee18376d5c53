// vdb_photon — colour management through OpenColorIO: choosing the config, the rendering space,
// converting finished images, EXR chromaticities and display-referred previews.
//
// Lifecycle (see docs/color.md):
//   load (--ocio, $OCIO or the bundled config) → requireRenderingSpace / requireColorSpace /
//   requireDisplayView on the user's names (before rendering) → xyzTo(rendering) for blackbody
//   tables → render → convertImage(rendering → output) → chromaticities(output) for the EXR
//   header → toDisplay8(...) for the preview.
//
// Thread safety: a loaded ColorManager is immutable; every const method may be called from any
// thread (OpenColorIO configs and processors are thread-safe). No method is meant for per-sample
// code: each builds or looks up an OpenColorIO processor.
#pragma once

#include "color/mat3.h"
#include "film/image.h"

#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace vdbp {

/// Where the OpenColorIO config came from.
enum class ColorConfigSource {
    Flag,         ///< --ocio PATH
    Environment,  ///< $OCIO
    Bundled,      ///< <exe_dir>/share/vdb_photon/ocio/config.ocio or <exe_dir>/../share/...
};

/// The bundled config's name of vdb_photon's default rendering space.
constexpr const char *kDefaultRenderingSpace = "ACEScg";

/// @brief Candidate paths of the bundled config for the executable at @p exePath ("" →
/// /proc/self/exe): <exe_dir>/share/vdb_photon/ocio/config.ocio (build tree), then
/// <exe_dir>/../share/vdb_photon/ocio/config.ocio (installed).
std::vector<std::string> bundledConfigCandidates(const std::string &exePath = "");

class ColorManager {
public:
    /// @brief Loads the config named by @p ocioFlag (the --ocio value, "" if none), else by
    /// $OCIO (unset or empty: ignored), else the bundled config found from @p exePath
    /// ("" → /proc/self/exe; pass argv[0] only if you must, it is resolved to a real path).
    /// @throw vdbp::Error(kExitBadInput, "<path>: cannot load OpenColorIO config: <reason>")
    ///        when the chosen file fails to load or validate — never falls back to another;
    ///        Error(kExitBadInput, "no OpenColorIO config: ...") when nothing is named and the
    ///        bundled config is missing.
    static ColorManager load(const std::string &ocioFlag, const std::string &exePath);

    /// Loads exactly @p path (what load() does once it has chosen). @throw as load().
    static ColorManager fromFile(const std::string &path,
                                 ColorConfigSource source = ColorConfigSource::Flag);

    /// Absolute path of the config file (for metadata).
    const std::string &configPath() const;
    ColorConfigSource source() const;
    /// The config's `name:` field ("" when it has none).
    std::string configName() const;
    /// One line for -v: "OpenColorIO 2.1.2 config '<path>' (from --ocio|$OCIO|bundled ...)".
    std::string describe() const;

    /// @brief Resolves @p name (a colour space name, alias or role) and checks it can be the
    /// rendering space: it exists, is scene-referred, not data, its encoding (when the config
    /// gives one) is "scene-linear", and its transform to scene_linear is numerically linear.
    /// @return the canonical colour space name (e.g. "lin_ap1" → "ACEScg").
    /// @throw vdbp::Error(kExitBadInput, "<where>: ...") naming @p name otherwise; @p where is
    ///        the flag or key path ("--rendering-space", "scene.json: color.rendering_space").
    std::string requireRenderingSpace(const std::string &name, const std::string &where) const;

    /// Resolves @p name (name, alias or role) to the canonical name of any colour space.
    /// @throw vdbp::Error(kExitBadInput, "<where>: unknown colour space '<name>' ...").
    std::string requireColorSpace(const std::string &name, const std::string &where) const;

    /// The config's default display and that display's default view (bundled config: "sRGB",
    /// "ACES 1.0 - SDR Video").
    std::string defaultDisplay() const;
    std::string defaultView(const std::string &display) const;
    /// @throw vdbp::Error(kExitBadInput, "<where>: ...") when the display or view is unknown.
    void requireDisplayView(const std::string &display, const std::string &view,
                            const std::string &where) const;

    /// All colour space names (scene- and display-referred), for messages and `info`.
    std::vector<std::string> colorSpaceNames() const;

    /// @brief Converts the colour of @p img in place from colour space @p from to @p to through
    /// OpenColorIO's CPU processor: the beauty RGB and every AOV triple `X.R`, `X.G`, `X.B`
    /// (except layers X listed in @p keepLayers). Alpha and all other channels (`depth.Z`, ...)
    /// are untouched. Nothing happens when both names resolve to the same space.
    /// @throw vdbp::Error(kExitBadInput) for unknown names, Error(kExitRenderFailure) when
    ///        OpenColorIO fails.
    void convertImage(Image &img, const std::string &from, const std::string &to,
                      const std::set<std::string> &keepLayers = {}) const;

    /// @brief Chromaticities (primaries and white, CIE xy) of colour space @p space, derived
    /// through the config: the space's primaries are taken to CIE XYZ (D65) by OpenColorIO,
    /// and when they match a known space (ACES AP0, AP1, Rec.709, Rec.2020, P3-D65) to 2e-4 the
    /// known values with that space's own white are returned (OpenColorIO's XYZ is Bradford
    /// adapted to D65, which hides e.g. ACEScg's ACES white). Other spaces get the derived
    /// primaries and the D65 white. std::nullopt for data spaces, or when the config has no
    /// way to reach CIE XYZ (no `cie_xyz_d65_interchange` or `aces_interchange` role).
    std::optional<Chromaticities> chromaticities(const std::string &space) const;

    /// @brief The matrix CIE XYZ → linear RGB of @p space for emission given as a spectrum
    /// (BlackbodyTable): the inverse of the RGB → XYZ matrix of chromaticities(@p space), the
    /// primaries and white the EXR's `chromaticities` attribute states, so that a reader decoding
    /// the pixels by them recovers the spectrum's own xy. For a known space that is its primaries
    /// and white without adaptation (ACEScg: XYZ of the ACES white → (1, 1, 1)); for any other it
    /// is the config's processor to `cie_xyz_d65_interchange`, probed.
    /// @throw vdbp::Error(kExitBadInput, "<config>: ...") when the space is not linear or the
    ///        config has neither a `cie_xyz_d65_interchange` nor an `aces_interchange` role.
    Mat3 xyzTo(const std::string &space) const;

    /// @brief Display-referred 8-bit RGB of @p img (3 bytes per pixel, row-major from the top
    /// left): beauty RGB in colour space @p from, times 2^@p exposure, through OpenColorIO's
    /// display/view transform, clamped to [0, 1] and rounded. Alpha and AOVs are ignored;
    /// NaN becomes 0. Feed the result to writePng().
    /// @throw vdbp::Error(kExitBadInput) for unknown names.
    std::vector<uint8_t> toDisplay8(const Image &img, const std::string &from,
                                    const std::string &display, const std::string &view,
                                    double exposure = 0.0) const;

    struct Impl;

private:
    explicit ColorManager(std::shared_ptr<const Impl> impl) : impl_(std::move(impl)) {}
    std::shared_ptr<const Impl> impl_;
};

}  // namespace vdbp
