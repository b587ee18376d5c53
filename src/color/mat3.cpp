// vdb_photon — colour matrices (see mat3.h).
#include "color/mat3.h"

namespace vdbp {
namespace {

/// XYZ of chromaticity @p c with luminance Y = 1.
RGB xyzOfUnitY(const Xy &c) { return {c.x / c.y, 1.0, (1.0 - c.x - c.y) / c.y}; }

}  // namespace

Mat3 rgbToXyzMatrix(const Chromaticities &c) {
    // Columns: the primaries' XYZ, scaled so that RGB (1,1,1) lands on the white (SMPTE RP 177).
    const Mat3 p = Mat3::fromColumns(xyzOfUnitY(c.red), xyzOfUnitY(c.green), xyzOfUnitY(c.blue));
    const RGB s = p.inverse() * xyzOfUnitY(c.white);
    return p * Mat3::diagonal(s);
}

Mat3 bradfordAdaptation(const Xy &from, const Xy &to) {
    const Mat3 b{{{0.8951, 0.2664, -0.1614}, {-0.7502, 1.7135, 0.0367}, {0.0389, -0.0685, 1.0296}}};
    const RGB src = b * xyzOfUnitY(from), dst = b * xyzOfUnitY(to);
    return b.inverse() * Mat3::diagonal(dst / src) * b;
}

}  // namespace vdbp
