// vdb_photon — affine maps between world space and a grid's index space.
#pragma once

#include "core/mat3.h"
#include "core/math.h"

#include <array>

namespace vdbp {

/// @brief p' = L·p + t, stored as a 3x4 row-major matrix (column-vector convention).
struct Affine {
    double m[3][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}};

    static Affine fromRowMajor4x4(const std::array<double, 16> &a) {
        Affine r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 4; ++j) r.m[i][j] = a[size_t(i * 4 + j)];
        return r;
    }
    Vec3 apply(const Vec3 &p) const {
        return {m[0][0] * p[0] + m[0][1] * p[1] + m[0][2] * p[2] + m[0][3],
                m[1][0] * p[0] + m[1][1] * p[1] + m[1][2] * p[2] + m[1][3],
                m[2][0] * p[0] + m[2][1] * p[1] + m[2][2] * p[2] + m[2][3]};
    }
    Vec3 applyVector(const Vec3 &v) const {
        return {m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
                m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
                m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2]};
    }
    /// this ∘ o (apply o first).
    Affine compose(const Affine &o) const {
        Affine r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 4; ++j) {
                double s = (j == 3) ? m[i][3] : 0.0;
                for (int k = 0; k < 3; ++k) s += m[i][k] * o.m[k][j];
                r.m[i][j] = s;
            }
        return r;
    }
    /// The linear part L.
    Mat3 linear() const {
        Mat3 l;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) l.m[i][j] = m[i][j];
        return l;
    }
    double determinant() const { return linear().determinant(); }
    /// Inverse; the caller checks determinant() != 0 first.
    Affine inverse() const {
        const Mat3 li = linear().inverse();
        Affine r;
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) r.m[i][j] = li.m[i][j];
            r.m[i][3] = -(li.m[i][0] * m[0][3] + li.m[i][1] * m[1][3] + li.m[i][2] * m[2][3]);
        }
        return r;
    }
};

}  // namespace vdbp
