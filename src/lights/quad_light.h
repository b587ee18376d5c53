// vdb_photon — a one-sided rectangular area light.
//
// | key      | type | default | units / meaning                                         |
// |----------|------|---------|---------------------------------------------------------|
// | corner   | vec3 | (0,0,0) | one corner of the rectangle                             |
// | edge_u   | vec3 | (1,0,0) | first edge                                              |
// | edge_v   | vec3 | (0,0,1) | second edge; light leaves along normalize(edge_u×edge_v) |
// | radiance | RGB  | 1       | W/(m²·sr), uniform over the face and its hemisphere     |
// | visible  | bool | true    | seen directly by camera rays (through mirrors and glass always) |
#pragma once

#include "lights/light.h"

namespace vdbp {

class QuadLight : public Light {
public:
    explicit QuadLight(const LightDesc &d);
    bool sampleLi(const Vec3 &p, const Vec3 &dOut, const PhaseMix &phase, Rng &rng,
                  LiSample &s) const override;
    RGB power() const override { return L_ * (area_ * kPi); }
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
    RGB L_;
    double area_;
    bool visible_;
};

}  // namespace vdbp
