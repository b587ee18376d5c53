#include "lights/directional_light.h"

namespace vdbp {

void DirectionalLight::prepare(const Box3 &b) {
    if (b.empty()) return;
    center_ = b.center();
    radius_ = 0.5 * b.extent().length();
}

bool DirectionalLight::sampleLi(const Vec3 &, const Vec3 &, const PhaseMix &, Rng &,
                                LiSample &s) const {
    s.wi = -dir_;
    s.dist = kInfinity;
    s.Li = E_;
    s.pdf = 1;
    return !E_.isBlack();
}

PhotonEmission DirectionalLight::emitPhotonAt(const EmissionSample &s) const {
    return {diskPhotonRay(center_, radius_, dir_, s.u[0], s.u[1]), power()};
}

}  // namespace vdbp
