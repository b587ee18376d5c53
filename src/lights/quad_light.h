// vdb_photon — a one-sided rectangular area light.
//
// | key      | type | default | units / meaning                                         |
// |----------|------|---------|---------------------------------------------------------|
// | corner   | vec3 | (0,0,0) | one corner of the rectangle                             |
// | edge_u   | vec3 | (1,0,0) | first edge                                              |
// | edge_v   | vec3 | (0,0,1) | second edge; light leaves along normalize(edge_u×edge_v) |
// | radiance | RGB  | 1       | W/(m²·sr), uniform over the face and its hemisphere     |
// | visible  | bool | true    | seen directly by camera rays (through mirrors and glass always) |
//
// Photons (light.h, "Aiming") start uniformly on the quad. From a point with a cone towards the
// box of what the light must reach (coneTowards, solid angle Ω), the direction is uniform within
// it and the photon carries L·A·cos θ·Ω, nothing when the direction lies behind the quad; from a
// point without one (inside the box, or with empty or unbounded bounds) it is cosine-distributed
// over the front hemisphere and carries L·A·π, as a photon of the whole quad did. Either way
// every direction that can reach the box carries its exact share L·A·cos θ / pdf. power() =
// L·A·(the mean over the quad of ∫ max(0, cos θ) dω over each point's cone): the
// horizon-clipped spherical cap's closed form (sphereCapCosineIntegral) on a 64 × 64 midpoint
// grid of the quad (within 1e-3 of the photons' mean power, tests/lights/test_light_aiming.cpp;
// it only shares the photons out among the lights).
#pragma once

#include "lights/light.h"

namespace vdbp {

/// ∫ max(0, cos θ) dω over a spherical cap of half-angle α whose axis makes angle β with the
/// normal (the irradiance a sphere of unit radiance gives a surface): π·sin²α·cos β while the
/// cap lies wholly above the horizon, 0 wholly below, and between them Snyder's horizon-clipped
/// form (Snyder 1996, "Area light sources for real-time graphics"; Lagarde and de Rousiers 2014,
/// "Moving Frostbite to PBR", eq. 18).
double sphereCapCosineIntegral(double cosBeta, double sinAlpha2);

class QuadLight : public Light {
public:
    explicit QuadLight(const LightDesc &d);
    void prepare(const Box3 &bounds) override;
    bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                  LiSample &s) const override;
    RGB power() const override { return power_; }
    double fluenceAt(const Vec3 &p) const override;
    PhotonEmission emitPhotonAt(const EmissionSample &s) const override;
    bool intersect(const Ray &ray, double tMax, double &t, RGB &L) const override {
        return visible_ && hit(ray, tMax, t, L);
    }
    bool intersectSpecular(const Ray &ray, double tMax, double &t, RGB &L) const override {
        return hit(ray, tMax, t, L);
    }
    const char *typeName() const override { return "quad"; }

private:
    bool hit(const Ray &ray, double tMax, double &t, RGB &L) const;
    Vec3 corner_, eu_, ev_, n_;
    RGB L_, power_;
    Box3 aim_;  ///< what photons go towards (not aimable(): the whole hemisphere)
    double area_;
    bool visible_;
};

}  // namespace vdbp
