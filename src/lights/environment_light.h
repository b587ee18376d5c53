// vdb_photon — a constant environment surrounding the scene.
//
// | key      | type | default | units / meaning                               |
// |----------|------|---------|-----------------------------------------------|
// | radiance | RGB  | 1       | W/(m²·sr) arriving from every direction        |
// | visible  | bool | true    | camera rays that leave the scene see it        |
//
// Shadow rays sample the phase function (exact importance sampling for a constant
// environment). Photons (light.h, "Aiming") come from a uniformly chosen direction and start on
// a disk across it covering the bounding sphere of prepare()'s box, each carrying L·4π·πR²
// (power()): aimed at the bounds already, kept as it is.
#pragma once

#include "lights/light.h"

namespace vdbp {

class EnvironmentLight : public Light {
public:
    explicit EnvironmentLight(const LightDesc &d) : L_(d.radiance), visible_(d.visible) {}
    void prepare(const Box3 &b) override;
    bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                  LiSample &s) const override;
    RGB power() const override { return L_ * (kPi * radius_ * radius_ * 4.0 * kPi); }
    double fluenceAt(const Vec3 &) const override { return L_.average() * (4.0 * kPi); }
    PhotonEmission emitPhotonAt(const EmissionSample &s) const override;
    RGB escapedRadiance(const Vec3 &) const override { return visible_ ? L_ : RGB(0.0); }
    RGB escapedSpecular(const Vec3 &) const override { return L_; }
    RGB phaseSampledRadiance(const Vec3 &) const override { return L_; }
    const char *typeName() const override { return "environment"; }
    bool isEnvironment() const override { return true; }
    bool isDistant() const override { return true; }

private:
    RGB L_;
    bool visible_;
    Vec3 center_{0, 0, 0};
    double radius_ = 0;
};

}  // namespace vdbp
