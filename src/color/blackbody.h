// vdb_photon — blackbody emission colour and intensity.
//
// Planck's law B(λ, T) integrated against the CIE 1931 2° colour matching functions (tabulated
// 360–830 nm every 1 nm, cie1931_cmf.h) gives CIE XYZ; a matrix takes XYZ to the rendering
// space by its own primaries and white (ColorManager::xyzTo(), or the fixed Rec.709 / ACEScg
// matrices of mat3.h), the ones the EXR's `chromaticities` attribute states.
//
// | option     | type   | default   | units / meaning                                           |
// |------------|--------|-----------|-----------------------------------------------------------|
// | intensity  | enum   | normalized| "normalized": luminance Y = 1 (colour only, as pbrt-v4);  |
// |            |        |           | "physical": Y = ∫ B(λ,T) ȳ(λ) dλ in W·sr⁻¹·m⁻²             |
// | cutoff_k   | double | 500       | kelvin; emission is exactly 0 below (and at NaN)          |
// | xyzToRgb   | Mat3   | Rec.709   | CIE XYZ → rendering-space RGB                             |
//
// B(λ, T) = c1 / (π λ⁵ (exp(c2 / (λ T)) − 1)) in W·sr⁻¹·m⁻²·nm⁻¹ with CIE 15:2004's c1 =
// 3.741771e-16 W·m², c2 = 1.4388e-2 m·K; X, Y, Z = Σ B x̄, ȳ, z̄ · 1 nm. Physical Y times 683 lm/W
// is luminance in cd·m⁻². See docs/color.md.
//
// Thread safety: a constructed BlackbodyTable is immutable; lookups are safe from any thread.
#pragma once

#include "color/mat3.h"
#include "core/math.h"

#include <optional>
#include <string>
#include <vector>

namespace vdbp {

/// Default emission cutoff (kelvin): no emission below it.
constexpr double kBlackbodyCutoffK = 500.0;

/// How the emitted radiance of a blackbody is scaled.
enum class BlackbodyIntensity {
    Normalized,  ///< colour only: CIE Y = 1 (then times the emission `scale`)
    Physical,    ///< spectral radiance integrated: Y = ∫ B ȳ dλ [W·sr⁻¹·m⁻²]
};

/// "normalized" / "physical" → the mode; std::nullopt for anything else.
std::optional<BlackbodyIntensity> parseBlackbodyIntensity(const std::string &name);
/// The scene-file spelling of @p mode.
const char *toString(BlackbodyIntensity mode);

/// @brief CIE 1931 XYZ (X, Y, Z in r, g, b) of a blackbody at @p kelvin: Planck's law summed
/// against the tabulated CMFs, 360–830 nm, 1 nm; units W·sr⁻¹·m⁻². No cutoff; 0 for T <= 0.
RGB blackbodyXyz(double kelvin);

/// CIE xy chromaticity of a blackbody at @p kelvin (the Planckian locus).
Xy blackbodyChromaticity(double kelvin);

/// @brief Blackbody emission in a chosen RGB space, precomputed for cheap lookups in hot loops.
///
/// The table covers [cutoff, 40000 K] every 5 K: it stores the normalised colour and log Y and
/// interpolates both linearly (relative error < 0.2 % in physical mode at 500 K, far less above).
/// Above 40000 K the 40000 K value is returned. Negative RGB components (temperatures whose
/// colour lies outside the target gamut, e.g. below ~1900 K in Rec.709) are clipped to 0.
class BlackbodyTable {
public:
    struct Options {
        Mat3 xyzToRgb = kXyzToRec709;  ///< CIE XYZ → target RGB
        BlackbodyIntensity intensity = BlackbodyIntensity::Normalized;
        double cutoffK = kBlackbodyCutoffK;  ///< > 0 and < 40000
    };

    /// Linear Rec.709, normalised, 500 K cutoff (the pre-OCIO behaviour).
    BlackbodyTable();
    /// @throw vdbp::Error(kExitBadInput) when options.cutoffK is not in (0, 40000).
    explicit BlackbodyTable(const Options &options);

    /// Emitted RGB at @p kelvin by table lookup; 0 below the cutoff or for NaN.
    RGB operator()(double kelvin) const;
    /// The same, computed exactly (slow: used to fill the table, and by tests).
    RGB evaluate(double kelvin) const;

    const Options &options() const { return options_; }

    static constexpr double kMaxK = 40000.0, kStepK = 5.0;

private:
    struct Entry {
        RGB rgb;      ///< target RGB of the blackbody with Y = 1, clipped at 0
        double logY;  ///< ln Y of blackbodyXyz (physical mode only)
    };
    Options options_;
    std::vector<Entry> table_;
};

/// The default table (Rec.709, normalised, 500 K), built on first use.
const BlackbodyTable &blackbody();

}  // namespace vdbp
