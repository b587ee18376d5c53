#include "lights/spot_light.h"

#include <cmath>

namespace vdbp {

SpotLight::SpotLight(const LightDesc &d) : pos_(d.position), axis_(d.direction), I_(d.intensity) {
    const double deg = kPi / 180.0;
    cosEnd_ = std::cos(d.coneAngleDeg * deg);
    cosStart_ = std::cos(std::max(0.0, d.coneAngleDeg - d.falloffAngleDeg) * deg);
    sampled_ = {axis_, cosEnd_};
    power_ = fullPower();
}

double SpotLight::falloff(double c) const {
    if (c >= cosStart_) return 1.0;
    if (c <= cosEnd_) return 0.0;
    const double t = (c - cosEnd_) / (cosStart_ - cosEnd_);
    return t * t * (3.0 - 2.0 * t);
}

RGB SpotLight::fullPower() const {
    // pbrt-v4: the smoothstep's solid-angle integral, 2π(1 − (cosStart + cosEnd)/2).
    return I_ * (2.0 * kPi * (1.0 - 0.5 * (cosStart_ + cosEnd_)));
}

void SpotLight::prepare(const Box3 &bounds) {
    const DirectionCone own{axis_, cosEnd_};
    const DirectionCone aim = coneTowards(pos_, bounds);
    sampled_ = own;
    clip_ = DirectionCone{};
    power_ = fullPower();
    if (aim.everywhere()) return;  // inside the box, or no bounds: the whole cone
    // Half-angles of the two cones and the angle between their axes.
    const double aOwn = std::acos(cosEnd_), aStart = std::acos(cosStart_);
    const double aAim = std::acos(aim.cosHalf);
    const double gap = angleBetween(axis_, aim.axis);
    if (gap + aOwn <= aAim) return;  // the box's cone holds the light's
    if (gap >= aOwn + aAim) {        // the light never reaches the bounds
        clip_ = aim;
        power_ = RGB(0.0);
        return;
    }
    if (aim.solidAngle() < own.solidAngle()) {
        sampled_ = aim;
        clip_ = own;
    } else {
        clip_ = aim;
    }
    if (gap + aAim <= aStart) {  // the full-intensity cone holds the box's cone
        power_ = I_ * aim.solidAngle();
        return;
    }
    // The mean weight over the sampled cone, by the midpoint rule on its (u1, u2) square.
    constexpr int kN = 256;
    double sum = 0;
    for (int i = 0; i < kN; ++i)
        for (int j = 0; j < kN; ++j) sum += weight(sampled_.sample((i + 0.5) / kN, (j + 0.5) / kN));
    power_ = I_ * (sum / (kN * kN));
}

double SpotLight::weight(const Vec3 &dir) const {
    return clip_.contains(dir) ? falloff(dir.dot(axis_)) * sampled_.solidAngle() : 0.0;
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
    // Uniform in the sampled cone; weight I(θ) / pdf, 0 outside the other cone.
    const Vec3 dir = sampled_.sample(s.u[0], s.u[1]);
    return {{pos_, dir}, I_ * weight(dir)};
}

}  // namespace vdbp
