#include "lights/point_light.h"

namespace vdbp {

bool PointLight::sampleLi(const Vec3 &p, const Vec3 &, const PhaseMix &, Rng &, LiSample &s) const {
    const Vec3 d = pos_ - p;
    const double d2 = d.lengthSqr();
    if (!(d2 > 0)) return false;
    s.dist = std::sqrt(d2);
    s.wi = d / s.dist;
    s.Li = I_ / d2;
    s.pdf = 1;
    return !I_.isBlack();
}

PhotonEmission PointLight::emitPhotonAt(const EmissionSample &s) const {
    return {{pos_, cone_.sample(s.u[0], s.u[1])}, power()};
}

}  // namespace vdbp
