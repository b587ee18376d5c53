// vdb_photon — a stored volume photon.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace vdbp {

/// @brief 20 bytes: where the photon scattered (3 floats), its power (RGBE: three 8-bit mantissas
/// and a shared exponent, Ward's format as in Jensen's photon maps) and the direction it was
/// travelling (octahedral, two 16-bit numbers: within 7e-5 rad).
///
/// `pos` is relative to the photon origin of its media (photonOrigin()): floats near the origin
/// keep sub-micrometre precision for a scene placed 1e5 units out (absolute floats there are
/// 7.8 mm apart, which made a small cloud 19% too dark).
///
/// The power's mantissas are rounded stochastically (setFlux's `dither` ∈ [0, 1)), so a decoded
/// power is an unbiased estimate of the power stored even when every photon carries the same
/// power (a grey medium), which rounding to nearest would bias by up to 0.4% all the same way.
struct Photon {
    float pos[3];        ///< relative to photonOrigin()
    uint32_t power = 0;  ///< RGBE
    uint16_t dir[2] = {0, 0};

    /// Position relative to the photon origin.
    Vec3 position() const { return {pos[0], pos[1], pos[2]}; }
    Vec3 direction() const;
    RGB flux() const;
    void setDirection(const Vec3 &d);
    /// Non-negative, finite components; `dither` uniform in [0, 1).
    void setFlux(const RGB &c, double dither = 0.5);
};
static_assert(sizeof(Photon) == 20, "a stored photon is 20 bytes");

inline RGB Photon::flux() const {
    if (power == 0) return RGB(0.0);
    const double scale = std::ldexp(1.0, int(power >> 24) - 128 - 8);
    return {double(power & 255u) * scale, double((power >> 8) & 255u) * scale,
            double((power >> 16) & 255u) * scale};
}

inline void Photon::setFlux(const RGB &c, double dither) {
    const double m = std::max({c.r, c.g, c.b});
    power = 0;
    if (!(m >= 0x1p-128) || !std::isfinite(m)) return;  // below the exponent's range: no power
    int e;
    std::frexp(m, &e);  // m = f·2^e, f in [0.5, 1): the largest mantissa is in [128, 256)
    e = std::clamp(e, -127, 127);
    const auto q = [&](double v) {
        const double x = std::floor(std::ldexp(std::max(v, 0.0), 8 - e) + dither);
        return uint32_t(std::clamp(x, 0.0, 255.0));
    };
    power = q(c.r) | q(c.g) << 8 | q(c.b) << 16 | uint32_t(e + 128) << 24;
}

inline void Photon::setDirection(const Vec3 &d) {
    const double l1 = std::abs(d.x()) + std::abs(d.y()) + std::abs(d.z());
    double x = l1 > 0 ? d.x() / l1 : 0.0, y = l1 > 0 ? d.y() / l1 : 0.0;
    if (d.z() < 0) {
        const double fx = (1 - std::abs(y)) * (x >= 0 ? 1 : -1), fy = (1 - std::abs(x)) * (y >= 0 ? 1 : -1);
        x = fx;
        y = fy;
    }
    const auto q = [](double v) { return uint16_t(std::lround(std::clamp((v + 1) * 0.5, 0.0, 1.0) * 65535.0)); };
    dir[0] = q(x);
    dir[1] = q(y);
}

inline Vec3 Photon::direction() const {
    double x = dir[0] / 65535.0 * 2 - 1, y = dir[1] / 65535.0 * 2 - 1;
    const double z = 1 - std::abs(x) - std::abs(y);
    if (z < 0) {
        const double fx = (1 - std::abs(y)) * (x >= 0 ? 1 : -1), fy = (1 - std::abs(x)) * (y >= 0 ? 1 : -1);
        x = fx;
        y = fy;
    }
    Vec3 v(x, y, z);
    return v / v.length();
}

/// The point stored photon positions are relative to: the centre of the media bounds (the
/// origin when there are none).
inline Vec3 photonOrigin(const Box3 &mediaBounds) {
    return mediaBounds.empty() ? Vec3(0, 0, 0) : mediaBounds.center();
}

}  // namespace vdbp
