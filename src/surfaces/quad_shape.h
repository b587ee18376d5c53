// vdb_photon — a parallelogram (two-sided), as two Embree triangles.
//
// | key       | type    | default  | meaning                                        |
// |-----------|---------|----------|------------------------------------------------|
// | corner    | vec3    | [0,0,0]  | one corner, before the transform               |
// | edge_u    | vec3    | [1,0,0]  | first edge                                     |
// | edge_v    | vec3    | [0,0,1]  | second edge, not parallel to edge_u; normal edge_u × edge_v |
// | transform | 16 nums | identity | object-to-world, row-major (like a volume's)   |
#pragma once

#include "scene/scene_desc.h"
#include "surfaces/triangles.h"

namespace vdbp {

class QuadShape : public Shape {
public:
    explicit QuadShape(const SurfaceDesc &d);
    unsigned attach(RTCDevice device, RTCScene scene) const override {
        return tris_.attach(device, scene);
    }
    void refine(const Ray &ray, unsigned primID, double tApprox, const Vec3 &ng, double &t,
                Vec3 &n) const override {
        tris_.refine(ray, primID, tApprox, ng, t, n);
    }
    Box3 bounds() const override { return tris_.bounds(); }
    const char *typeName() const override { return "quad"; }

private:
    TriangleSoup tris_;
};

}  // namespace vdbp
