// vdb_photon — CIE xy chromaticities, the colour matrices made from them (core/mat3.h's Mat3)
// and the fixed matrices of the default (OpenColorIO-free) colour path.
#pragma once

#include "core/mat3.h"
#include "core/math.h"

namespace vdbp {

/// A CIE 1931 xy chromaticity.
struct Xy {
    double x = 0, y = 0;
};

/// xy of tristimulus @p XYZ (stored in an RGB as X, Y, Z); (0, 0) for black.
inline Xy xyOf(const RGB &XYZ) {
    const double s = XYZ.r + XYZ.g + XYZ.b;
    if (!(std::abs(s) > 0)) return {};
    return {XYZ.r / s, XYZ.g / s};
}

/// @brief The primaries and white point of an RGB colour space, as the OpenEXR
/// `chromaticities` attribute stores them.
struct Chromaticities {
    Xy red, green, blue, white;
};

/// Normalised primary matrix: linear RGB in the space of @p c → CIE XYZ with white Y = 1
/// (no chromatic adaptation: RGB (1,1,1) maps to the space's own white).
Mat3 rgbToXyzMatrix(const Chromaticities &c);

/// Bradford chromatic adaptation of CIE XYZ from white @p from to white @p to.
Mat3 bradfordAdaptation(const Xy &from, const Xy &to);

/// Chromaticities of known spaces (ACES TB-2014-004, ITU-R BT.709 / IEC 61966-2-1).
constexpr Xy kWhiteD65{0.3127, 0.3290};
constexpr Xy kWhiteAces{0.32168, 0.33767};
constexpr Chromaticities kChromaticitiesAp0{{0.7347, 0.2653}, {0.0, 1.0}, {0.0001, -0.0770},
                                            kWhiteAces};
constexpr Chromaticities kChromaticitiesAp1{{0.713, 0.293}, {0.165, 0.830}, {0.128, 0.044},
                                            kWhiteAces};
constexpr Chromaticities kChromaticitiesRec709{{0.64, 0.33}, {0.30, 0.60}, {0.15, 0.06},
                                               kWhiteD65};
constexpr Chromaticities kChromaticitiesRec2020{{0.708, 0.292}, {0.170, 0.797}, {0.131, 0.046},
                                                kWhiteD65};
constexpr Chromaticities kChromaticitiesP3D65{{0.680, 0.320}, {0.265, 0.690}, {0.150, 0.060},
                                              kWhiteD65};

/// @brief CIE XYZ → linear Rec.709 by its primaries and the D65 white (the BT.709 matrix from
/// the xy above; OpenColorIO 2.1 computes the same for `CIE-XYZ-D65` → `Linear Rec.709 (sRGB)`
/// in the bundled config). The matrices below are the default colour path when no OpenColorIO
/// config is involved, and what ColorManager::xyzTo() gives for these spaces.
constexpr Mat3 kXyzToRec709{{{3.2409699419045226, -1.5373831775700939, -0.4986107602930034},
                             {-0.9692436362808796, 1.8759675015077202, 0.0415550574071756},
                             {0.0556300796969936, -0.2039769588889765, 1.0569715142428786}}};

/// @brief CIE XYZ → ACEScg by AP1's primaries and the ACES white, not adapted (the inverse of
/// rgbToXyzMatrix(kChromaticitiesAp1), as ACES TB-2014-004 gives it): XYZ of the ACES white maps
/// to (1, 1, 1), so that pixels decoded by the chromaticities an ACEScg EXR states keep the xy
/// of the emitted spectrum.
constexpr Mat3 kXyzToAcescg{{{1.6410233796943259, -0.32480329418479004, -0.23642469523761228},
                             {-0.663662858722983, 1.615331591657338, 0.01675634768553015},
                             {0.011721894328375372, -0.008284441996237407, 0.9883948585390213}}};

}  // namespace vdbp
