#include "surfaces/quad_shape.h"

namespace vdbp {

QuadShape::QuadShape(const SurfaceDesc &d) {
    const Affine m = shapeTransform(d.transform);
    tris_.vertices = {m.apply(d.corner), m.apply(d.corner + d.edgeU),
                      m.apply(d.corner + d.edgeU + d.edgeV), m.apply(d.corner + d.edgeV)};
    // Counter-clockwise seen from the side edge_u × edge_v points to.
    tris_.indices = {0, 1, 2, 0, 2, 3};
}

}  // namespace vdbp
