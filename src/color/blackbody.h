// vdb_photon — blackbody emission colour.
//
// Planck's law integrated against the CIE 1931 2° colour matching functions (the multi-lobe
// Gaussian fit of Wyman, Sloan & Shirley 2013), XYZ converted to linear Rec.709 primaries.
// The result is normalised to luminance Y = 1 (pbrt-v4's "normalized" blackbody).
#pragma once

#include "core/math.h"

#include <vector>

namespace vdbp {

/// Emission below this temperature is zero (kelvin).
constexpr double kBlackbodyCutoffK = 500.0;

/// @brief Colour of a blackbody at T kelvin, luminance 1; black below the cutoff.
/// Precomputed once on a 1 K..40000 K table and interpolated linearly: cheap in hot loops.
class BlackbodyTable {
public:
    BlackbodyTable();
    RGB operator()(double kelvin) const;
    /// Exact (slow) evaluation, used to fill the table and by tests.
    static RGB evaluate(double kelvin);
    /// CIE xy chromaticity of a blackbody (for tests).
    static void chromaticity(double kelvin, double &x, double &y);

private:
    static constexpr double kMaxK = 40000.0, kStepK = 10.0;
    std::vector<RGB> table_;
};

const BlackbodyTable &blackbody();

}  // namespace vdbp
