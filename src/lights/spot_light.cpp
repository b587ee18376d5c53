#include "lights/spot_light.h"

#include <cmath>

namespace vdbp {

SpotLight::SpotLight(const LightDesc &d) : pos_(d.position), axis_(d.direction), I_(d.intensity) {
    const double deg = kPi / 180.0;
    cosEnd_ = std::cos(d.coneAngleDeg * deg);
    cosStart_ = std::cos(std::max(0.0, d.coneAngleDeg - d.falloffAngleDeg) * deg);
}

double SpotLight::falloff(double c) const {
    if (c >= cosStart_) return 1.0;
    if (c <= cosEnd_) return 0.0;
    const double t = (c - cosEnd_) / (cosStart_ - cosEnd_);
    return t * t * (3.0 - 2.0 * t);
}

RGB SpotLight::power() const {
    // pbrt-v4: the smoothstep's solid-angle integral, 2π(1 − (cosStart + cosEnd)/2).
    return I_ * (2.0 * kPi * (1.0 - 0.5 * (cosStart_ + cosEnd_)));
}

double SpotLight::fluenceAt(const Vec3 &p) const {
    const Vec3 d = p - pos_;
    const double d2 = d.lengthSqr();
    return d2 > 0 ? I_.average() * falloff(d.dot(axis_) / std::sqrt(d2)) / d2 : 0.0;
}

bool SpotLight::sampleLi(const Vec3 &p, const Vec3 &, const PhaseMix &, Rng &, LiSample &s) const {
    const Vec3 d = pos_ - p;
    const double d2 = d.lengthSqr();
    if (!(d2 > 0)) return false;
    s.dist = std::sqrt(d2);
    s.wi = d / s.dist;
    const double f = falloff(-s.wi.dot(axis_));
    s.Li = I_ * (f / d2);
    s.pdf = 1;
    return f > 0 && !I_.isBlack();
}

PhotonEmission SpotLight::emitPhotonAt(const EmissionSample &s) const {
    // Uniform in the cone out to cosEnd; weight = I(θ) / pdf.
    const double u1 = s.u[0], u2 = s.u[1];
    const double cosT = 1.0 - u1 * (1.0 - cosEnd_);
    const double pdf = 1.0 / (2.0 * kPi * (1.0 - cosEnd_));
    const Vec3 dir = directionAround(axis_, cosT, u2);
    return {{pos_, dir}, I_ * (falloff(cosT) / pdf)};
}

}  // namespace vdbp
