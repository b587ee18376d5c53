// vdb_photon — a spot light with a smooth edge (pbrt-v4's convention).
//
// | key           | type   | default  | units / meaning                                    |
// |---------------|--------|----------|----------------------------------------------------|
// | position      | vec3   | (0,0,0)  | world position                                     |
// | direction     | vec3   | (0,-1,0) | axis of the cone (direction light travels)         |
// | intensity     | RGB    | 1        | W/sr on the axis                                   |
// | cone_angle    | degree | 30       | half-angle where the intensity reaches zero        |
// | falloff_angle | degree | 5        | the intensity falls smoothly over the last degrees |
//
// I(θ) = intensity · smoothstep(cos(cone), cos(cone − falloff), cos θ).
#pragma once

#include "lights/light.h"

namespace vdbp {

class SpotLight : public Light {
public:
    explicit SpotLight(const LightDesc &d);
    bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                  LiSample &s) const override;
    RGB power() const override;
    double fluenceAt(const Vec3 &p) const override;
    PhotonEmission emitPhotonAt(const EmissionSample &s) const override;
    const char *typeName() const override { return "spot"; }
    /// The angular factor in [0, 1] for a direction with cosine cosTheta to the axis.
    double falloff(double cosTheta) const;

private:
    Vec3 pos_, axis_;
    RGB I_;
    double cosEnd_, cosStart_;
};

}  // namespace vdbp
