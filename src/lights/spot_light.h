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
//
// Photons (light.h, "Aiming"): of the light's own cone and the cone towards the box of what it
// must reach (coneTowards), the one with the smaller solid angle Ω is sampled uniformly; a photon
// carries I(θ)·Ω, or nothing when it leaves the other cone, so every direction in both carries
// its exact share. power() = ∫ I(θ) dω over both cones: pbrt-v4's closed form
// 2π·I·(1 − (cos start + cos end)/2) when the cone towards the box holds the light's, I·Ω
// when the light's full-intensity cone holds the other, 0 when they do not meet, and otherwise
// a 256 × 256 midpoint rule over the sampled cone (within 1e-3 of the photons' mean power,
// tests/lights/test_light_aiming.cpp; it only shares the photons out among the lights, whose
// power the photons themselves carry exactly).
#pragma once

#include "lights/light.h"

namespace vdbp {

class SpotLight : public Light {
public:
    explicit SpotLight(const LightDesc &d);
    void prepare(const Box3 &bounds) override;
    bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                  LiSample &s) const override;
    RGB power() const override { return power_; }
    double fluenceAt(const Vec3 &p) const override;
    PhotonEmission emitPhotonAt(const EmissionSample &s) const override;
    const char *typeName() const override { return "spot"; }
    /// The angular factor in [0, 1] for a direction with cosine cosTheta to the axis.
    double falloff(double cosTheta) const;
    /// The light's power over its whole cone, 2π·I·(1 − (cos start + cos end)/2).
    RGB fullPower() const;

private:
    /// What a photon leaving along `dir` carries, over I: falloff · Ω, 0 outside either cone.
    double weight(const Vec3 &dir) const;
    Vec3 pos_, axis_;
    RGB I_;
    double cosEnd_, cosStart_;
    DirectionCone sampled_;  ///< the cone photons are drawn from (the light's own until prepared)
    DirectionCone clip_;     ///< directions outside it carry nothing (every direction: no clip)
    RGB power_;
};

}  // namespace vdbp
