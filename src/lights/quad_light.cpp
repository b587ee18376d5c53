#include "lights/quad_light.h"

#include <algorithm>
#include <cmath>

namespace vdbp {

QuadLight::QuadLight(const LightDesc &d)
    : corner_(d.corner), eu_(d.edgeU), ev_(d.edgeV), L_(d.radiance), visible_(d.visible) {
    const Vec3 c = eu_.cross(ev_);
    area_ = c.length();
    n_ = area_ > 0 ? c / area_ : Vec3(0, 0, 1);
    power_ = L_ * (area_ * kPi);
}

double sphereCapCosineIntegral(double cosBeta, double sinAlpha2) {
    if (sinAlpha2 >= 1) return kPi * 0.5 * (1.0 + cosBeta);  // a hemisphere of directions
    if (cosBeta * cosBeta >= sinAlpha2) return cosBeta > 0 ? kPi * sinAlpha2 * cosBeta : 0.0;
    const double sinBeta = safeSqrt(1.0 - cosBeta * cosBeta);
    const double x = std::sqrt(1.0 / sinAlpha2 - 1.0);  // cot α
    const double y = std::clamp(-x * cosBeta / sinBeta, -1.0, 1.0);
    const double s = sinBeta * safeSqrt(1.0 - y * y);
    return std::max(0.0, (cosBeta * std::acos(y) - x * s) * sinAlpha2 + std::atan(s / x));
}

void QuadLight::prepare(const Box3 &bounds) {
    aim_ = bounds;
    power_ = L_ * (area_ * kPi);
    if (!aimable(aim_)) return;
    // The mean over the quad of what leaves each point towards the box.
    constexpr int kN = 64;
    double sum = 0;
    for (int i = 0; i < kN; ++i)
        for (int j = 0; j < kN; ++j) {
            const Vec3 o = corner_ + eu_ * ((i + 0.5) / kN) + ev_ * ((j + 0.5) / kN);
            const DirectionCone c = coneTowards(o, aim_);
            sum += c.everywhere() ? kPi
                                  : sphereCapCosineIntegral(c.axis.dot(n_), 1.0 - c.cosHalf * c.cosHalf);
        }
    power_ = L_ * (area_ * sum / (kN * kN));
}

bool QuadLight::sampleLi(const Vec3 &p, const Vec3 &, const PhaseMix &, Rng &rng, LiSample &s) const {
    const Vec3 q = corner_ + eu_ * rng.uniform() + ev_ * rng.uniform();
    const Vec3 d = q - p;
    const double d2 = d.lengthSqr();
    if (!(d2 > 0) || !(area_ > 0)) return false;
    s.dist = std::sqrt(d2);
    s.wi = d / s.dist;
    const double cosL = -s.wi.dot(n_);  // the light only leaves its front face
    if (cosL <= 0) return false;
    s.Li = L_;
    s.pdf = d2 / (area_ * cosL);
    return !L_.isBlack();
}

double QuadLight::fluenceAt(const Vec3 &p) const {
    // Nothing reaches the back of the quad's plane. In front: L·A·cosθ/d² from its centre (the
    // solid angle of a small quad), with cosθ at least 0.05 (a point near the plane still sees
    // part of the quad face on) and the solid angle at most 2π (a point close to it).
    const double h = (p - corner_).dot(n_);
    if (!(h > 0) || !(area_ > 0)) return 0.0;
    const Vec3 d = p - (corner_ + (eu_ + ev_) * 0.5);
    const double d2 = d.lengthSqr();
    const double cosL = d2 > 0 ? std::max(0.05, d.dot(n_) / std::sqrt(d2)) : 1.0;
    const double omega = d2 > 0 ? std::min(2.0 * kPi, area_ * cosL / d2) : 2.0 * kPi;
    return L_.average() * omega;
}

PhotonEmission QuadLight::emitPhotonAt(const EmissionSample &s) const {
    const Vec3 o = corner_ + eu_ * s.u[0] + ev_ * s.u[1];
    const DirectionCone cone = coneTowards(o, aim_);
    if (cone.everywhere()) {
        // Inside the box, or nothing to aim at: cosine-weighted hemisphere, weight = L·A·π.
        const Vec3 dir = directionAround(n_, std::sqrt(s.u[2]), s.u[3]);
        return {{o, dir}, L_ * (area_ * kPi)};
    }
    // Uniform in the cone towards the sphere: weight = L·A·cos θ·Ω, 0 behind the quad.
    const Vec3 dir = cone.sample(s.u[2], s.u[3]);
    const double cosTheta = dir.dot(n_);
    return {{o, dir}, cosTheta > 0 ? L_ * (area_ * cosTheta * cone.solidAngle()) : RGB(0.0)};
}

bool QuadLight::hit(const Ray &ray, double tMax, double &t, RGB &L) const {
    const double denom = ray.dir.dot(n_);
    if (denom >= 0) return false;  // back face or parallel
    const double th = (corner_ - ray.org).dot(n_) / denom;
    if (!(th > 0) || th >= tMax) return false;
    const Vec3 rel = ray.at(th) - corner_;
    // Solve rel = a·eu + b·ev in the plane.
    const double uu = eu_.dot(eu_), vv = ev_.dot(ev_), uv = eu_.dot(ev_);
    const double ru = rel.dot(eu_), rv = rel.dot(ev_);
    const double det = uu * vv - uv * uv;
    const double a = (ru * vv - rv * uv) / det, b = (rv * uu - ru * uv) / det;
    if (a < 0 || a > 1 || b < 0 || b > 1) return false;
    t = th;
    L = L_;
    return true;
}

}  // namespace vdbp
