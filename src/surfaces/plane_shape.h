// vdb_photon — an infinite plane (two-sided).
//
// | key       | type    | default  | meaning                                         |
// |-----------|---------|----------|-------------------------------------------------|
// | point     | vec3    | [0,0,0]  | a point on the plane, before the transform      |
// | normal    | vec3    | [0,1,0]  | non-zero; the outside (dielectric: the inside is behind it) |
// | transform | 16 nums | identity | object-to-world, row-major (like a volume's)    |
//
// Embree user geometry intersected in double precision. Embree needs finite bounds, so the
// plane ends kExtent world units from its point (far beyond any scene it is used in).
#pragma once

#include "surfaces/surface_desc.h"
#include "surfaces/shape.h"

namespace vdbp {

class PlaneShape : public Shape {
public:
    static constexpr double kExtent = 1e6;
    explicit PlaneShape(const SurfaceDesc &d);
    unsigned attach(RTCDevice device, RTCScene scene) const override;
    void refine(const Ray &ray, unsigned primID, double tApprox, const Vec3 &ng, double &t,
                Vec3 &n) const override;
    Box3 bounds() const override { return Box3(); }  // unbounded
    const char *typeName() const override { return "plane"; }

    bool hitT(const Ray &ray, double tMin, double tMax, double &t, Vec3 &n) const;
    Box3 clippedBounds() const;

private:
    Vec3 point_, normal_;
};

}  // namespace vdbp
