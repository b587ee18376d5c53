// vdb_photon — a 3×3 matrix of doubles.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>

namespace vdbp {

/// @brief A 3×3 matrix acting on column vectors: out = M · (r, g, b)ᵀ; m[row][col]. Colour
/// conversions (color/mat3.h) and the linear part of affine maps (media/affine.h) use it.
struct Mat3 {
    double m[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};

    static Mat3 identity() { return Mat3(); }
    static Mat3 diagonal(const RGB &d) {
        Mat3 r;
        for (int i = 0; i < 3; ++i) r.m[i][i] = d[i];
        return r;
    }
    /// The matrix whose columns are @p c0, @p c1, @p c2.
    static Mat3 fromColumns(const RGB &c0, const RGB &c1, const RGB &c2) {
        Mat3 r;
        for (int i = 0; i < 3; ++i) {
            r.m[i][0] = c0[i];
            r.m[i][1] = c1[i];
            r.m[i][2] = c2[i];
        }
        return r;
    }

    RGB column(int c) const { return {m[0][c], m[1][c], m[2][c]}; }

    RGB operator*(const RGB &v) const {
        return {m[0][0] * v.r + m[0][1] * v.g + m[0][2] * v.b,
                m[1][0] * v.r + m[1][1] * v.g + m[1][2] * v.b,
                m[2][0] * v.r + m[2][1] * v.g + m[2][2] * v.b};
    }
    Mat3 operator*(const Mat3 &o) const {
        Mat3 r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                r.m[i][j] = m[i][0] * o.m[0][j] + m[i][1] * o.m[1][j] + m[i][2] * o.m[2][j];
        return r;
    }
    double determinant() const {
        return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    }
    /// Inverse by cofactors; the caller makes sure the matrix is invertible.
    Mat3 inverse() const {
        const double d = 1.0 / determinant();
        Mat3 r;
        r.m[0][0] = (m[1][1] * m[2][2] - m[1][2] * m[2][1]) * d;
        r.m[0][1] = (m[0][2] * m[2][1] - m[0][1] * m[2][2]) * d;
        r.m[0][2] = (m[0][1] * m[1][2] - m[0][2] * m[1][1]) * d;
        r.m[1][0] = (m[1][2] * m[2][0] - m[1][0] * m[2][2]) * d;
        r.m[1][1] = (m[0][0] * m[2][2] - m[0][2] * m[2][0]) * d;
        r.m[1][2] = (m[0][2] * m[1][0] - m[0][0] * m[1][2]) * d;
        r.m[2][0] = (m[1][0] * m[2][1] - m[1][1] * m[2][0]) * d;
        r.m[2][1] = (m[0][1] * m[2][0] - m[0][0] * m[2][1]) * d;
        r.m[2][2] = (m[0][0] * m[1][1] - m[0][1] * m[1][0]) * d;
        return r;
    }
    /// Largest absolute difference of two matrices' entries.
    double maxAbsDiff(const Mat3 &o) const {
        double d = 0;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) d = std::max(d, std::abs(m[i][j] - o.m[i][j]));
        return d;
    }
};

}  // namespace vdbp
