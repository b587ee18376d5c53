// vdb_photon — the Henyey–Greenstein phase function.
//
// Directions are directions of travel: light travelling along `dIn` scatters into `dOut`;
// cosθ = dIn·dOut, g > 0 scatters forward. p integrates to 1 over the sphere.
//
// | parameter | type   | default | meaning                                  |
// |-----------|--------|---------|------------------------------------------|
// | g         | double | 0       | mean cosine, in (-1, 1); > 0 is forward  |
#pragma once

#include "core/math.h"

namespace vdbp {

/// HG density for cosθ between the travel directions.
inline double hgPdf(double g, double cosTheta) {
    const double denom = 1.0 + g * g - 2.0 * g * cosTheta;
    return kInv4Pi * (1.0 - g * g) / (denom * std::sqrt(std::max(denom, 1e-300)));
}

/// Sample cosθ from HG with uniform u in [0,1).
inline double hgSampleCos(double g, double u) {
    if (std::abs(g) < 1e-3) return 2.0 * u - 1.0;  // same orientation as the general case
    const double s = (1.0 - g * g) / (1.0 - g + 2.0 * g * u);
    return std::clamp((1.0 + g * g - s * s) / (2.0 * g), -1.0, 1.0);
}

/// Direction around `axis` with the given cosθ and azimuth 2πu.
inline Vec3 directionAround(const Vec3 &axis, double cosTheta, double u) {
    const double sinTheta = safeSqrt(1.0 - cosTheta * cosTheta);
    const double phi = 2.0 * kPi * u;
    Vec3 s, t;
    coordinateSystem(axis, s, t);
    return s * (sinTheta * std::cos(phi)) + t * (sinTheta * std::sin(phi)) + axis * cosTheta;
}

/// @brief Phase function at a point: a mixture of HG lobes (one per overlapping volume),
/// weighted by each volume's share of the scattering coefficient.
struct PhaseMix {
    static constexpr int kMax = 4;
    int n = 0;
    double g[kMax] = {0, 0, 0, 0};
    double w[kMax] = {0, 0, 0, 0};

    void add(double gi, double wi) {
        if (wi <= 0) return;
        if (n < kMax) { g[n] = gi; w[n] = wi; ++n; }
        else w[kMax - 1] += wi;  // beyond kMax overlapping volumes, fold into the last lobe
    }
    double total() const { double s = 0; for (int i = 0; i < n; ++i) s += w[i]; return s; }
    /// The mean cosine of the scattering angle (the mixture's g: linear in the lobes).
    double meanCosine() const {
        if (n <= 1) return n ? g[0] : 0.0;
        double s = 0;
        for (int i = 0; i < n; ++i) s += w[i] * g[i];
        return s / total();
    }
    /// p(dIn -> dOut)
    double eval(const Vec3 &dIn, const Vec3 &dOut) const {
        const double cosT = std::clamp(dIn.dot(dOut), -1.0, 1.0);
        if (n <= 1) return hgPdf(n ? g[0] : 0.0, cosT);
        double s = 0;
        for (int i = 0; i < n; ++i) s += w[i] * hgPdf(g[i], cosT);
        return s / total();
    }
    /// The phase function's Legendre expansion truncated after order `order` (0..4):
    /// Σ_{l≤L} (2l+1)/(4π) g^l P_l(cosθ). Used by the photon gather, where it equals projecting
    /// the photons' directions on spherical harmonics up to order L before convolving with HG.
    double evalBandLimited(const Vec3 &dIn, const Vec3 &dOut, int order) const {
        const double x = std::clamp(dIn.dot(dOut), -1.0, 1.0);
        const double x2 = x * x;
        const double P[5] = {1.0, x, 0.5 * (3 * x2 - 1), 0.5 * x * (5 * x2 - 3), 0.125 * ((35 * x2 - 30) * x2 + 3)};
        double s = 0;
        const int lobes = n ? n : 1;
        for (int i = 0; i < lobes; ++i) {
            const double gi = n ? g[i] : 0.0, wi = n > 1 ? w[i] : 1.0;
            double gl = 1, f = 0;
            for (int l = 0; l <= order && l < 5; ++l, gl *= gi) f += (2 * l + 1) * gl * P[l];
            s += wi * f;
        }
        return s * kInv4Pi / (n > 1 ? total() : 1.0);
    }
    /// Sample dOut given dIn; u1 picks the lobe and the polar angle, u2 the azimuth.
    Vec3 sample(const Vec3 &dIn, double u1, double u2) const {
        int lobe = 0;
        if (n > 1) {
            double x = u1 * total();
            for (lobe = 0; lobe < n - 1 && x >= w[lobe]; ++lobe) x -= w[lobe];
            u1 = std::clamp(x / w[lobe], 0.0, 0x1.fffffffffffffp-1);
        }
        return directionAround(dIn, hgSampleCos(n ? g[lobe] : 0.0, u1), u2);
    }
};

}  // namespace vdbp
