#include "lights/environment_light.h"

namespace vdbp {

void EnvironmentLight::prepare(const Box3 &b) {
    if (b.empty()) return;
    center_ = b.center();
    radius_ = 0.5 * b.extent().length();
}

bool EnvironmentLight::sampleLi(const Vec3 &, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                                LiSample &s) const {
    // Light travelling along dIn scatters into dOut with density p(dIn·dOut); HG depends on the
    // cosine only, so sampling around dOut gives dIn with that density.
    const double u1 = rng.uniform(), u2 = rng.uniform();
    const Vec3 dIn = phase.sample(dOut, u1, u2);
    s.wi = -dIn;
    s.dist = kInfinity;
    s.Li = L_;
    s.pdf = phase.eval(dIn, dOut);
    s.phaseSampled = true;
    return !L_.isBlack();
}

PhotonEmission EnvironmentLight::emitPhotonAt(const EmissionSample &s) const {
    const Vec3 dir = uniformSphere(s.u[0], s.u[1]);
    return {diskPhotonRay(center_, radius_, dir, s.u[2], s.u[3]), power()};
}

}  // namespace vdbp
