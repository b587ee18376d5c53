#include "surfaces/occluder_material.h"

namespace vdbp {

bool OccluderMaterial::sample(const Vec3 &, const Vec3 &, double, double, SurfaceSample &) const {
    return false;  // absorbed
}

}  // namespace vdbp
