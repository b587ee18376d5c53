#include "lights/quad_light.h"

#include <algorithm>
#include <cmath>

namespace vdbp {

QuadLight::QuadLight(const LightDesc &d)
    : corner_(d.corner), eu_(d.edgeU), ev_(d.edgeV), L_(d.radiance), visible_(d.visible) {
    const Vec3 c = eu_.cross(ev_);
    area_ = c.length();
    n_ = area_ > 0 ? c / area_ : Vec3(0, 0, 1);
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
    // Cosine-weighted hemisphere about the normal: weight = L·A·π.
    const double u1 = s.u[2], u2 = s.u[3];
    const Vec3 dir = directionAround(n_, std::sqrt(u1), u2);
    return {{o, dir}, power()};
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
