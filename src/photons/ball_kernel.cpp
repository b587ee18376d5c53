#include "photons/ball_kernel.h"

#include <cmath>

namespace vdbp {

namespace {

/// Below this share of M0 the linear fit's denominator M0 − M1·z marks an ill-conditioned ball.
constexpr double kMinConditioning = 0.25;
/// Ridge added to M2's diagonal, in units of M0·r² (M2 is about M0·r²/5 for a full ball).
constexpr double kRidge = 1e-3;

double det3(const double a[3][3]) {
    return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) -
           a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
           a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

}  // namespace

BallKernel::BallKernel(const Media &media, const Vec3 &center, double radius, Media::Accessor &acc,
                       bool localLinear) {
    // The centres of the 4×4×4 cells of the ball's bounding cube that lie inside it: offsets
    // ±r/4, ±3r/4 per axis with |o| < r, 32 points of equal weight. Where the ball straddles
    // the medium's face their mean follows the fraction of the ball inside it closely.
    const double r = radius;
    const double o[4] = {-0.75 * r, -0.25 * r, 0.25 * r, 0.75 * r};
    double m0 = 0;
    Vec3 m1(0.0);
    double m2[3][3] = {};
    int n = 0;
    for (int i = 0; i < 4; ++i)
        for (int j = 0; j < 4; ++j)
            for (int k = 0; k < 4; ++k) {
                if (o[i] * o[i] + o[j] * o[j] + o[k] * o[k] >= r * r) continue;
                const Vec3 q(o[i], o[j], o[k]);
                const double s = media.sample(center + q, acc, false).sigmaS.average();
                ++n;
                if (!(s > 0)) continue;
                m0 += s;
                if (!localLinear) continue;
                m1 += q * s;
                for (int a = 0; a < 3; ++a)
                    for (int b = 0; b < 3; ++b) m2[a][b] += s * q[a] * q[b];
            }
    m0_ = m0 / n;
    if (!localLinear || !(m0 > 0)) return;
    // z = M2⁻¹ M1 (the sums' common factor 1/n cancels), by Cramer's rule on the ridged M2.
    double a[3][3];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) a[i][j] = m2[i][j] + (i == j ? kRidge * m0 * r * r : 0.0);
    const double d = det3(a);
    if (!(std::abs(d) > 0) || !std::isfinite(d)) return;
    Vec3 z;
    for (int c = 0; c < 3; ++c) {
        double b[3][3];
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) b[i][j] = j == c ? m1[i] : a[i][j];
        z[c] = det3(b) / d;
    }
    // A ball of uniform density (M1 = 0) needs no correction.
    if (!(z.length() * r > 1e-9)) return;
    const double den = m0 - m1.dot(z);
    if (!(den > kMinConditioning * m0) || !std::isfinite(den)) return;
    z_ = z;
    scale_ = m0 / den;
    corrected_ = true;
}

}  // namespace vdbp
