#include "color/blackbody.h"

namespace vdbp {
namespace {

// CIE 1931 2° colour matching functions, multi-lobe fit (Wyman, Sloan & Shirley, JCGT 2013).
double g(double x, double mu, double s1, double s2) {
    const double t = (x - mu) / (x < mu ? s1 : s2);
    return std::exp(-0.5 * t * t);
}
void cmf(double nm, double &x, double &y, double &z) {
    x = 1.056 * g(nm, 599.8, 37.9, 31.0) + 0.362 * g(nm, 442.0, 16.0, 26.7) -
        0.065 * g(nm, 501.1, 20.4, 26.2);
    y = 0.821 * g(nm, 568.8, 46.9, 40.5) + 0.286 * g(nm, 530.9, 16.3, 31.1);
    z = 1.217 * g(nm, 437.0, 11.8, 36.0) + 0.681 * g(nm, 459.0, 26.0, 13.8);
}
// Planck's law, spectral radiance at wavelength nm (arbitrary overall scale).
double planck(double nm, double kelvin) {
    const double c = 299792458.0, h = 6.62606957e-34, kb = 1.3806488e-23;
    const double l = nm * 1e-9;
    return (2.0 * h * c * c) / (std::pow(l, 5) * (std::expm1((h * c) / (l * kb * kelvin))));
}
void integrateXYZ(double kelvin, double &X, double &Y, double &Z) {
    X = Y = Z = 0;
    for (double nm = 360; nm <= 830; nm += 1.0) {
        double x, y, z;
        cmf(nm, x, y, z);
        const double p = planck(nm, kelvin);
        X += x * p; Y += y * p; Z += z * p;
    }
}
}  // namespace

RGB BlackbodyTable::evaluate(double kelvin) {
    if (!(kelvin >= kBlackbodyCutoffK)) return RGB(0.0);
    double X, Y, Z;
    integrateXYZ(kelvin, X, Y, Z);
    if (!(Y > 0)) return RGB(0.0);
    X /= Y; Z /= Y; Y = 1.0;
    // XYZ -> linear Rec.709 (D65).
    RGB c(3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z,
          -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z,
          0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z);
    return max(c, RGB(0.0));  // clip the (tiny) out-of-gamut negative lobes of deep red
}

void BlackbodyTable::chromaticity(double kelvin, double &x, double &y) {
    double X, Y, Z;
    integrateXYZ(kelvin, X, Y, Z);
    x = X / (X + Y + Z);
    y = Y / (X + Y + Z);
}

BlackbodyTable::BlackbodyTable() {
    const size_t n = size_t(kMaxK / kStepK) + 2;
    table_.resize(n);
    for (size_t i = 0; i < n; ++i) table_[i] = evaluate(double(i) * kStepK);
}

RGB BlackbodyTable::operator()(double kelvin) const {
    if (!(kelvin >= kBlackbodyCutoffK)) return RGB(0.0);
    const double f = std::min(kelvin, kMaxK) / kStepK;
    const size_t i = size_t(f);
    const double t = f - double(i);
    return table_[i] * (1.0 - t) + table_[i + 1] * t;
}

const BlackbodyTable &blackbody() {
    static const BlackbodyTable table;
    return table;
}

}  // namespace vdbp
