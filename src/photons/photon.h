// vdb_photon — a stored volume photon.
#pragma once

#include "core/math.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

namespace vdbp {

/// @brief A float kept in 4 bytes of alignment 1, so that an 18-byte Photon packs with no
/// padding and FLANN can still index the positions in place (photons/photon_knn.h) without a
/// misaligned float load. Converts to and from float implicitly; value-initialised it is 0.
struct PackedFloat {
    unsigned char bytes[4];
    PackedFloat() = default;
    PackedFloat(float v) noexcept { std::memcpy(bytes, &v, 4); }  // NOLINT: implicit on purpose
    operator float() const noexcept {                                // NOLINT
        float v;
        std::memcpy(&v, bytes, 4);
        return v;
    }
};
static_assert(sizeof(PackedFloat) == 4 && alignof(PackedFloat) == 1, "PackedFloat packs");

/// @brief 18 bytes: where the photon scattered (3 floats), its power (three 5-bit mantissas and
/// a shared 8-bit exponent in 3 bytes, a smaller cousin of Ward's RGBE that Jensen's photon maps
/// use) and the direction it was travelling (octahedral, two 12-bit numbers in 3 bytes).
///
/// `pos` is relative to the photon origin of its media (photonOrigin()): floats near the origin
/// keep sub-micrometre precision for a scene placed 1e5 units out (absolute floats there are
/// 7.8 mm apart, which made a small cloud 19% too dark).
///
/// **Power.** Each channel's mantissa is rounded stochastically (setFlux's `dither` ∈ [0, 1),
/// split into three independent dithers), so a decoded power is an unbiased estimate of the
/// power stored, channel by channel, even when every photon carries the same power (a grey
/// medium), which rounding to nearest would bias the same way for every photon. The largest
/// channel keeps 4–5 bits: each channel of one photon's decoded power is within 2/31 of its
/// largest channel (the dither's noise, ≤ 3 % rms of the largest channel, averages out over the
/// k photons of an estimate: ≤ 0.6 % at k = 32, next to the estimate's own ~15–20 % noise, to
/// which it adds ~0.1 % in quadrature). The exponent's range is RGBE's (2^-128 … 2^127).
///
/// **Direction.** The octahedral map's grid is 2/4095 wide; setDirection picks the best of the
/// four grid points around the exact one. Measured over 2·10⁵ random directions
/// (tests/photons/test_photon_encoding.cpp): worst error 6.8e-4 rad, rms 3.7e-4 rad. Against
/// the Henyey–Greenstein lobe's half width at half maximum, ≈ 0.766·(1 − g) rad: g = 0.9 →
/// 0.077 rad (the worst error is 0.9 % of it), g = 0.99 → 7.7e-3 (9 %), g = 0.999 → 7.7e-4
/// (≈ 90 %: the lobe is as narrow as the grid). The estimate's phase-weighted sum integrates
/// the lobe over the photons' own spread of directions, which is wider after a few
/// scatterings, but at g = 0.999 expect the peak seen against the light to be smeared by about
/// the lobe's own width; g ≤ 0.99 is unaffected at the estimate's noise level.
/// The 20-byte photon before this one had 16-bit axes (6.4e-5 rad) and 8-bit mantissas.
struct Photon {
    PackedFloat pos[3];          ///< relative to photonOrigin()
    uint8_t power[3] = {0, 0, 0};  ///< r, g, b mantissas 5 bits each (bits 0–14), exponent byte 2
    uint8_t dir[3] = {0, 0, 0};    ///< octahedral u, v: 12 bits each (u low)

