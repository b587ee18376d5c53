// vdb_photon — an analytic sphere (an ellipsoid under a non-uniform transform).
//
// | key       | type    | default   | meaning                                       |
// |-----------|---------|-----------|-----------------------------------------------|
// | center    | vec3    | [0,0,0]   | centre, before the transform                  |
// | radius    | number  | 1         | > 0, before the transform                     |
// | transform | 16 nums | identity  | object-to-world, row-major (like a volume's)  |
//
// Embree user geometry: the ray is taken to object space and the quadratic solved in double
// precision; the normal is the inverse transpose of the exact object-space normal, so
// refraction through it is exact.
#pragma once

#include "surfaces/surface_desc.h"
#include "surfaces/shape.h"

namespace vdbp {

class SphereShape : public Shape {
public:
    explicit SphereShape(const SurfaceDesc &d);
    unsigned attach(RTCDevice device, RTCScene scene) const override;
    void refine(const Ray &ray, unsigned primID, double tApprox, const Vec3 &ng, double &t,
                Vec3 &n) const override;
    Box3 bounds() const override { return bounds_; }
    const char *typeName() const override { return "sphere"; }

    /// The nearest hit of `ray` (any direction length) in (tMin, tMax].
    bool hitT(const Ray &ray, double tMin, double tMax, double &t, Vec3 &n) const;
    Box3 clippedBounds() const { return bounds_; }

private:
    Vec3 center_;
    double radius_;
    Affine toWorld_, toObject_;
    Box3 bounds_;
};

}  // namespace vdbp
