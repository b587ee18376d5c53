// vdb_photon — a parallelogram (two-sided), as two Embree triangles.
//
// | key       | type    | default  | meaning                                        |
// |-----------|---------|----------|------------------------------------------------|
// | corner    | vec3    | [0,0,0]  | one corner, before the transform               |
// | edge_u    | vec3    | [1,0,0]  | first edge                                     |
// | edge_v    | vec3    | [0,0,1]  | second edge, not parallel to edge_u; normal edge_u × edge_v |
// | transform | 16 nums | identity | object-to-world, row-major (like a volume's)   |
#pragma once

#include "surfaces/surface_desc.h"
#include "surfaces/triangles.h"

namespace vdbp {

class QuadShape : public TriangleShape {
public:
    explicit QuadShape(const SurfaceDesc &d);
    const char *typeName() const override { return "quad"; }
};

}  // namespace vdbp