    /// Position relative to the photon origin.
    Vec3 position() const { return {float(pos[0]), float(pos[1]), float(pos[2])}; }
    Vec3 direction() const;
    RGB flux() const;
    /// Unit (or any non-zero) direction; zero gives some unit direction.
    void setDirection(const Vec3 &d);
    /// Non-negative, finite components; `dither` uniform in [0, 1) (its 53 bits are split into
    /// three 17-bit dithers, one a channel). Without one, each channel is rounded to nearest.
    void setFlux(const RGB &c, double dither);
    void setFlux(const RGB &c) { setFluxDithered(c, 0.5, 0.5, 0.5); }

private:
    void setFluxDithered(const RGB &c, double dr, double dg, double db);
    static constexpr int kMantissaBits = 5;
    static constexpr int kDirBits = 12;
    static constexpr double kDirMax = double((1 << kDirBits) - 1);  // 4095
};
static_assert(sizeof(Photon) == 18 && alignof(Photon) == 1, "a stored photon is 18 packed bytes");

inline RGB Photon::flux() const {
    if (power[2] == 0) return RGB(0.0);
    const uint32_t m = uint32_t(power[0]) | uint32_t(power[1]) << 8;
    const double scale = std::ldexp(1.0, int(power[2]) - 128 - kMantissaBits);
    return {double(m & 31u) * scale, double((m >> 5) & 31u) * scale, double((m >> 10) & 31u) * scale};
}

inline void Photon::setFlux(const RGB &c, double dither) {
    // Three independent dithers from one uniform's 53 bits (17 bits each).
    const uint64_t u = uint64_t(std::clamp(dither, 0.0, 1.0 - 0x1p-53) * 0x1p53);
    const double d0 = double(u >> 36) * 0x1p-17, d1 = double((u >> 19) & 0x1ffff) * 0x1p-17,
                 d2 = double((u >> 2) & 0x1ffff) * 0x1p-17;
    setFluxDithered(c, d0, d1, d2);
}

inline void Photon::setFluxDithered(const RGB &c, double dr, double dg, double db) {
    power[0] = power[1] = power[2] = 0;
    const double m = std::max({c.r, c.g, c.b});
    if (!(m >= 0x1p-128) || !std::isfinite(m)) return;  // below the exponent's range: no power
    int e;
    std::frexp(m, &e);  // m = f·2^e, f in [0.5, 1): the largest mantissa is in [16, 32)
    e = std::clamp(e, -127, 127);
    const double top = double((1 << kMantissaBits) - 1);
    uint32_t q[3];
    for (int pass = 0; pass < 2; ++pass) {
        bool overflow = false;
        const double d[3] = {dr, dg, db};
        for (int k = 0; k < 3; ++k) {
            const double x = std::floor(std::ldexp(std::max(c[k], 0.0), kMantissaBits - e) + d[k]);
            overflow |= x > top;
            q[k] = uint32_t(std::clamp(x, 0.0, top));
        }
        // The largest channel rounded up to 2^5: the same value is 2^4 at the next exponent,
        // so re-round every channel there (each channel stays unbiased: its dither is its own).
        if (!overflow || e >= 127) break;
        ++e;
    }
    const uint32_t bits = q[0] | q[1] << 5 | q[2] << 10;
    power[0] = uint8_t(bits & 255u);
    power[1] = uint8_t(bits >> 8);
    power[2] = uint8_t(e + 128);
}

namespace detail {
/// Octahedral map: unit vector → (u, v) ∈ [−1, 1]², and back (normalised).
inline void octEncode(const Vec3 &d, double &x, double &y) {
    const double l1 = std::abs(d.x()) + std::abs(d.y()) + std::abs(d.z());
    x = l1 > 0 ? d.x() / l1 : 0.0;
    y = l1 > 0 ? d.y() / l1 : 0.0;
    if (d.z() < 0) {
        const double fx = (1 - std::abs(y)) * (x >= 0 ? 1 : -1), fy = (1 - std::abs(x)) * (y >= 0 ? 1 : -1);
        x = fx;
        y = fy;
    }
}
inline Vec3 octDecode(double x, double y) {
    const double z = 1 - std::abs(x) - std::abs(y);
    if (z < 0) {
        const double fx = (1 - std::abs(y)) * (x >= 0 ? 1 : -1), fy = (1 - std::abs(x)) * (y >= 0 ? 1 : -1);
        x = fx;
        y = fy;
    }
    const Vec3 v(x, y, z);
    return v / v.length();
}
}  // namespace detail

inline void Photon::setDirection(const Vec3 &d) {
    double x, y;
    detail::octEncode(d, x, y);
    const double fx = std::clamp((x + 1) * 0.5, 0.0, 1.0) * kDirMax,
                 fy = std::clamp((y + 1) * 0.5, 0.0, 1.0) * kDirMax;
    const double l = d.length();
    const Vec3 n = l > 0 ? d / l : Vec3(0, 0, 1);
    // The best of the four grid points around (fx, fy): up to 1.4× less error than rounding.
    uint32_t best[2] = {0, 0};
    double bestDot = -2;
    for (int i = 0; i < 4; ++i) {
        const uint32_t qx = uint32_t(std::min(kDirMax, std::floor(fx) + (i & 1)));
        const uint32_t qy = uint32_t(std::min(kDirMax, std::floor(fy) + (i >> 1)));
        const double dot = detail::octDecode(qx / kDirMax * 2 - 1, qy / kDirMax * 2 - 1).dot(n);
        if (dot > bestDot) bestDot = dot, best[0] = qx, best[1] = qy;
    }
    const uint32_t bits = best[0] | best[1] << kDirBits;
    dir[0] = uint8_t(bits & 255u);
    dir[1] = uint8_t((bits >> 8) & 255u);
    dir[2] = uint8_t(bits >> 16);
}

inline Vec3 Photon::direction() const {
    const uint32_t bits = uint32_t(dir[0]) | uint32_t(dir[1]) << 8 | uint32_t(dir[2]) << 16;
    const uint32_t mask = (1u << kDirBits) - 1;
    return detail::octDecode((bits & mask) / kDirMax * 2 - 1, ((bits >> kDirBits) & mask) / kDirMax * 2 - 1);
}

/// The point stored photon positions are relative to: the centre of the media bounds (the
/// origin when there are none).
inline Vec3 photonOrigin(const Box3 &mediaBounds) {
    return mediaBounds.empty() ? Vec3(0, 0, 0) : mediaBounds.center();
}

}  // namespace vdbp
