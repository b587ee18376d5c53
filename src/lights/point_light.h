// vdb_photon — an isotropic point light.
//
// | key       | type | default | units / meaning     |
// |-----------|------|---------|---------------------|
// | position  | vec3 | (0,0,0) | world position      |
// | intensity | RGB  | 1       | W/sr, every direction |
#pragma once

#include "lights/light.h"

namespace vdbp {

class PointLight : public Light {
public:
    explicit PointLight(const LightDesc &d) : pos_(d.position), I_(d.intensity) {}
    bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                  LiSample &s) const override;
    RGB power() const override { return I_ * (4.0 * kPi); }
    double fluenceAt(const Vec3 &p) const override {
        const double d2 = (pos_ - p).lengthSqr();
        return d2 > 0 ? I_.average() / d2 : 0.0;
    }
    PhotonEmission emitPhotonAt(const EmissionSample &s) const override;
    const char *typeName() const override { return "point"; }

private:
    Vec3 pos_;
    RGB I_;
};

}  // namespace vdbp
