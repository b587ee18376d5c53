// vdb_photon — small math vocabulary shared by every stage of the light path.
//
// Positions and directions use OpenVDB's Vec3d (double precision keeps scenes far from the
// origin accurate); colours are RGB triples in the rendering colour space.
#pragma once

#include <openvdb/math/Vec3.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace vdbp {

using Vec3 = openvdb::math::Vec3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kInvPi = 1.0 / kPi;
constexpr double kInv4Pi = 1.0 / (4.0 * kPi);
constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// @brief An RGB triple (radiance, power, coefficients) in the rendering colour space.
struct RGB {
    double r = 0, g = 0, b = 0;
    RGB() = default;
    constexpr RGB(double v) : r(v), g(v), b(v) {}
    constexpr RGB(double r_, double g_, double b_) : r(r_), g(g_), b(b_) {}

    double operator[](int i) const { return i == 0 ? r : (i == 1 ? g : b); }
    double &operator[](int i) { return i == 0 ? r : (i == 1 ? g : b); }

    RGB operator+(const RGB &o) const { return {r + o.r, g + o.g, b + o.b}; }
    RGB operator-(const RGB &o) const { return {r - o.r, g - o.g, b - o.b}; }
    RGB operator*(const RGB &o) const { return {r * o.r, g * o.g, b * o.b}; }
    RGB operator/(const RGB &o) const { return {r / o.r, g / o.g, b / o.b}; }
    RGB operator*(double s) const { return {r * s, g * s, b * s}; }
    RGB operator/(double s) const { return {r / s, g / s, b / s}; }
    RGB &operator+=(const RGB &o) { r += o.r; g += o.g; b += o.b; return *this; }
    RGB &operator*=(const RGB &o) { r *= o.r; g *= o.g; b *= o.b; return *this; }
    RGB &operator*=(double s) { r *= s; g *= s; b *= s; return *this; }
    RGB &operator/=(double s) { r /= s; g /= s; b /= s; return *this; }

    double maxComponent() const { return std::max(r, std::max(g, b)); }
    double minComponent() const { return std::min(r, std::min(g, b)); }
    double average() const { return (r + g + b) / 3.0; }
    double maxAbs() const { return std::max(std::abs(r), std::max(std::abs(g), std::abs(b))); }
    bool isBlack() const { return r == 0 && g == 0 && b == 0; }
    bool isFinite() const { return std::isfinite(r) && std::isfinite(g) && std::isfinite(b); }
};
inline RGB operator*(double s, const RGB &c) { return c * s; }
inline RGB exp(const RGB &c) { return {std::exp(c.r), std::exp(c.g), std::exp(c.b)}; }
inline RGB max(const RGB &a, const RGB &b) {
    return {std::max(a.r, b.r), std::max(a.g, b.g), std::max(a.b, b.b)};
}

/// @brief A ray; `dir` is unit length unless a comment says otherwise.
struct Ray {
    Vec3 org;
    Vec3 dir;
    Vec3 at(double t) const { return org + dir * t; }
};

/// @brief Axis-aligned box in world space.
struct Box3 {
    Vec3 lo{kInfinity, kInfinity, kInfinity};
    Vec3 hi{-kInfinity, -kInfinity, -kInfinity};
    bool empty() const { return !(lo.x() <= hi.x() && lo.y() <= hi.y() && lo.z() <= hi.z()); }
    void extend(const Vec3 &p) {
        for (int i = 0; i < 3; ++i) { lo[i] = std::min(lo[i], p[i]); hi[i] = std::max(hi[i], p[i]); }
    }
    void extend(const Box3 &b) { if (!b.empty()) { extend(b.lo); extend(b.hi); } }
    Vec3 center() const { return (lo + hi) * 0.5; }
    Vec3 extent() const { return hi - lo; }
    bool contains(const Vec3 &p) const {
        return p.x() >= lo.x() && p.x() <= hi.x() && p.y() >= lo.y() && p.y() <= hi.y() &&
               p.z() >= lo.z() && p.z() <= hi.z();
    }
    /// Slab test; returns false when the ray misses. [t0, t1] is clipped to [tMin, tMax].
    bool intersect(const Ray &ray, double tMin, double tMax, double &t0, double &t1) const {
        t0 = tMin; t1 = tMax;
        for (int i = 0; i < 3; ++i) {
            const double inv = 1.0 / ray.dir[i];
            double tn = (lo[i] - ray.org[i]) * inv, tf = (hi[i] - ray.org[i]) * inv;
            if (tn > tf) std::swap(tn, tf);
            if (std::isnan(tn)) tn = -kInfinity;  // axis-parallel ray exactly on a slab plane
            if (std::isnan(tf)) tf = kInfinity;
            t0 = std::max(t0, tn); t1 = std::min(t1, tf);
            if (t0 > t1) return false;
        }
        return true;
    }
};

/// Orthonormal basis around a unit vector (Duff et al. 2017).
inline void coordinateSystem(const Vec3 &n, Vec3 &s, Vec3 &t) {
    const double sign = std::copysign(1.0, n.z());
    const double a = -1.0 / (sign + n.z());
    const double b = n.x() * n.y() * a;
    s = Vec3(1.0 + sign * n.x() * n.x() * a, sign * b, -sign * n.x());
    t = Vec3(b, sign + n.y() * n.y() * a, -n.y());
}

inline double safeSqrt(double x) { return std::sqrt(std::max(0.0, x)); }
inline double sqr(double x) { return x * x; }

/// (1 - e^{-x}) / x, stable for x -> 0.
inline double oneMinusExpOverX(double x) {
    return x < 1e-7 ? 1.0 - 0.5 * x : -std::expm1(-x) / x;
}

}  // namespace vdbp
