// vdb_photon — an isotropic point light.
//
// | key       | type | default | units / meaning     |
// |-----------|------|---------|---------------------|
// | position  | vec3 | (0,0,0) | world position      |
// | intensity | RGB  | 1       | W/sr, every direction |
//
// Photons leave uniformly within a cone that holds the box of what the light must reach
// (light.h, "Aiming", coneTowards), each carrying I·Ω, Ω = 2π(1 − cos α) the cone's solid
// angle; from inside the box (or with empty or unbounded bounds) the cone is the whole sphere
// and Ω = 4π. power() = I·Ω. A light beside a smoke plume no longer spends most of its photons
// on empty space: the Blender smoke lit from (0.6, 0.6, 1) (inside the bounding sphere of its box,
// so a cone holding that sphere would be the whole sphere) stored 0.49 photons an emitted photon
// before and 1.12 now (docs/performance.md, "Aimed emission and the stored photon budget").
#pragma once

#include "lights/light.h"

namespace vdbp {

class PointLight : public Light {
public:
    explicit PointLight(const LightDesc &d) : pos_(d.position), I_(d.intensity) {}
    void prepare(const Box3 &bounds) override { cone_ = coneTowards(pos_, bounds); }
    bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                  LiSample &s) const override;
    RGB power() const override { return I_ * cone_.solidAngle(); }
    double fluenceAt(const Vec3 &p) const override {
        const double d2 = (pos_ - p).lengthSqr();
        return d2 > 0 ? I_.average() / d2 : 0.0;
    }
    PhotonEmission emitPhotonAt(const EmissionSample &s) const override;
    const char *typeName() const override { return "point"; }

private:
    Vec3 pos_;
    RGB I_;
    DirectionCone cone_;  ///< where photons go (every direction until prepared)
};

}  // namespace vdbp
